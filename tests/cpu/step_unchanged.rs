//! Tests: the fast CPU backend's culling is exact. A tracker on the simulated power grasp
//! (`inhand::sim::step_bench`: the bundled hand and bottle, and the Allegro with the YCB
//! mustard bottle), converged and wide clouds, steps with the fast backend and, from the same
//! seed, with a plain weigher that runs the shader's literal loop
//! ([`pair_distance_reference`]: every sample of every pair in fixed order, no reference
//! bounds, no warm start, no fine grid, no cluster bounds). The clouds and the estimates
//! (log-likelihoods included) must be bit-identical at every step.
//!
//! `step_unchanged_notices_an_inexact_cull` shows the comparison has teeth: a weigher whose
//! reference bounds understate δ (every particle treated as unrotated against the cloud's
//! reference) culls samples it must not, and its clouds part from the plain ones.

use std::sync::Arc;

use inhand::distance::{
    pair_distance_coherent, pair_distance_reference, PairCoherence, QueryStats, ReferenceBounds,
};
use inhand::filter::{BackendChoice, Estimate};
use inhand::sim::run::SimSetup;
use inhand::sim::step_bench::{bench_setup, bench_tracker_with, measurements, StepCase};
use inhand::weigh::{PairDistance, Weigh, WeighInput, WeighOutput, WeighScene};
use inhand::Result;
use rayon::prelude::*;

const HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const BOTTLE: &str = "assets/objects/bottle.obj";
const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";
const MUSTARD: &str = "assets/third_party/ycb/mustard_bottle.obj";

/// Particles: above the fast backend's threshold for reference bounds (64).
const PARTICLES: usize = 200;
/// Steps compared per case (after the first, which the wide case only initialises from).
const STEPS: usize = 12;

/// How a test weigher computes one pair.
#[derive(Clone, Copy, PartialEq)]
enum Pairs {
    /// The shader's literal loop.
    Plain,
    /// The fast loop with reference bounds whose δ ignores each particle's rotation.
    UnderstatedReference,
}

/// A weigher over [`Pairs`], particles in parallel, terms summed by
/// [`WeighScene::log_weight_with`] (the order the fast backend adds them in).
struct TestWeigher {
    scene: Arc<WeighScene>,
    pairs: Pairs,
    sigmas: Vec<f32>,
    reference: ReferenceBounds,
}

impl TestWeigher {
    fn boxed(scene: &Arc<WeighScene>, pairs: Pairs) -> BackendChoice {
        BackendChoice::Custom(Box::new(TestWeigher {
            scene: scene.clone(),
            pairs,
            sigmas: Vec::new(),
            reference: ReferenceBounds::default(),
        }))
    }
}

impl Weigh for TestWeigher {
    fn name(&self) -> String {
        "test weigher".into()
    }

    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        let scene = &*self.scene;
        scene.check_input(input)?;
        scene.step_sigmas(input, &mut self.sigmas);
        let sigmas = &self.sigmas;
        if self.pairs == Pairs::UnderstatedReference {
            self.reference.update(
                &scene.field,
                &scene.sets,
                input.particles,
                input.link_poses_world,
                scene.params.d_max,
                |j| sigmas[j] > 0.0,
            );
        }
        let (pairs, reference) = (self.pairs, &self.reference);
        let d_max = scene.params.d_max;
        let rows: Vec<Vec<PairDistance>> = input
            .particles
            .par_iter()
            .map(|particle| {
                let object_from_world = particle.inverse();
                let mut stats = QueryStats::default();
                scene
                    .sets
                    .iter()
                    .enumerate()
                    .map(|(j, set)| {
                        if sigmas[j] <= 0.0 {
                            return PairDistance {
                                distance: d_max,
                                sample_index: PairDistance::NO_SAMPLE,
                            };
                        }
                        let t = object_from_world * input.link_poses_world[set.link];
                        match pairs {
                            Pairs::Plain => {
                                pair_distance_reference(&scene.field, &t, set, d_max, &mut stats)
                            }
                            Pairs::UnderstatedReference => {
                                let coherence = PairCoherence {
                                    warm: None,
                                    reference: reference.view(j, 0.0),
                                    fine: None,
                                };
                                pair_distance_coherent(
                                    &scene.field,
                                    &t,
                                    set,
                                    d_max,
                                    &coherence,
                                    &mut stats,
                                )
                            }
                        }
                    })
                    .collect()
            })
            .collect();
        out.log_weights.clear();
        out.pairs.clear();
        for row in &rows {
            out.log_weights.push(scene.log_weight_with(row, sigmas));
            if want_pairs {
                out.pairs.extend_from_slice(row);
            }
        }
        Ok(())
    }
}

