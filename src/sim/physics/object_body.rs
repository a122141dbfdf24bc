//! The object as a rapier body: its collider a convex decomposition of the object mesh, its
//! mass properties those of the full closed mesh.
//!
//! - Shape against the hand: the convex hull when the mesh is convex (its volume within
//!   [`CONVEX_VOLUME_TOLERANCE`] of the hull's), else parry's V-HACD decomposition
//!   ([`decomposition_parameters`]), every hull a [`StableHull`]. Against the table: the hull
//!   of the whole mesh (a plane touches nothing else). The tracker keeps the full mesh: the physics contacts
//!   touch the hulls, which lie on or slightly outside the mesh where it is concave.
//! - Mass: density × the mesh's volume (or the `--object-mass-kg` flag), centre of mass and
//!   inertia of the closed mesh itself (parry's mass properties of a closed triangle mesh),
//!   so the object tips where the real one would. The colliders carry no mass of their own.
//!
//! The body frame is the object frame: the body pose is the object pose `T_WO`.

use glam::Vec3;
use parry3d::mass_properties::MassProperties;
use parry3d::shape::TriMeshFlags;
use parry3d::transformation::vhacd::VHACDParameters;
use rapier3d::prelude::{ColliderBuilder, SharedShape};

use super::config::{ObjectCollider, PhysicsConfig};
use super::hull::{outside_distance, StableHull};
use crate::object::ObjectModel;
use crate::{Error, Result};

/// A mesh whose volume is within this fraction of its convex hull's is treated as convex.
pub const CONVEX_VOLUME_TOLERANCE: f32 = 0.01;

/// Vertices this close above the object's lowest point (object frame z, the standing
/// object's up) are moved down to it in the hull that meets the table, metres. A scanned
/// base (the YCB mustard bottle's: 143 vertices within 0.6 mm of its lowest) makes a hull
/// bottom of slightly tilted facets on which the object rattles; real bases settle flat.
pub const BASE_FLATTENING_M: f32 = 0.001;

/// The object's physics description.
#[derive(Clone)]
pub struct ObjectBody {
    /// The collision shape against the hand (a convex hull or a compound of hulls).
    pub shape: SharedShape,
    /// The convex hull of the whole mesh, its base flattened ([`BASE_FLATTENING_M`]): the
    /// shape against the table (what touches a plane is the hull's support, and one hull
    /// rests still where the overlapping parts of a decomposition jitter).
    pub hull: SharedShape,
    /// Mass properties in the object frame.
    pub mass: MassProperties,
    /// Number of convex parts of the shape.
    pub parts: usize,
    /// Whether the mesh was decomposed (false: it is convex, one hull).
    pub decomposed: bool,
}

/// V-HACD settings for object meshes: a voxel grid of `resolution` along the longest side
/// and hulls that keep the surface within about a millimetre.
pub fn decomposition_parameters(resolution: u32) -> VHACDParameters {
    VHACDParameters {
        resolution,
        concavity: 0.002,
        max_convex_hulls: 32,
        ..VHACDParameters::default()
    }
}

/// The parts of a decomposition (each its pose and points, the points in the part's frame)
/// rebuilt from the mesh: each vertex goes to the part nearest it (every part that holds it),
/// each triangle's vertices to the parts of each of them, and a part's points become its
/// vertices (in the part's frame; a part left with fewer than four keeps its own points).
fn fitted_parts(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    raw: &[(rapier3d::math::Pose, Vec<Vec3>)],
) -> Vec<(rapier3d::math::Pose, Vec<Vec3>)> {
    let hulls: Vec<Option<parry3d::shape::ConvexPolyhedron>> = raw
        .iter()
        .map(|(_, points)| parry3d::shape::ConvexPolyhedron::from_convex_hull(points))
        .collect();
    // Per vertex, the parts it belongs to.
    let owners: Vec<Vec<usize>> = positions
        .iter()
        .map(|p| {
            let distances: Vec<f32> = raw
                .iter()
                .zip(&hulls)
                .map(|((pose, _), hull)| match hull {
                    Some(h) => outside_distance(h, pose.inverse_transform_point(*p)).max(0.0),
                    None => f32::INFINITY,
                })
                .collect();
            let nearest = distances.iter().copied().fold(f32::INFINITY, f32::min);
            (0..raw.len())
                .filter(|&i| distances[i] <= 0.0 || distances[i] == nearest)
                .collect()
        })
        .collect();
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); raw.len()];
    for (v, parts) in owners.iter().enumerate() {
        for &i in parts {
            members[i].push(v as u32);
        }
    }
    for t in triangles {
        for &a in t {
            for &i in &owners[a as usize] {
                members[i].extend(t.iter().copied());
            }
        }
    }
    raw.iter()
        .zip(members)
        .map(|((pose, own), mut vertices)| {
            vertices.sort_unstable();
            vertices.dedup();
            let points: Vec<Vec3> = vertices
                .iter()
                .map(|&v| pose.inverse_transform_point(positions[v as usize]))
                .collect();
            (
                *pose,
                if points.len() >= 4 {
                    points
                } else {
                    own.clone()
                },
            )
        })
        .collect()
}

