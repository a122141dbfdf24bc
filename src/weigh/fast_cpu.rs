//! The fast CPU backend: the pair distances of the fast pair loop, parallel over particles.
//!
//! Not a port of the shaders (their CPU ports are [`crate::distance::pair_distance_reference`]
//! and [`WeighScene::log_weight_with`]): every (particle, set) pair runs the fast loop of
//! `src/distance/fast.rs` ([`crate::distance::pair_distance_coherent`]), which returns the
//! port's distances with less work (`tests/cpu/distance/speed.rs`), and the terms are added
//! in set order exactly as the port of `shaders/particle_weight.wgsl` adds them. Particles are
//! split into fixed chunks over rayon's pool and each particle is computed on its own, in
//! fixed set order, so the result does not depend on the thread count or scheduling.
//!
//! A set with the same link and the same points as an earlier set (a "skin" sensor made of
//! its link's samples) has, by construction, the same pair distance: it is copied, not
//! recomputed (a pure speed-up; the GPU computes both and agrees).
//!
//! [`Weigh::weigh_hinted`] starts each pair's search at the particle's closest sample of the
//! last weighing, and a weighing of at least 64 particles first places the cloud's reference
//! ([`crate::distance::ReferenceBounds`]), whose bounds rule out most samples
//! ([`crate::distance::pair_distance_coherent`]); the samples they leave undecided get the
//! tighter bounds of a fine grid near the surface ([`crate::distance::FineGrid`]), filled
//! as weighings need it and kept for the weigher's life: the same results, sooner.

use std::cell::RefCell;
use std::sync::Arc;

use rayon::prelude::*;