/// One step's cloud (every pose's bits) and estimate.
type Record = (Vec<[u32; 7]>, Estimate);

/// The records of `STEPS` steps of a tracker of `case` on `backend`.
fn run(setup: &SimSetup, case: StepCase, backend: BackendChoice) -> Vec<Record> {
    let measured = measurements(setup).unwrap();
    let mut tracker = bench_tracker_with(setup, case, PARTICLES, backend).unwrap();
    measured[..STEPS + 1]
        .iter()
        .map(|m| {
            let estimate = tracker.step(m).unwrap();
            let cloud = tracker
                .particles()
                .iter()
                .map(|p| {
                    let (q, t) = (p.rotation.to_array(), p.translation.to_array());
                    [q[0], q[1], q[2], q[3], t[0], t[1], t[2]].map(f32::to_bits)
                })
                .collect();
            (cloud, estimate)
        })
        .collect()
}

/// The first step at which two runs differ, with what differs.
fn first_difference(a: &[Record], b: &[Record]) -> Option<String> {
    a.iter().zip(b).enumerate().find_map(|(k, (x, y))| {
        if x.0 != y.0 {
            let i = x.0.iter().zip(&y.0).position(|(p, q)| p != q);
            Some(format!(
                "step {k}: the clouds differ (first at particle {i:?})"
            ))
        } else if format!("{:?}", x.1) != format!("{:?}", y.1) {
            Some(format!(
                "step {k}: the estimates differ: {:?} vs {:?}",
                x.1, y.1
            ))
        } else {
            None
        }
    })
}

/// The bundled hand and bottle, and the Allegro with the YCB mustard bottle.
fn setups() -> Vec<SimSetup> {
    [(HAND, BOTTLE), (ALLEGRO, MUSTARD)]
        .into_iter()
        .map(|(hand, object)| {
            bench_setup(hand.as_ref(), object.as_ref(), STEPS + 4).expect("the grasp simulates")
        })
        .collect()
}

#[test]
fn step_unchanged_by_exact_culling() {
    for setup in setups() {
        for case in [StepCase::Converged, StepCase::Wide] {
            let fast = run(&setup, case, BackendChoice::Cpu);
            let plain = run(&setup, case, TestWeigher::boxed(&setup.scene, Pairs::Plain));
            assert_eq!(fast.len(), STEPS + 1);
            let label = format!("{} {}", setup.hand.name, case.name());
            if let Some(difference) = first_difference(&fast, &plain) {
                panic!("{label}: the fast backend changed the run: {difference}");
            }
            // Real clouds: the weighing decided something (not all weights equal).
            let spread: Vec<f32> = fast.iter().map(|r| r.1.log_likelihood).collect();
            assert!(
                spread.iter().any(|&l| l != spread[0]),
                "{label}: {spread:?}"
            );
        }
    }
}

#[test]
fn step_unchanged_notices_an_inexact_cull() {
    let setup = bench_setup(HAND.as_ref(), BOTTLE.as_ref(), STEPS + 4).unwrap();
    let plain = run(
        &setup,
        StepCase::Converged,
        TestWeigher::boxed(&setup.scene, Pairs::Plain),
    );
    let inexact = run(
        &setup,
        StepCase::Converged,
        TestWeigher::boxed(&setup.scene, Pairs::UnderstatedReference),
    );
    assert!(
        first_difference(&plain, &inexact).is_some(),
        "an understated δ went unnoticed over {STEPS} steps"
    );
}
