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
use parry3d::transformation::vhacd::VHACDParameters;
use rapier3d::prelude::{ColliderBuilder, SharedShape};

use super::config::PhysicsConfig;
use super::hull::StableHull;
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
        let (shape, parts) = if convex {
            (hull_shape.clone(), 1)
        } else {
            let decomposed = SharedShape::convex_decomposition_with_params(
                &mesh.positions,
                &indices,
                &decomposition_parameters(config.decomposition_resolution),
            );
            // Each part as a stable hull (see [`super::hull`]).
            let parts: Vec<(rapier3d::math::Pose, SharedShape)> = match decomposed.as_compound() {
                Some(compound) => compound
                    .shapes()
                    .iter()
                    .filter_map(|(pose, part)| {
                        let points = part.as_convex_polyhedron()?.points();
                        Some((*pose, SharedShape::new(StableHull::from_points(points)?)))
                    })
                    .collect(),
                None => vec![(rapier3d::math::Pose::IDENTITY, SharedShape::new(hull))],
            };
            let count = parts.len();
            (SharedShape::compound(parts), count)
        };
        Ok(ObjectBody {
            shape,
            hull: SharedShape::new(table_hull),
            mass,
            parts,
            decomposed: !convex,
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
