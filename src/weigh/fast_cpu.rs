//! The shader's traversal, in Rust, parallel over particles: the fast CPU backend.
//!
//! Every (particle, set) pair runs [`pair_distance`] (the same steps as
//! `shaders/pair_distance.wgsl`); particles are split into fixed chunks over rayon's pool and
//! each particle is computed on its own, in fixed set order, so the result does not depend on
//! the thread count or scheduling.

use std::sync::Arc;

use rayon::prelude::*;

use super::{PairDistance, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::distance::{pair_distance, pair_distance_counted, QueryStats};
use crate::model::{link_term, sensor_term};
use crate::pose::Pose;
use crate::Result;

/// Particles per rayon task: large enough to amortise scheduling, small enough to balance.
const PARTICLES_PER_TASK: usize = 16;

/// The fast CPU backend: the pair algorithm of `src/distance`, on all cores.
#[derive(Clone, Debug)]
pub struct FastCpuWeigher {
    scene: Arc<WeighScene>,
}

impl FastCpuWeigher {
    /// A backend over `scene`; allocates nothing until the first weighing.
    pub fn new(scene: Arc<WeighScene>) -> FastCpuWeigher {
        FastCpuWeigher { scene }
    }

    /// The scene it weighs against.
    pub fn scene(&self) -> &Arc<WeighScene> {
        &self.scene
    }

    /// Runs the same pairs as [`Weigh::weigh`] on one thread and returns the work counters
    /// (BVH nodes, triangle tests, culled pairs) instead of weights: for reports and benches.
    pub fn measure_work(&self, input: &WeighInput<'_>) -> Result<QueryStats> {
        self.scene.check_input(input)?;
        let mut stats = QueryStats::default();
        let d_max = self.scene.params.d_max;
        for particle in input.particles {
            let object_from_world = particle.inverse();
            let mut sensor = 0;
            for set in &self.scene.sets {
                if set.kind == SetKind::Sensor {
                    let active = input.active_sensors[sensor];
                    sensor += 1;
                    if !active {
                        continue;
                    }
                }
                let t = object_from_world * input.link_poses_world[set.link];
                pair_distance_counted(&self.scene.field, &t, set, d_max, &mut stats);
            }
        }
        Ok(stats)
    }
}

/// The log-weight of one particle; with `pairs`, also its pair distances (one per set).
/// Terms are added in set order (links first, then active sensors), exactly as
/// [`WeighScene::log_weight`] sums them.
fn weigh_particle(
    scene: &WeighScene,
    particle: &Pose,
    input: &WeighInput<'_>,
    mut pairs: Option<&mut [PairDistance]>,
) -> f32 {
    let params = &scene.params;
    let object_from_world = particle.inverse();
    let mut sum = 0.0f32;
    let mut sensor = 0;
    for (j, set) in scene.sets.iter().enumerate() {
        let active = match set.kind {
            SetKind::Link => true,
            SetKind::Sensor => {
                sensor += 1;
                input.active_sensors[sensor - 1]
            }
        };
        let pair = if active {
            let t = object_from_world * input.link_poses_world[set.link];
            let pair = pair_distance(&scene.field, &t, set, params.d_max);
            sum += match set.kind {
                SetKind::Link => link_term(pair.distance, params),
                SetKind::Sensor => sensor_term(pair.distance, params),
            };
            pair
        } else {
            PairDistance {
                distance: params.d_max,
                sample_index: PairDistance::NO_SAMPLE,
            }
        };
        if let Some(pairs) = pairs.as_deref_mut() {
            pairs[j] = pair;
        }
    }
    sum
}

impl Weigh for FastCpuWeigher {
    fn name(&self) -> String {
        format!("cpu-fast ({} threads)", rayon::current_num_threads())
    }

    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        let scene = &*self.scene;
        scene.check_input(input)?;
        let n = input.particles.len();
        let sets = scene.sets.len();
        out.log_weights.resize(n, 0.0);
        if want_pairs {
            out.pairs.resize(n * sets, PairDistance::default());
            out.log_weights
                .par_chunks_mut(PARTICLES_PER_TASK)
                .zip(out.pairs.par_chunks_mut(PARTICLES_PER_TASK * sets))
                .zip(input.particles.par_chunks(PARTICLES_PER_TASK))
                .for_each(|((weights, pairs), particles)| {
                    for ((w, p), particle_pairs) in weights
                        .iter_mut()
                        .zip(particles)
                        .zip(pairs.chunks_mut(sets))
                    {
                        *w = weigh_particle(scene, p, input, Some(particle_pairs));
                    }
                });
        } else {
            out.pairs.clear();
            out.log_weights
                .par_chunks_mut(PARTICLES_PER_TASK)
                .zip(input.particles.par_chunks(PARTICLES_PER_TASK))
                .for_each(|(weights, particles)| {
                    for (w, p) in weights.iter_mut().zip(particles) {
                        *w = weigh_particle(scene, p, input, None);
                    }
                });
        }
        Ok(())
    }
}
