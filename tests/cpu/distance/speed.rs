//! The fast pair loop (`pair_distance`: grid-bound cap, samples searched lowest bound first)
//! against the shader's literal loop (`pair_distance_reference`): the same distances on real
//! and bundled models, less work; and an ignored timing of both in one run (the machine is
//! shared, so only ratios measured together mean anything).

use std::time::Instant;

use inhand::distance::{
    pair_distance_coherent, pair_distance_counted, pair_distance_reference, FineGrid,
    PairCoherence, QueryStats, ReferenceBounds, ReferenceView, FINE_SUBDIVISION,
};
use std::path::Path;

use inhand::hand::{HandModel, HandOptions};
use inhand::weigh::gpu::scenario::random_scenario;
use inhand::weigh::{PairDistance, SetKind, WeighScene};
use inhand::Pose;
use rayon::prelude::*;

use super::crosscheck::{filter_like, setup, Setup};
use super::{ALLEGRO, BUNDLED_BOTTLE, BUNDLED_HAND, MUSTARD};

type PairFn = fn(
    &inhand::distance::DistanceField,
    &Pose,
    &inhand::weigh::SampleSet,
    f32,
    &mut QueryStats,
) -> PairDistance;

/// Every (particle, set) pair through `f` (active sensors only), particle-major, with the
/// summed work counters; parallel over particles, each particle on its own.
fn all_pairs(s: &Setup, particles: &[Pose], f: PairFn) -> (Vec<PairDistance>, QueryStats) {
    pairs_with(&s.scene, &s.link_poses, &s.active, particles, f)
}

/// [`all_pairs`] for any link poses and sensor flags.
fn pairs_with(
    scene: &WeighScene,
    link_poses: &[Pose],
    active: &[bool],
    particles: &[Pose],
    f: PairFn,
) -> (Vec<PairDistance>, QueryStats) {
    let per_particle: Vec<(Vec<PairDistance>, QueryStats)> = particles
        .par_iter()
        .map(|particle| {
            let mut stats = QueryStats::default();
            let object_from_world = particle.inverse();
            let mut sensor = 0;
            let pairs = scene
                .sets
                .iter()
                .map(|set| {
                    if set.kind == SetKind::Sensor {
                        sensor += 1;
                        if !active[sensor - 1] {
                            return PairDistance {
                                distance: scene.params.d_max,
                                sample_index: PairDistance::NO_SAMPLE,
                            };
                        }
                    }
                    let t = object_from_world * link_poses[set.link];
                    f(&scene.field, &t, set, scene.params.d_max, &mut stats)
                })
                .collect();
            (pairs, stats)
        })
        .collect();
    let mut stats = QueryStats::default();
    let mut pairs = Vec::new();
    for (p, st) in per_particle {
        pairs.extend(p);
        stats.add(&st);
    }
    (pairs, stats)
}

#[test]
fn fast_pair_loop_gives_the_reference_distances_with_fewer_searches() {
    for (hand, object) in [(ALLEGRO, MUSTARD), (BUNDLED_HAND, BUNDLED_BOTTLE)] {
        let s = setup(hand, object, 300, 12);
        let cloud = filter_like(&s, 3);
        for particles in [&s.particles, &cloud[..300].to_vec()] {
            let (fast, fast_work) = all_pairs(&s, particles, pair_distance_counted);
            let (reference, ref_work) = all_pairs(&s, particles, pair_distance_reference);
            let sets = s.scene.sets.len();
            let mut touching = 0;
            for (i, (f, r)) in fast.iter().zip(&reference).enumerate() {
                assert_eq!(
                    f.distance,
                    r.distance,
                    "{object} x {hand}: particle {} set {}",
                    i / sets,
                    i % sets
                );
                assert_eq!(
                    f.sample_index == PairDistance::NO_SAMPLE,
                    r.sample_index == PairDistance::NO_SAMPLE
                );
                if f.sample_index != PairDistance::NO_SAMPLE {
                    touching += 1;
                    // The fast index names a sample at that very distance.
                    let set = &s.scene.sets[i % sets];
                    let t = particles[i / sets].inverse() * s.link_poses[set.link];
                    let p = t.transform_point(set.points[f.sample_index as usize]);
                    let sd = s.scene.field.signed_distance(p);
                    assert!((sd - f.distance).abs() <= 1e-6, "{sd} vs {}", f.distance);
                }
            }
            assert!(touching > 100, "{object}: only {touching} touching pairs");
            assert!(
                fast_work.searches * 2 < ref_work.searches,
                "{object} x {hand}: fast {} searches, reference {}",
                fast_work.searches,
                ref_work.searches
            );
        }
    }
}

