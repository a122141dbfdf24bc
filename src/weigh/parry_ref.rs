//! The independent CPU reference backend on parry3d: what `tests/gpu/crosscheck.rs` checks
//! the GPU (`shaders/pair_distance.wgsl`) and `tests/cpu/distance/crosscheck.rs` the fast CPU
//! backend against.
//!
//! It shares nothing with `src/distance` but the scene's sample sets and parameters: the
//! object is a parry `TriMesh` (flags `ORIENTED | MERGE_DUPLICATE_VERTICES`, so parry computes
//! its own pseudo-normals and its `is_inside` follows them), point queries are parry's. What
//! it does per sample, with `m` the running minimum of the pair (starting at `d_max`):
//! - outside the object's box, at least `m` from it: skipped, since such a point is outside
//!   the closed mesh and at least that far from its surface;
//! - `m > 0`: `project_local_point_with_max_dist(p, false, m)`; a hit is exact. A miss means
//!   `|sd| > m`: outside (irrelevant) or inside deeper than `m`, so the sign is settled by an
//!   unbounded `project_local_point`;
//! - `m <= 0`: only points deeper than `|m|` matter; a bounded query at `|m|` that hits proves
//!   the point is not deeper, a miss is settled by the unbounded query.
//!
//! So every returned distance is an exact parry projection and deep penetrations keep their
//! sign. Pairs are culled by the same bounding-sphere test as the other backends (against
//! parry's own mesh box) and clamped at `d_max`; the log-weight is
//! [`WeighScene::log_weight_with`] (the port of the second pass). Parallel over particles
//! with rayon.

use std::sync::Arc;

use glam::Vec3;
use parry3d::query::PointQuery;
use parry3d::shape::{TriMesh as ParryTriMesh, TriMeshFlags};
use rayon::prelude::*;

