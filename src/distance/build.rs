//! Building a [`DistanceField`] from an object mesh: triangle records with pseudo-normals,
//! an obvhs BVH2 flattened so sibling nodes are adjacent and leaves index the triangle array
//! directly, the depth check against the traversal stack, and the bounds grid.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use super::grid::{build_grid, grid_cell_default};
use super::layout::{BvhNode, GridHeader, TriangleRecord};
use super::DistanceField;
use crate::mesh::TriMesh;
use crate::object::ObjectModel;
use crate::{Error, Result};

/// Entries of the traversal stack, here and in the shader. A BVH deeper than
/// `MAX_STACK − 1` is refused at build time (the shader could not traverse it).
pub const MAX_STACK: usize = 32;

/// Most triangles per BVH leaf.
const LEAF_TRIANGLES: u32 = 8;

fn pad(v: Vec3) -> [f32; 4] {
    [v.x, v.y, v.z, 0.0]
}

impl DistanceField {
    /// Builds the distance structure of `object` for pair distances clamped at `d_max`
    /// metres, with the default grid cell ([`grid_cell_default`]).
    pub fn build(object: &ObjectModel, d_max: f32) -> Result<Self> {
        Self::build_with_cell(object, d_max, None)
    }

    /// [`DistanceField::build`] with an explicit bounds-grid cell size (metres); `None` picks
    /// [`grid_cell_default`].
    pub fn build_with_cell(object: &ObjectModel, d_max: f32, cell: Option<f32>) -> Result<Self> {
        if !(d_max.is_finite() && d_max > 0.0) {
            return Err(Error::invalid(
                "d_max",
                format!("must be a positive finite distance in metres, got {d_max}"),
            ));
        }
        let mesh = &object.mesh;
        let triangles = triangle_records(mesh)?;
        let (aabb_min, aabb_max) = triangles_aabb(&triangles);
        let (nodes, triangles, depth) = build_bvh(triangles, &mesh.name)?;
        if depth as usize > MAX_STACK - 1 {
            return Err(Error::MeshTopology {
                name: mesh.name.clone(),
                reason: format!(
                    "its BVH is {depth} levels deep; the traversal stack holds {} (MAX_STACK \
                     = {MAX_STACK}): simplify or remesh the object",
                    MAX_STACK - 1
                ),
            });
        }
        let cell = match cell {
            None => grid_cell_default(aabb_max - aabb_min, d_max),
            Some(c) if c.is_finite() && c > 0.0 => c,
            Some(c) => {
                return Err(Error::invalid(
                    "grid cell",
                    format!("must be a positive finite length in metres, got {c}"),
                ))
            }
        };
        let mut field = DistanceField {
            nodes,
            triangles,
            grid: GridHeader::default(),
            grid_values: Vec::new(),
            aabb_min,
            aabb_max,
            depth,
        };
        let (grid, values) = build_grid(&field, d_max, cell, &mesh.name)?;
        field.grid = grid;
        field.grid_values = values;
        Ok(field)
    }
}

/// One record per non-degenerate triangle, in mesh order, with its features' pseudo-normals.
fn triangle_records(mesh: &TriMesh) -> Result<Vec<TriangleRecord>> {
    let topology = |reason: String| Error::MeshTopology {
        name: mesh.name.clone(),
        reason,
    };
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(topology(format!("vertex {i} is not finite")));
    }
    let count = mesh.positions.len();
    if let Some(t) = mesh
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| v as usize >= count))
    {
        return Err(topology(format!(
            "triangle {t} indexes a vertex beyond the {count} vertices"
        )));
    }
    let normals = mesh.pseudo_normals();
    if normals.face.len() != mesh.triangles.len()
        || normals.edge.len() != mesh.triangles.len()
        || normals.vertex.len() != count
    {
        return Err(topology(
            "pseudo-normal arrays do not match the mesh".into(),
        ));
    }
    let mut records = Vec::with_capacity(mesh.triangles.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
        let face = normals.face[t];
        // Zero-area triangles (welded duplicates) have no normal and no closest-point
        // region of their own: their edges and vertices belong to the neighbours too.
        if (b - a).cross(c - a).length_squared() == 0.0 || face.length_squared() == 0.0 {
            continue;
        }
        let [ab, bc, ca] = normals.edge[t];
        let [na, nb, nc] = tri.map(|v| normals.vertex[v as usize]);
        records.push(TriangleRecord {
            a: pad(a),
            b: pad(b),
            c: pad(c),
            normal_face: pad(face),
            normal_ab: pad(ab),
            normal_bc: pad(bc),
            normal_ca: pad(ca),
            normal_a: pad(na),
            normal_b: pad(nb),
            normal_c: pad(nc),
        });
    }
    if records.is_empty() {
        return Err(topology("no triangle of non-zero area".into()));
    }
    Ok(records)
}