/// A warm start (the pair's last closest sample searched first) changes no distance,
/// whichever sample it names: the reference's own closest sample (the tracker's usual case),
/// another sample, or none at all (an index beyond the set); the right one saves searches.
#[test]
fn warm_started_pairs_give_the_reference_distances() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 200, 31);
    let cloud = filter_like(&s, 5);
    let particles = &cloud[..200];
    let (reference, _) = all_pairs(&s, particles, pair_distance_reference);
    let (_, cold) = all_pairs(&s, particles, pair_distance_counted);
    let sets = s.scene.sets.len();
    let d_max = s.scene.params.d_max;
    let mut g = super::rng(3);
    for warm_of in ["closest", "random", "beyond"] {
        let mut work = QueryStats::default();
        for (k, r) in reference.iter().enumerate() {
            let (i, j) = (k / sets, k % sets);
            let set = &s.scene.sets[j];
            if set.kind == SetKind::Sensor && !s.active[j - s.scene.link_sets().len()] {
                continue;
            }
            let warm = match warm_of {
                "closest" => Some(r.sample_index),
                "random" => Some(rand::Rng::random_range(&mut g, 0..set.points.len() as u32)),
                _ => Some(u32::MAX - 1),
            };
            let t = particles[i].inverse() * s.link_poses[set.link];
            let coherence = PairCoherence {
                warm,
                reference: None,
                fine: None,
            };
            let fast =
                pair_distance_coherent(&s.scene.field, &t, set, d_max, &coherence, &mut work);
            assert_eq!(fast.distance, r.distance, "{warm_of}: particle {i} set {j}");
        }
        if warm_of == "closest" {
            assert!(
                work.searches < cold.searches,
                "warm {} searches, cold {}",
                work.searches,
                cold.searches
            );
        }
    }
}

/// The cloud's reference bounds (every sample's distance at the cloud's mean pose, widened
/// by how far each particle's samples lie from there) change no distance: on a filter-like
/// cloud and on the wide random cloud of `setup`, with and without warm starts; on the
/// filter-like cloud they save searches. Understating δ (the rotation term left out) gives
/// wrong distances, so the comparison can fail.
#[test]
fn reference_bounded_pairs_give_the_reference_distances() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 200, 37);
    let filter = filter_like(&s, 7);
    let sets = s.scene.sets.len();
    let d_max = s.scene.params.d_max;
    let links = s.scene.link_sets().len();
    let active = |j: usize| j < links || s.active[j - links];
    for (name, particles) in [("filter-like", &filter[..300]), ("wide", &s.particles[..])] {
        let (reference, _) = all_pairs(&s, particles, pair_distance_reference);
        let (_, cold) = all_pairs(&s, particles, pair_distance_counted);
        let mut bounds = ReferenceBounds::default();
        bounds.update(
            &s.scene.field,
            &s.scene.sets,
            particles,
            &s.link_poses,
            d_max,
            active,
        );
        let mut understated = 0;
        // Work of the cold passes with the bounds, and of the warm ones.
        let mut work = [QueryStats::default(), QueryStats::default()];
        for (k, r) in reference.iter().enumerate() {
            let (i, j) = (k / sets, k % sets);
            if !active(j) {
                continue;
            }
            let set = &s.scene.sets[j];
            let t = particles[i].inverse() * s.link_poses[set.link];
            let spin = bounds.spin(&particles[i]).unwrap();
            for (pass, warm) in [None, Some(r.sample_index)].into_iter().enumerate() {
                let coherence = PairCoherence {
                    warm,
                    reference: bounds.view(j, spin),
                    fine: None,
                };
                assert!(coherence.reference.is_some(), "{name}: set {j} not placed");
                let fast = pair_distance_coherent(
                    &s.scene.field,
                    &t,
                    set,
                    d_max,
                    &coherence,
                    &mut work[pass],
                );
                assert_eq!(
                    fast.distance, r.distance,
                    "{name}: particle {i} set {j} warm {warm:?}"
                );
            }
            let wrong = PairCoherence {
                warm: None,
                reference: bounds
                    .view(j, 0.0)
                    .map(|v| ReferenceView { spin: 0.0, ..v }),
                fine: None,
            };
            let fast = pair_distance_coherent(
                &s.scene.field,
                &t,
                set,
                d_max,
                &wrong,
                &mut QueryStats::default(),
            );
            understated += usize::from(fast.distance != r.distance);
        }
        eprintln!(
            "{name}: searches without bounds {}, with {} (cold) and {} (warm)",
            cold.searches, work[0].searches, work[1].searches
        );
        if name == "filter-like" {
            assert!(
                work[0].searches < cold.searches,
                "{name}: with bounds {} searches, without {}",
                work[0].searches,
                cold.searches
            );
        }
        assert!(understated > 0, "{name}: an understated δ went unnoticed");
    }
}

