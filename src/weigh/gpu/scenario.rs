//! Random cross-check inputs: a hand at a random joint configuration and particles (object
//! poses) placed so that about half of them put some link sample inside the object, many
//! deeper than `d_max`, and the rest scatter the object around the hand.
//!
//! Used by `inhand crosscheck`, `inhand bench`, the GPU tests and `benches/weigh.rs`, so they
//! all exercise the same distribution. Deterministic: the same seed gives the same input.

use glam::{Quat, Vec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::{WeighInput, WeighScene};
use crate::{Error, Result};

/// One random weighing input with everything it was built from.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Actuated joint positions (radians or metres), documented order.
    pub joint_positions: Vec<f32>,
    /// Link poses in the world (palm at the world origin).
    pub link_poses_world: Vec<Pose>,
    /// Object poses in the world, one per particle.
    pub particles: Vec<Pose>,
    /// One contact flag per sensor set, drawn with probability ½.
    pub active_sensors: Vec<bool>,
    /// Per set, a position uncertainty: half of the sets 0, the others uniform in
    /// `[0, 1.5 mm]` (from a generator of its own, so the other draws are as before).
    pub set_sigmas: Vec<f32>,
}

impl Scenario {
    /// The weighing input over this scenario's data.
    pub fn input(&self) -> WeighInput<'_> {
        WeighInput {
            particles: &self.particles,
            link_poses_world: &self.link_poses_world,
            active_sensors: &self.active_sensors,
            set_sigmas: &self.set_sigmas,
        }
    }
}

/// A uniformly distributed rotation (Shoemake's method); the tests draw theirs with it too.
pub fn random_rotation(rng: &mut StdRng) -> Quat {
    let (u1, u2, u3): (f32, f32, f32) = (rng.random(), rng.random(), rng.random());
    let tau = std::f32::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    Quat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

/// A random point on the object surface with its face normal (object frame).
fn random_surface_point(rng: &mut StdRng, object: &ObjectModel) -> (Vec3, Vec3) {
    let mesh = &object.mesh;
    loop {
        let [a, b, c] = mesh.triangles[rng.random_range(0..mesh.triangles.len())];
        let (a, b, c) = (
            mesh.positions[a as usize],
            mesh.positions[b as usize],
            mesh.positions[c as usize],
        );
        let normal = (b - a).cross(c - a);
        if normal.length_squared() <= 0.0 {
            continue; // zero-area triangles are tolerated in meshes; they have no normal
        }
        let (mut u, mut v): (f32, f32) = (rng.random(), rng.random());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        return (a + u * (b - a) + v * (c - a), normal.normalize());
    }
}

/// `particles` random object poses around `hand` at a random joint configuration.
///
/// Half the particles (alternating) put a random sample of a random set at a random depth
/// `o ∈ [−d_max, 3 d_max]` below a random surface point (so that sample penetrates by up to
/// three times the cutoff, and others often deeper); the other half place a random point of
/// the object's box padded by 2 cm at a random sample, which mixes deep interiors, near
/// misses and far (culled) pairs.
pub fn random_scenario(
    hand: &HandModel,
    object: &ObjectModel,
    scene: &WeighScene,
    particles: usize,
    seed: u64,
) -> Result<Scenario> {
    if particles == 0 {
        return Err(Error::invalid("particles", "need at least one particle"));
    }
    if object.mesh.triangles.is_empty() {
        return Err(Error::invalid("object", "the object mesh has no triangles"));
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let joint_positions: Vec<f32> = hand
        .joint_limits()
        .into_iter()
        .map(|(lo, hi)| {
            // Continuous joints have infinite limits: one turn covers them.
            let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-std::f32::consts::PI, std::f32::consts::PI)
            };
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        })
        .collect();
    let link_poses_world = hand.link_poses_world(&Pose::IDENTITY, &joint_positions)?;
    let active_sensors = (0..scene.sensor_count())
        .map(|_| rng.random_bool(0.5))
        .collect();
    let d_max = scene.params.d_max;
    let (box_min, box_max) = (scene.field.aabb_min, scene.field.aabb_max);
    let pad = Vec3::splat(0.02);
    let mut poses = Vec::with_capacity(particles);
    for i in 0..particles {
        let set = &scene.sets[rng.random_range(0..scene.sets.len())];
        let sample = set.points[rng.random_range(0..set.points.len())];
        let sample_world = link_poses_world[set.link].transform_point(sample);
        let target_object = if i % 2 == 0 {
            let (surface, normal) = random_surface_point(&mut rng, object);
            surface - rng.random_range(-d_max..3.0 * d_max) * normal
        } else {
            let u = Vec3::new(rng.random(), rng.random(), rng.random());
            (box_min - pad) + u * (box_max - box_min + 2.0 * pad)
        };
        let rotation = random_rotation(&mut rng);
        poses.push(Pose::new(rotation, sample_world - rotation * target_object));
    }
    let mut sigma_rng = StdRng::seed_from_u64(seed ^ 0x5e75_1a3a_0000_0001);
    let set_sigmas = (0..scene.sets.len())
        .map(|_| {
            if sigma_rng.random_bool(0.5) {
                sigma_rng.random_range(0.0..0.0015)
            } else {
                0.0
            }
        })
        .collect();
    Ok(Scenario {
        joint_positions,
        link_poses_world,
        particles: poses,
        active_sensors,
        set_sigmas,
    })
}
