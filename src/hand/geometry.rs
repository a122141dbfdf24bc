//! Link surfaces: the chosen URDF geometry elements of a link (see
//! [`super::GeometrySource`]) as one mesh in the link frame, welded, checked for
//! closedness, sampled, with a bounding sphere.
//!
//! Every element's `<origin>` and mesh `scale` are applied; primitives become meshes
//! (`box` size = full extents; `cylinder` along z, centred; `sphere`). A mesh that is not
//! closed after welding still loads (`closed = false`): its samples still serve the link
//! term, only signed distances need closed meshes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::options::{GeometrySource, HandOptions};
use super::resolve::resolve_mesh;
use super::urdf::{urdf_error, RawGeometry, RawLink, Shape};
use super::LinkGeometry;
use crate::error::Result;
use crate::mesh::TriMesh;

/// Side segments of a URDF `<cylinder>` mesh.
pub const CYLINDER_SEGMENTS: u32 = 32;
/// Subdivisions of a URDF `<sphere>` mesh.
pub const SPHERE_SUBDIVISIONS: u32 = 3;

/// Meshes already loaded, by resolved path and scale (hands reuse one finger mesh for
/// several links).
#[derive(Default)]
pub(crate) struct MeshCache {
    meshes: HashMap<(PathBuf, [u32; 3]), TriMesh>,
}

/// The geometry of one link, or `None` when the link has no geometry elements.
/// `link_index` is the link's final index (it seeds the sampling).
pub(crate) fn build_link_geometry(
    urdf_path: &Path,
    link: &RawLink,
    link_index: usize,
    options: &HandOptions,
    cache: &mut MeshCache,
) -> Result<Option<LinkGeometry>> {
    let (first, second, first_kind, second_kind) = match options.geometry {
        GeometrySource::Visual => (&link.visuals, &link.collisions, "visual", "collision"),
        GeometrySource::Collision => (&link.collisions, &link.visuals, "collision", "visual"),
    };
    let (elements, kind) = if first.is_empty() {
        (second, second_kind)
    } else {
        (first, first_kind)
    };
    if elements.is_empty() {
        return Ok(None);
    }
    let mut merged = TriMesh {
        name: format!("{}#{}", urdf_path.display(), link.name),
        ..TriMesh::default()
    };
    for element in elements {
        let mesh = element_mesh(urdf_path, link, element, kind, options, cache)?;
        merged.merge(&mesh.transformed(&element.origin, Vec3::ONE));
    }
    let mesh = merged.weld(options.weld_tolerance);
    if mesh.triangles.is_empty() {
        return Err(urdf_error(
            urdf_path,
            Some(link.line),
            format!("link '{}': its {kind} geometry has no triangles", link.name),
        ));
    }
    // Link surfaces only give samples: their topology is reported, self-intersections do
    // not matter (links merge overlapping primitives).
    let closed = mesh.validate_topology().closed();
    let samples =
        mesh.try_sample_surface(options.sample_spacing, link_seed(options.seed, link_index))?;
    let (lo, hi) = mesh.aabb();
    let centre = 0.5 * (lo + hi);
    let radius = mesh
        .positions
        .iter()
        .chain(&samples)
        .map(|p| p.distance(centre))
        .fold(0.0f32, f32::max);
    Ok(Some(LinkGeometry {
        mesh,
        closed,
        samples,
        centre,
        radius,
    }))
}

/// The sampling seed of a link: the user's seed mixed with the link index (a SplitMix64
/// step), so links get different, reproducible sample patterns.
pub(crate) fn link_seed(seed: u64, link_index: usize) -> u64 {
    let mut z = seed
        ^ (link_index as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One geometry element as a mesh in its own frame (scale applied, origin not yet).
fn element_mesh(
    urdf_path: &Path,
    link: &RawLink,
    element: &RawGeometry,
    kind: &str,
    options: &HandOptions,
    cache: &mut MeshCache,
) -> Result<TriMesh> {
    Ok(match &element.shape {
        Shape::Mesh { filename, scale } => {
            let referenced_by = format!(
                "{}:{} (link '{}' {kind} mesh)",
                urdf_path.display(),
                element.line,
                link.name
            );
            let file = resolve_mesh(filename, urdf_path, &options.package_paths, &referenced_by)?;
            let key = (file.clone(), scale.to_array().map(f32::to_bits));
            if let Some(mesh) = cache.meshes.get(&key) {
                mesh.clone()
            } else {
                let mesh = TriMesh::load(&file, *scale)?;
                cache.meshes.insert(key, mesh.clone());
                mesh
            }
        }
        Shape::Box { size } => TriMesh::cuboid(0.5 * *size),
        Shape::Cylinder { radius, length } => {
            TriMesh::cylinder(*radius, *length, CYLINDER_SEGMENTS)
        }
        Shape::Sphere { radius } => TriMesh::sphere(*radius, SPHERE_SUBDIVISIONS),
    })
}