/// The fine grid near the surface (`src/distance/fine.rs`) changes no distance on real and
/// bundled models, wide and filter-like clouds, and saves searches; its bounds bracket the
/// exact signed distance within half a sub-cube's diagonal.
#[test]
fn fine_grid_pairs_give_the_reference_distances() {
    for (hand, object) in [(ALLEGRO, MUSTARD), (BUNDLED_HAND, BUNDLED_BOTTLE)] {
        let s = setup(hand, object, 300, 12);
        let cloud = filter_like(&s, 3);
        let field = &s.scene.field;
        let fine = FineGrid::new(field);
        let sets = s.scene.sets.len();
        let links = s.scene.link_sets().len();
        let d_max = s.scene.params.d_max;
        for (name, particles) in [("wide", &s.particles[..]), ("filter-like", &cloud[..300])] {
            let (reference, _) = all_pairs(&s, particles, pair_distance_reference);
            let (_, cold) = all_pairs(&s, particles, pair_distance_counted);
            let mut work = QueryStats::default();
            for (k, r) in reference.iter().enumerate() {
                let (i, j) = (k / sets, k % sets);
                if j >= links && !s.active[j - links] {
                    continue;
                }
                let set = &s.scene.sets[j];
                let t = particles[i].inverse() * s.link_poses[set.link];
                let coherence = PairCoherence {
                    warm: None,
                    reference: None,
                    fine: Some(&fine),
                };
                let fast = pair_distance_coherent(field, &t, set, d_max, &coherence, &mut work);
                assert_eq!(
                    fast.distance, r.distance,
                    "{object} {name}: particle {i} set {j}"
                );
            }
            assert!(
                work.searches < cold.searches,
                "{object} {name}: with the fine grid {} searches, without {}",
                work.searches,
                cold.searches
            );
        }
        assert!(fine.filled() > 0, "{object}: no fine value computed");
        let half_diagonal = 0.5 * 3f32.sqrt() * field.grid.cell / FINE_SUBDIVISION as f32;
        let mut g = super::rng(5);
        let pad = glam::Vec3::splat(0.01);
        let mut inside_grid = 0;
        for _ in 0..3000 {
            let p = super::random_in_box(&mut g, field.aabb_min - pad, field.aabb_max + pad);
            if let Some((lo, hi)) = fine.bounds(field, p) {
                inside_grid += 1;
                let sd = field.signed_distance(p);
                assert!(
                    lo <= sd && sd <= hi,
                    "{object}: {lo} <= {sd} <= {hi} at {p}"
                );
                assert!(
                    hi - lo <= 2.0 * half_diagonal + 1e-5,
                    "{object}: bounds {lo}..{hi} wider than a sub-cube"
                );
            }
        }
        assert!(
            inside_grid > 2500,
            "{object}: {inside_grid} points in the grid"
        );
    }
}

/// A timing case: name, particles, link poses, sensor flags.
type Case<'a> = (&'a str, &'a [Pose], &'a [Pose], &'a [bool]);

