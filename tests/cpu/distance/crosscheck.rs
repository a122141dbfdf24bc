//! Fast CPU (the shader's algorithm) against parry (independent), pair by pair, on real
//! models (YCB mustard bottle, Allegro hand) and the bundled ones, with the tolerances of the
//! pair algorithm: |Δd| <= 1e-5 m, equal signs beyond 1e-4 m, log-weights within 1e-4. The
//! comparison function is the library's; one test shows it rejects perturbed results.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::compare::{compare_pairs, Tolerance};
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{Weigh, WeighInput, WeighOutput, WeighScene};
use inhand::Pose;
use rand::Rng;

use super::{random_rotation, rng, ALLEGRO, BUNDLED_BOTTLE, BUNDLED_CUP, BUNDLED_HAND, MUSTARD};

/// A hand, an object and particles placed so that many pairs touch: each particle puts a
/// random object surface point within 15 mm of a random link sample.
pub struct Setup {
    pub object: ObjectModel,
    pub scene: Arc<WeighScene>,
    pub particles: Vec<Pose>,
    pub link_poses: Vec<Pose>,
    pub active: Vec<bool>,
}

pub fn setup(hand: &str, object: &str, particles: usize, seed: u64) -> Setup {
    let hand = HandModel::load_urdf(Path::new(hand), &HandOptions::default()).unwrap();
    let object = ObjectModel::load(Path::new(object), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let mut g = rng(seed);
    let q: Vec<f32> = hand
        .joint_limits()
        .iter()
        .map(|&(lo, hi)| g.random_range(lo..=hi))
        .collect();
    let link_poses = hand.link_poses_world(&Pose::IDENTITY, &q).unwrap();
    let world_samples: Vec<Vec3> = scene
        .link_sets()
        .iter()
        .flat_map(|s| {
            s.points
                .iter()
                .map(|&p| link_poses[s.link].transform_point(p))
        })
        .collect();
    let surface = &object.mesh.positions;
    let particles = (0..particles)
        .map(|_| {
            let w = world_samples[g.random_range(0..world_samples.len())];
            let s = surface[g.random_range(0..surface.len())];
            let rotation = random_rotation(&mut g);
            let offset = super::random_direction(&mut g) * g.random_range(0.0..0.015f32);
            Pose::new(rotation, w + offset - rotation * s)
        })
        .collect();
    let active = (0..scene.sensor_count())
        .map(|_| g.random::<bool>())
        .collect();
    Setup {
        object,
        scene,
        particles,
        link_poses,
        active,
    }
}

impl Setup {
    pub fn input(&self) -> WeighInput<'_> {
        WeighInput {
            particles: &self.particles,
            link_poses_world: &self.link_poses,
            active_sensors: &self.active,
            set_sigmas: &[],
        }
    }
}

fn run(w: &mut dyn Weigh, input: &WeighInput<'_>) -> WeighOutput {
    let mut out = WeighOutput::default();
    w.weigh(input, true, &mut out).unwrap();
    out
}

/// Weighs >= 100,000 pairs with both backends and asserts they agree and that the pairs
/// cover contact, penetration and deep penetration.
/// `min_deep`: pairs deeper than `d_max` expected (0 for a thin-walled object).
fn crosscheck(hand: &str, object: &str, seed: u64, min_deep: usize) {
    let probe = setup(hand, object, 1, seed);
    let n = 100_000usize.div_ceil(probe.scene.sets.len());
    let s = setup(hand, object, n, seed);
    let input = s.input();
    let fast = run(&mut FastCpuWeigher::new(s.scene.clone()), &input);
    let parry = run(
        &mut ParryWeigher::new(s.scene.clone(), &s.object).unwrap(),
        &input,
    );
    let c = compare_pairs(&fast, &parry, &Tolerance::default());
    println!("{object} x {hand}: {}", c.summary());
    assert!(c.pairs >= 100_000, "{} pairs", c.pairs);
    assert!(c.passed(), "{}", c.summary());
    let d_max = s.scene.params.d_max;
    let count = |f: &dyn Fn(f32) -> bool| fast.pairs.iter().filter(|p| f(p.distance)).count();
    let near = count(&|d| d < d_max);
    let inside = count(&|d| d < -1e-4);
    let deep = count(&|d| d < -d_max);
    println!("  pairs below d_max {near}, penetrating {inside}, deeper than d_max {deep}");
    assert!(
        near > c.pairs / 20 && inside > c.pairs / 100 && deep >= min_deep,
        "{near} {inside} {deep}"
    );
}

#[test]
fn fast_cpu_matches_parry_mustard_allegro() {
    crosscheck(ALLEGRO, MUSTARD, 31, 100);
}

#[test]
fn fast_cpu_matches_parry_bundled() {
    crosscheck(BUNDLED_HAND, BUNDLED_BOTTLE, 32, 100);
}

#[test]
fn fast_cpu_matches_parry_bundled_cup() {
    // A cup: concave, with a cavity and a wall thinner than 2 d_max (no point can be deeper
    // than d_max, both faces of the wall compete for the nearest triangle).
    crosscheck(BUNDLED_HAND, BUNDLED_CUP, 34, 0);
}