use super::{PairDistance, PairHints, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::distance::{
    pair_distance_coherent, pair_distance_counted, FineGrid, PairCoherence, QueryStats,
    ReferenceBounds,
};
use crate::model::SensorMixture;
use crate::pose::Pose;
use crate::Result;

/// Particles per rayon task: large enough to amortise scheduling, small enough to balance.
const PARTICLES_PER_TASK: usize = 16;

/// Fewest particles for which a weighing places the cloud's reference first (it costs about
/// as much as weighing a dozen particles).
const REFERENCE_MIN_PARTICLES: usize = 64;

/// The fast CPU backend: the pair algorithm of `src/distance`, on all cores.
#[derive(Clone, Debug)]
pub struct FastCpuWeigher {
    scene: Arc<WeighScene>,
    /// For each set, an earlier set with the same link and points (its pair is copied).
    same_as: Vec<Option<usize>>,
    /// This step's σ per set ([`WeighScene::step_sigmas`]), reused.
    sigmas: Vec<f32>,
    /// The cloud's reference bounds of the current weighing (`crate::distance::coherent`).
    reference: ReferenceBounds,
    /// The fine bounds grid, filled as weighings need it (shared by clones).
    fine: Arc<FineGrid>,
}

/// For each set of `scene`, the first earlier set with the same link and identical points.
fn duplicate_sets(scene: &WeighScene) -> Vec<Option<usize>> {
    let sets = &scene.sets;
    (0..sets.len())
        .map(|j| (0..j).find(|&i| sets[i].link == sets[j].link && sets[i].points == sets[j].points))
        .collect()
}

impl FastCpuWeigher {
    /// A backend over `scene`; allocates nothing until the first weighing.
    pub fn new(scene: Arc<WeighScene>) -> FastCpuWeigher {
        let same_as = duplicate_sets(&scene);
        FastCpuWeigher {
            same_as,
            sigmas: Vec::new(),
            reference: ReferenceBounds::default(),
            fine: Arc::new(FineGrid::new(&scene.field)),
            scene,
        }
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

/// What every particle of one weighing shares: the scene, the duplicate sets, the step's σ
/// per set, the sensor mixture and the warm-start hints.
struct Step<'a> {
    scene: &'a WeighScene,
    same_as: &'a [Option<usize>],
    sigmas: &'a [f32],
    mixture: SensorMixture,
    /// Each particle's closest samples at its last weighing (warm starts).
    hints: &'a PairHints<'a>,
    /// The cloud's reference bounds of this weighing (`crate::distance::coherent`), for
    /// clouds of at least [`REFERENCE_MIN_PARTICLES`].
    reference: Option<&'a ReferenceBounds>,
    /// The fine bounds grid.
    fine: Option<&'a FineGrid>,
}

/// The log-weight of one particle; with `pairs`, also its pair distances (one per set).
/// Terms are added in set order (links first, then active sensors), exactly as
/// [`WeighScene::log_weight_with`] sums them.
fn weigh_particle(
    step: &Step<'_>,
    particle: (usize, &Pose),
    input: &WeighInput<'_>,
    pairs: Option<&mut [PairDistance]>,
) -> f32 {
    match pairs {
        Some(pairs) => weigh_into(step, particle, input, pairs),
        None => SCRATCH.with(|cell| {
            let mut scratch = cell.borrow_mut();
            scratch.resize(step.scene.sets.len(), PairDistance::default());
            weigh_into(step, particle, input, &mut scratch)
        }),
    }
}

/// [`weigh_particle`] writing every set's pair into `pairs`; each pair's search starts at
/// the hint's sample (particle `index`'s closest sample of that set at its last weighing).
fn weigh_into(
    step: &Step<'_>,
    (index, particle): (usize, &Pose),
    input: &WeighInput<'_>,
    pairs: &mut [PairDistance],
) -> f32 {
    let scene = step.scene;
    let params = &scene.params;
    let sets = scene.sets.len();
    let spin = step.reference.and_then(|r| r.spin(particle));
    let object_from_world = particle.inverse();
    let inactive = PairDistance {
        distance: params.d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    // σ 0 marks an inactive sensor.
    let active = |j: usize| step.sigmas[j] > 0.0;
    let mut sum = 0.0f32;
    for (j, set) in scene.sets.iter().enumerate() {
        if !active(j) {
            pairs[j] = inactive;
            continue;
        }
        let pair = match step.same_as[j] {
            // The twin is earlier: computed for this particle if it was active.
            Some(i) if active(i) => pairs[i],
            _ => {
                let t = object_from_world * input.link_poses_world[set.link];
                let coherence = PairCoherence {
                    warm: step.hints.sample(index, j, sets),
                    reference: step
                        .reference
                        .zip(spin)
                        .and_then(|(r, spin)| r.view(j, spin)),
                    fine: step.fine,
                };
                let mut stats = QueryStats::default();
                pair_distance_coherent(&scene.field, &t, set, params.d_max, &coherence, &mut stats)
            }
        };
        sum += scene.pair_term(j, pair.distance, step.sigmas[j], &step.mixture);
        pairs[j] = pair;
    }
    sum
}

thread_local! {
    /// Per-thread pairs of one particle when the caller does not want them back.
    static SCRATCH: RefCell<Vec<PairDistance>> = const { RefCell::new(Vec::new()) };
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
        self.weigh_hinted(input, &PairHints::default(), want_pairs, out)
    }

    fn weigh_hinted(
        &mut self,
        input: &WeighInput<'_>,
        hints: &PairHints<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        let scene = &*self.scene;
        scene.check_input(input)?;
        scene.step_sigmas(input, &mut self.sigmas);
        let n = input.particles.len();
        let reference = if n >= REFERENCE_MIN_PARTICLES {
            // Placed: the sets weighed this step (σ > 0: links and active sensors) that are
            // not copies of another.
            let (sigmas, same_as) = (&self.sigmas, &self.same_as);
            self.reference.update(
                &scene.field,
                &scene.sets,
                input.particles,
                input.link_poses_world,
                scene.params.d_max,
                |j| sigmas[j] > 0.0 && same_as[j].is_none(),
            );
            Some(&self.reference)
        } else {
            None
        };
        let step = Step {
            scene,
            same_as: &self.same_as,
            sigmas: &self.sigmas,
            mixture: scene.mixture(),
            hints,
            reference,
            fine: Some(&self.fine),
        };
        let step = &step;
        let sets = scene.sets.len();
        out.log_weights.resize(n, 0.0);
        if want_pairs {
            out.pairs.resize(n * sets, PairDistance::default());
            out.log_weights
                .par_chunks_mut(PARTICLES_PER_TASK)
                .zip(out.pairs.par_chunks_mut(PARTICLES_PER_TASK * sets))
                .zip(input.particles.par_chunks(PARTICLES_PER_TASK))
                .enumerate()
                .for_each(|(c, ((weights, pairs), particles))| {
                    for (k, ((w, p), particle_pairs)) in weights
                        .iter_mut()
                        .zip(particles)
                        .zip(pairs.chunks_mut(sets))
                        .enumerate()
                    {
                        let i = c * PARTICLES_PER_TASK + k;
                        *w = weigh_particle(step, (i, p), input, Some(particle_pairs));
                    }
                });
        } else {
            out.pairs.clear();
            out.log_weights
                .par_chunks_mut(PARTICLES_PER_TASK)
                .zip(input.particles.par_chunks(PARTICLES_PER_TASK))
                .enumerate()
                .for_each(|(c, (weights, particles))| {
                    for (k, (w, p)) in weights.iter_mut().zip(particles).enumerate() {
                        let i = c * PARTICLES_PER_TASK + k;
                        *w = weigh_particle(step, (i, p), input, None);
                    }
                });
        }
        Ok(())
    }
}