/// Both loops timed in one run, interleaved, best of 7, 1,000 particles. Run alone:
/// `cargo test --release --test cpu -- --ignored --test-threads=1 timing_pair_loops --nocapture`.
#[test]
#[ignore = "timing: run alone with --ignored --test-threads=1"]
fn timing_pair_loops() {
    for (hand, object) in [(ALLEGRO, MUSTARD), (BUNDLED_HAND, BUNDLED_BOTTLE)] {
        let s = setup(hand, object, 1000, 41);
        let cloud = filter_like(&s, 7);
        // The `inhand bench` input: half the particles deeply penetrating.
        let hand_model = HandModel::load_urdf(Path::new(hand), &HandOptions::default()).unwrap();
        let bench = random_scenario(&hand_model, &s.object, &s.scene, 1000, 1).unwrap();
        let cases: [Case; 3] = [
            ("spread", &s.particles, &s.link_poses, &s.active),
            ("filter-like", &cloud, &s.link_poses, &s.active),
            (
                "bench",
                &bench.particles,
                &bench.link_poses_world,
                &bench.active_sensors,
            ),
        ];
        for (what, particles, links, active) in cases {
            let (mut t_fast, mut t_ref) = (f64::INFINITY, f64::INFINITY);
            let (mut w_fast, mut w_ref) = (QueryStats::default(), QueryStats::default());
            for _ in 0..7 {
                let t = Instant::now();
                w_fast = pairs_with(&s.scene, links, active, particles, pair_distance_counted).1;
                t_fast = t_fast.min(t.elapsed().as_secs_f64() * 1e3);
                let t = Instant::now();
                w_ref = pairs_with(&s.scene, links, active, particles, pair_distance_reference).1;
                t_ref = t_ref.min(t.elapsed().as_secs_f64() * 1e3);
            }
            let per = |w: &QueryStats| {
                format!(
                    "{} searches, {:.1} inner nodes and {:.1} triangle tests per search",
                    w.searches,
                    w.inner_nodes as f64 / w.searches as f64,
                    w.triangle_tests as f64 / w.searches as f64
                )
            };
            println!(
                "{object} x {hand}, {what}: fast {t_fast:.1} ms, reference loop {t_ref:.1} ms \
                 (ratio {:.2}); fast: {}; reference: {}",
                t_ref / t_fast,
                per(&w_fast),
                per(&w_ref)
            );
        }
    }
}

/// A "skin" sensor made of its link's samples is copied from the link's pair by the fast
/// backend: the result still matches parry (which computes every set) and equals the link's.
#[test]
fn skin_sensors_copied_from_their_link_match_parry() {
    use inhand::sim::run::SimSetup;
    use inhand::sim::TactileMode;
    use inhand::weigh::compare::{compare_pairs, Tolerance};
    use inhand::weigh::fast_cpu::FastCpuWeigher;
    use inhand::weigh::parry_ref::ParryWeigher;
    use inhand::weigh::{Weigh, WeighInput, WeighOutput};
    use std::sync::Arc;

    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 150, 21);
    let hand = HandModel::load_urdf(Path::new(BUNDLED_HAND), &HandOptions::default()).unwrap();
    let hand = SimSetup::with_tactile(hand, TactileMode::Skin).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &s.object, s.scene.params).unwrap());
    let sensors = scene.sensor_count();
    assert!(sensors > 5, "{sensors} skin sensors");
    let active: Vec<bool> = (0..sensors).map(|k| k % 3 != 1).collect();
    let input = WeighInput {
        particles: &s.particles,
        link_poses_world: &s.link_poses,
        active_sensors: &active,
        set_sigmas: &[],
    };
    let (mut fast_out, mut parry_out) = (WeighOutput::default(), WeighOutput::default());
    FastCpuWeigher::new(scene.clone())
        .weigh(&input, true, &mut fast_out)
        .unwrap();
    ParryWeigher::new(scene.clone(), &s.object)
        .unwrap()
        .weigh(&input, true, &mut parry_out)
        .unwrap();
    let c = compare_pairs(&fast_out, &parry_out, &Tolerance::default());
    assert!(c.passed(), "{}", c.summary());
    let sets = scene.sets.len();
    let links = sets - sensors;
    let mut copied = 0;
    for i in 0..s.particles.len() {
        for (k, &on) in active.iter().enumerate() {
            let sensor = &scene.sets[links + k];
            let twin = scene.sets[..links]
                .iter()
                .position(|l| l.link == sensor.link && l.points == sensor.points);
            if let (true, Some(l)) = (on, twin) {
                assert_eq!(
                    fast_out.pairs[i * sets + links + k],
                    fast_out.pairs[i * sets + l]
                );
                copied += 1;
            }
        }
    }
    assert!(copied > 100, "{copied}");
}