impl ObjectBody {
    /// Builds the shape and the mass properties of `object` (see the module documentation).
    pub fn new(object: &ObjectModel, config: &PhysicsConfig) -> Result<ObjectBody> {
        let mesh = &object.mesh;
        let indices: Vec<[u32; 3]> = mesh.triangles.clone();
        let mut mass =
            MassProperties::from_trimesh(config.object_density, &mesh.positions, &indices);
        if !(mass.mass().is_finite() && mass.mass() > 0.0) {
            return Err(Error::invalid(
                "--object",
                format!(
                    "object '{}' has no positive volume for its mass properties",
                    object.name
                ),
            ));
        }
        if let Some(kg) = config.object_mass_kg {
            mass.set_mass(kg, true);
        }
        let hull = StableHull::from_points(&mesh.positions).ok_or_else(|| {
            Error::invalid(
                "--object",
                format!("object '{}': its convex hull is degenerate", object.name),
            )
        })?;
        let hull_volume = hull.volume();
        let volume = mesh.signed_volume().abs() as f32;
        let convex = volume >= (1.0 - CONVEX_VOLUME_TOLERANCE) * hull_volume;
        // Against the table: the hull with its base flattened (see [`BASE_FLATTENING_M`]).
        let min_z = mesh
            .positions
            .iter()
            .map(|p| p.z)
            .fold(f32::INFINITY, f32::min);
        let based: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|p| {
                if p.z < min_z + BASE_FLATTENING_M {
                    Vec3::new(p.x, p.y, min_z)
                } else {
                    *p
                }
            })
            .collect();
        let table_hull = StableHull::from_points(&based).unwrap_or_else(|| hull.clone());
        let hull_shape = SharedShape::new(hull.clone());
        let (shape, parts) = if config.object_collider == ObjectCollider::Mesh {
            let flags = TriMeshFlags::ORIENTED | TriMeshFlags::FIX_INTERNAL_EDGES;
            let shape = SharedShape::trimesh_with_flags(mesh.positions.clone(), indices, flags)
                .map_err(|e| {
                    Error::invalid(
                        "--object",
                        format!("object '{}': its mesh cannot collide: {e}", object.name),
                    )
                })?;
            (shape, 1)
        } else if convex {
            (hull_shape.clone(), 1)
        } else {
            let decomposed = SharedShape::convex_decomposition_with_params(
                &mesh.positions,
                &indices,
                &decomposition_parameters(config.decomposition_resolution),
            );
            // Each part as a stable hull (see [`super::hull`]).
            let raw: Vec<(rapier3d::math::Pose, Vec<Vec3>)> = match decomposed.as_compound() {
                Some(compound) => compound
                    .shapes()
                    .iter()
                    .filter_map(|(pose, part)| {
                        Some((*pose, part.as_convex_polyhedron()?.points().to_vec()))
                    })
                    .collect(),
                None => Vec::new(),
            };
            let raw = if config.object_collider == ObjectCollider::Fitted {
                fitted_parts(&mesh.positions, &indices, &raw)
            } else {
                raw
            };
            let mut parts: Vec<(rapier3d::math::Pose, SharedShape)> = raw
                .iter()
                .filter_map(|(pose, points)| {
                    Some((*pose, SharedShape::new(StableHull::from_points(points)?)))
                })
                .collect();
            if parts.is_empty() {
                parts.push((rapier3d::math::Pose::IDENTITY, SharedShape::new(hull)));
            }
            let count = parts.len();
            (SharedShape::compound(parts), count)
        };
        Ok(ObjectBody {
            shape,
            hull: SharedShape::new(table_hull),
            mass,
            parts,
            decomposed: config.object_collider != ObjectCollider::Mesh && !convex,
        })
    }

    /// The object's collider against the hand: the shape, no mass of its own (the body
    /// carries the mesh's mass properties), the finger friction and the restitution.
    pub fn hand_collider(&self, config: &PhysicsConfig) -> ColliderBuilder {
        ColliderBuilder::new(self.shape.clone())
            .density(0.0)
            .friction(config.friction)
            .restitution(config.restitution)
    }

    /// The object's collider against the table: the hull, no mass, the table friction.
    pub fn table_collider(&self, config: &PhysicsConfig) -> ColliderBuilder {
        ColliderBuilder::new(self.hull.clone())
            .density(0.0)
            .friction(config.table_friction)
            .restitution(config.restitution)
    }
}