fn triangles_aabb(triangles: &[TriangleRecord]) -> (Vec3, Vec3) {
    let mut min = Vec3::INFINITY;
    let mut max = Vec3::NEG_INFINITY;
    for t in triangles {
        for v in [&t.a, &t.b, &t.c] {
            let v = Vec3::new(v[0], v[1], v[2]);
            min = min.min(v);
            max = max.max(v);
        }
    }
    (min, max)
}

/// Builds the obvhs BVH2 and flattens it breadth first: the two children of an inner node
/// get adjacent slots, and each leaf's triangles are copied out in leaf order so
/// `first .. first + count` indexes the returned triangles directly (no `primitive_indices`).
/// Returns (nodes, triangles in leaf order, depth).
fn build_bvh(
    triangles: Vec<TriangleRecord>,
    name: &str,
) -> Result<(Vec<BvhNode>, Vec<TriangleRecord>, u32)> {
    let tris: Vec<Triangle> = triangles
        .iter()
        .map(|t| Triangle {
            v0: Vec3A::new(t.a[0], t.a[1], t.a[2]),
            v1: Vec3A::new(t.b[0], t.b[1], t.b[2]),
            v2: Vec3A::new(t.c[0], t.c[1], t.c[2]),
        })
        .collect();
    let bvh = build_bvh2_from_tris(
        &tris,
        BvhBuildParams {
            max_prims_per_leaf: LEAF_TRIANGLES,
            ..BvhBuildParams::medium_build()
        },
        &mut Duration::default(),
    );
    if bvh.nodes.is_empty() {
        return Err(Error::MeshTopology {
            name: name.to_owned(),
            reason: "BVH construction produced no nodes".into(),
        });
    }
    let mut nodes = vec![BvhNode::default()];
    let mut ordered = Vec::with_capacity(triangles.len());
    // (obvhs node, our slot, depth of that node)
    let mut queue = std::collections::VecDeque::from([(0usize, 0usize, 1u32)]);
    let mut depth = 1;
    while let Some((source, slot, level)) = queue.pop_front() {
        depth = depth.max(level);
        let node = &bvh.nodes[source];
        let aabb = node.aabb();
        let (min, max) = (Vec3::from(aabb.min), Vec3::from(aabb.max));
        let (first, count) = if node.is_leaf() {
            let first = ordered.len() as u32;
            let begin = node.first_index as usize;
            for &prim in &bvh.primitive_indices[begin..begin + node.prim_count as usize] {
                ordered.push(triangles[prim as usize]);
            }
            (first, node.prim_count)
        } else {
            let first = nodes.len();
            nodes.push(BvhNode::default());
            nodes.push(BvhNode::default());
            let child = node.first_index as usize;
            queue.push_back((child, first, level + 1));
            queue.push_back((child + 1, first + 1, level + 1));
            (first as u32, 0)
        };
        nodes[slot] = BvhNode {
            min: min.to_array(),
            first,
            max: max.to_array(),
            count,
        };
    }
    if ordered.len() != triangles.len() {
        return Err(Error::MeshTopology {
            name: name.to_owned(),
            reason: format!(
                "BVH leaves hold {} triangles, the mesh {}",
                ordered.len(),
                triangles.len()
            ),
        });
    }
    Ok((nodes, ordered, depth))
}