#[test]
fn comparison_rejects_perturbed_results() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 400, 33);
    let input = s.input();
    let mut fast = FastCpuWeigher::new(s.scene.clone());
    let base = run(&mut fast, &input);
    let tol = Tolerance::default();
    assert!(compare_pairs(&base, &base.clone(), &tol).passed());
    let pick = |f: &dyn Fn(f32) -> bool| base.pairs.iter().position(|p| f(p.distance)).unwrap();

    let mut a = base.clone();
    a.pairs[pick(&|d| d < 0.012)].distance += 2e-5;
    let c = compare_pairs(&base, &a, &tol);
    assert!(
        !c.passed() && c.distance_mismatches == 1 && c.sign_mismatches == 0,
        "{}",
        c.summary()
    );

    let mut a = base.clone();
    let i = pick(&|d| d < -2e-4);
    a.pairs[i].distance = -a.pairs[i].distance;
    let c = compare_pairs(&base, &a, &tol);
    assert!(
        !c.passed() && c.sign_mismatches == 1 && c.first_sign_mismatch == Some(i),
        "{}",
        c.summary()
    );

    let mut a = base.clone();
    a.pairs[3].distance = f32::NAN;
    let c = compare_pairs(&base, &a, &tol);
    assert!(!c.passed() && c.non_finite == 1, "{}", c.summary());

    let mut a = base.clone();
    let j = base.log_weights.iter().position(|w| w.abs() > 1.0).unwrap();
    a.log_weights[j] *= 1.0 + 3e-4;
    let c = compare_pairs(&base, &a, &tol);
    assert!(
        !c.passed() && c.log_weight_mismatches == 1 && c.worst_particle == Some(j),
        "{}",
        c.summary()
    );

    let mut a = base.clone();
    a.pairs.pop();
    assert!(compare_pairs(&base, &a, &tol).length_mismatch);

    // A particle shifted by 1 mm: a real weighing, rejected.
    let mut shifted = s.particles.clone();
    shifted[j].translation += Vec3::new(0.001, 0.0, 0.0);
    let moved = run(
        &mut fast,
        &WeighInput {
            particles: &shifted,
            ..input
        },
    );
    let c = compare_pairs(&base, &moved, &tol);
    assert!(
        !c.passed() && c.worst_particle == Some(j),
        "{}",
        c.summary()
    );
}

/// Timing of one weighing of 1,000 particles (Allegro x mustard, bundled hand x bottle), both
/// backends, for the spread-out crosscheck particles and a filter-like cloud, and the work per
/// sample. Run alone: `cargo test --release --test cpu -- --ignored --test-threads=1 timing
/// --nocapture`.
#[test]
#[ignore = "timing: run alone with --ignored --test-threads=1"]
fn timing_1000_particles() {
    for (hand, object) in [(ALLEGRO, MUSTARD), (BUNDLED_HAND, BUNDLED_BOTTLE)] {
        let s = setup(hand, object, 1000, 41);
        let cloud = filter_like(&s, 7);
        for (what, particles) in [("spread", &s.particles), ("filter-like", &cloud)] {
            let input = WeighInput {
                particles,
                ..s.input()
            };
            let mut fast = FastCpuWeigher::new(s.scene.clone());
            let mut parry = ParryWeigher::new(s.scene.clone(), &s.object).unwrap();
            let (mut out_fast, mut out_parry) = (WeighOutput::default(), WeighOutput::default());
            let best = |w: &mut dyn Weigh, out: &mut WeighOutput| {
                w.weigh(&input, true, out).unwrap();
                (0..5)
                    .map(|_| {
                        let t = Instant::now();
                        w.weigh(&input, true, out).unwrap();
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let t_fast = best(&mut fast, &mut out_fast);
            let t_parry = best(&mut parry, &mut out_parry);
            let c = compare_pairs(&out_fast, &out_parry, &Tolerance::default());
            assert!(c.passed(), "{}", c.summary());
            let w = fast.measure_work(&input).unwrap();
            let pairs = w.pairs_culled + w.pairs_evaluated;
            println!(
                "{object} x {hand}, {what}: {} sets, {} threads: fast {t_fast:.1} ms, parry \
                 {t_parry:.1} ms; culled {:.1}% of {pairs} pairs; {} samples, {:.2}% searched; \
                 {:.1} inner nodes and {:.1} triangle tests per search",
                s.scene.sets.len(),
                rayon::current_num_threads(),
                100.0 * w.pairs_culled as f64 / pairs as f64,
                w.samples,
                100.0 * w.searches as f64 / w.samples as f64,
                w.inner_nodes as f64 / w.searches as f64,
                w.triangle_tests as f64 / w.searches as f64,
            );
        }
    }
}

/// 1,000 particles around one contact configuration (σ 5 mm, 0.05 rad): what a tracking filter
/// weighs every step, unlike the spread-out crosscheck particles.
pub fn filter_like(s: &Setup, seed: u64) -> Vec<Pose> {
    let mut g = rng(seed);
    let centre = s.particles[0];
    let normal = |g: &mut rand::rngs::StdRng, sigma: f32| -> f32 {
        g.sample::<f32, _>(rand_distr::StandardNormal) * sigma
    };
    (0..1000)
        .map(|_| {
            let v = [0.005, 0.005, 0.005, 0.05, 0.05, 0.05].map(|sg| normal(&mut g, sg));
            centre * Pose::exp(v)
        })
        .collect()
}