use super::{PairDistance, SampleSet, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// Particles per rayon task.
const PARTICLES_PER_TASK: usize = 8;

/// The parry3d reference backend.
pub struct ParryWeigher {
    scene: Arc<WeighScene>,
    mesh: ParryTriMesh,
    box_min: Vec3,
    box_max: Vec3,
    /// Reused per-step buffer of pairs when the caller does not want them.
    scratch: Vec<PairDistance>,
}

impl ParryWeigher {
    /// A reference backend for `scene`, whose object is `object` (the same one the scene was
    /// built from). Zero-area triangles are dropped first: parry would give them a zero
    /// normal, and a zero normal makes `is_inside` true for any point.
    pub fn new(scene: Arc<WeighScene>, object: &ObjectModel) -> Result<ParryWeigher> {
        let mesh = &object.mesh;
        let indices: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| {
                let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
                (b - a).cross(c - a).length_squared() > 0.0
            })
            .collect();
        let trimesh = ParryTriMesh::with_flags(
            mesh.positions.clone(),
            indices,
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(|e| Error::MeshTopology {
            name: object.name.clone(),
            reason: format!("parry3d refused the mesh: {e}"),
        })?;
        let aabb = trimesh.local_aabb();
        // Guard against pairing a scene with another object: both boxes are over the same
        // non-degenerate triangles, so they agree to rounding.
        let field = &scene.field;
        let box_gap = (aabb.mins - field.aabb_min)
            .abs()
            .max((aabb.maxs - field.aabb_max).abs())
            .max_element();
        if box_gap > 1e-6 {
            return Err(Error::invalid(
                "object",
                format!(
                    "'{}' is not the object the scene was built from (boxes differ by {box_gap} m)",
                    object.name
                ),
            ));
        }
        Ok(ParryWeigher {
            scene,
            mesh: trimesh,
            box_min: aabb.mins,
            box_max: aabb.maxs,
            scratch: Vec::new(),
        })
    }

    /// The scene it weighs against.
    pub fn scene(&self) -> &Arc<WeighScene> {
        &self.scene
    }

    /// Distance from `p` to the object's box (0 inside).
    fn box_distance(&self, p: Vec3) -> f32 {
        (self.box_min - p)
            .max(p - self.box_max)
            .max(Vec3::ZERO)
            .length()
    }

    /// parry's exact signed distance (negative inside), unbounded.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        let proj = self.mesh.project_local_point(p, false);
        let d = (p - proj.point).length();
        if proj.is_inside {
            -d
        } else {
            d
        }
    }

    /// The pair distance of `set` placed by `link_to_object`, clamped at `d_max`.
    pub fn pair_distance(
        &self,
        link_to_object: &Pose,
        set: &SampleSet,
        d_max: f32,
    ) -> PairDistance {
        let mut result = PairDistance {
            distance: d_max,
            sample_index: PairDistance::NO_SAMPLE,
        };
        let centre = link_to_object.transform_point(set.centre);
        if self.box_distance(centre) - set.radius > d_max {
            return result;
        }
        for (k, &point) in set.points.iter().enumerate() {
            let m = result.distance;
            let p = link_to_object.transform_point(point);
            // Outside the box means outside the closed mesh with sd >= that distance.
            let to_box = self.box_distance(p);
            if to_box > 0.0 && to_box >= m {
                continue;
            }
            let bounded = self
                .mesh
                .project_local_point_with_max_dist(p, false, m.abs());
            let sd = match bounded {
                // |sd| <= |m|: exact when m > 0, and never below m when m <= 0.
                Some(proj) if m > 0.0 => {
                    let d = (p - proj.point).length();
                    if proj.is_inside {
                        -d
                    } else {
                        d
                    }
                }
                Some(_) => continue,
                None => self.signed_distance(p),
            };
            if sd < m {
                result = PairDistance {
                    distance: sd,
                    sample_index: k as u32,
                };
            }
        }
        result
    }

    fn weigh_particle(&self, particle: &Pose, input: &WeighInput<'_>, pairs: &mut [PairDistance]) {
        let scene = &*self.scene;
        let object_from_world = particle.inverse();
        let mut sensor = 0;
        for (set, pair) in scene.sets.iter().zip(pairs.iter_mut()) {
            let active = match set.kind {
                SetKind::Link => true,
                SetKind::Sensor => {
                    sensor += 1;
                    input.active_sensors[sensor - 1]
                }
            };
            *pair = if active {
                let t = object_from_world * input.link_poses_world[set.link];
                self.pair_distance(&t, set, scene.params.d_max)
            } else {
                PairDistance {
                    distance: scene.params.d_max,
                    sample_index: PairDistance::NO_SAMPLE,
                }
            };
        }
    }
}

impl Weigh for ParryWeigher {
    fn name(&self) -> String {
        format!("cpu-parry ({} threads)", rayon::current_num_threads())
    }

    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        self.scene.check_input(input)?;
        let n = input.particles.len();
        let sets = self.scene.sets.len();
        let mut pairs = if want_pairs {
            std::mem::take(&mut out.pairs)
        } else {
            std::mem::take(&mut self.scratch)
        };
        pairs.resize(n * sets, PairDistance::default());
        out.log_weights.resize(n, 0.0);
        let mut sigmas = Vec::with_capacity(sets);
        self.scene.step_sigmas(input, &mut sigmas);
        let sigmas = &sigmas[..];
        let this = &*self;
        out.log_weights
            .par_chunks_mut(PARTICLES_PER_TASK)
            .zip(pairs.par_chunks_mut(PARTICLES_PER_TASK * sets))
            .zip(input.particles.par_chunks(PARTICLES_PER_TASK))
            .for_each(|((weights, pairs), particles)| {
                for ((w, p), particle_pairs) in weights
                    .iter_mut()
                    .zip(particles)
                    .zip(pairs.chunks_mut(sets))
                {
                    this.weigh_particle(p, input, particle_pairs);
                    *w = this.scene.log_weight_with(particle_pairs, sigmas);
                }
            });
        if want_pairs {
            out.pairs = pairs;
        } else {
            out.pairs.clear();
            self.scratch = pairs;
        }
        Ok(())
    }
}
