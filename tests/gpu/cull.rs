//! GPU tests: pass 1's culling (the coarse grid's bounds, the cloud's reference bounds, warm
//! starts: `shaders/pair_distance.wgsl`) on the clouds of a recorded run. A tracker on the
//! simulated power grasp (`inhand::sim::step_bench`: the bundled hand and bottle, and the
//! Allegro with the YCB mustard bottle), converged and wide clouds, weighs every step through
//! a checking weigher: the culled GPU weigher (reference bounds placed for its >= 64
//! particles, the hints of the cloud's previous weighing), the same weigher with the culling
//! off, and the parry reference. At every weighing the culled pairs must equal the unculled
//! ones bit for bit and pass the crosscheck's tolerances against parry, and the culled
//! weighing must do less work by the counters read back from the GPU.
//! `perturbed_culled_results_are_rejected` shows the comparisons have teeth.

use std::path::Path;
use std::sync::{Arc, Mutex};

use inhand::filter::BackendChoice;
use inhand::sim::run::SimSetup;
use inhand::sim::step_bench::{bench_setup, bench_tracker_with, measurements, StepCase};
use inhand::weigh::compare::{compare_pairs, Comparison, Tolerance};
use inhand::weigh::gpu::{GpuWeigher, GpuWeigherOptions, GpuWork, REFERENCE_MIN_PARTICLES};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{PairHints, Weigh, WeighInput, WeighOutput};
use inhand::Result;

use super::common::gpu;

const HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const BOTTLE: &str = "assets/objects/bottle.obj";
const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";
const MUSTARD: &str = "assets/third_party/ycb/mustard_bottle.obj";

/// Particles: above the threshold for reference bounds, small enough for lavapipe.
const PARTICLES: usize = 96;
/// Steps per case (the first has no hints yet).
const STEPS: usize = 4;

/// One checked weighing.
struct Record {
    particles: usize,
    hinted: bool,
    culled: GpuWork,
    plain: GpuWork,
    /// Whether the culled and unculled pairs and log-weights are the same bits.
    identical: bool,
    /// Culled GPU against parry.
    against_parry: Comparison,
}

/// What the checking weigher leaves for the test.
#[derive(Default)]
struct Log {
    records: Vec<Record>,
    /// The culled and the parry output of the last weighing.
    last: Option<(WeighOutput, WeighOutput)>,
}

/// Weighs on the culled GPU weigher (its output drives the tracker) and checks it against the
/// unculled one and parry.
struct Checking {
    culled: GpuWeigher,
    plain: GpuWeigher,
    parry: ParryWeigher,
    log: Arc<Mutex<Log>>,
}

fn same_bits(a: &WeighOutput, b: &WeighOutput) -> bool {
    let bits = |o: &WeighOutput| -> Vec<u32> {
        o.pairs
            .iter()
            .flat_map(|p| [p.distance.to_bits(), p.sample_index])
            .chain(o.log_weights.iter().map(|w| w.to_bits()))
            .collect()
    };
    bits(a) == bits(b)
}

impl Weigh for Checking {
    fn name(&self) -> String {
        "checked gpu".into()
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
        self.culled.weigh_hinted(input, hints, true, out)?;
        let mut plain = WeighOutput::default();
        self.plain.weigh(input, true, &mut plain)?;
        let mut parry = WeighOutput::default();
        self.parry.weigh(input, true, &mut parry)?;
        let mut log = self.log.lock().unwrap();
        log.records.push(Record {
            particles: input.particles.len(),
            hinted: !hints.pairs.is_empty(),
            culled: self.culled.last_work(),
            plain: self.plain.last_work(),
            identical: same_bits(out, &plain),
            against_parry: compare_pairs(out, &parry, &Tolerance::default()),
        });
        log.last = Some((out.clone(), parry));
        if !want_pairs {
            out.pairs.clear();
        }
        Ok(())
    }
}

/// Steps a tracker of `case` on `setup` through the checking weigher; its log.
fn run(setup: &SimSetup, case: StepCase) -> Option<Log> {
    let ctx = gpu()?;
    let gpu_weigher = |cull| {
        let options = GpuWeigherOptions {
            cull,
            ..Default::default()
        };
        GpuWeigher::with_options(&ctx.device, &ctx.queue, setup.scene.clone(), options).unwrap()
    };
    let log = Arc::new(Mutex::new(Log::default()));
    let checking = Checking {
        culled: gpu_weigher(true),
        plain: gpu_weigher(false),
        parry: ParryWeigher::new(setup.scene.clone(), &setup.object).unwrap(),
        log: log.clone(),
    };
    let measured = measurements(setup).unwrap();
    let backend = BackendChoice::Custom(Box::new(checking));
    let mut tracker = bench_tracker_with(setup, case, PARTICLES, backend).unwrap();
    for m in &measured[..STEPS] {
        tracker.step(m).unwrap();
    }
    drop(tracker);
    Some(Arc::try_unwrap(log).ok()?.into_inner().unwrap())
}

/// Runs both cases on `hand` + `object` and asserts every weighing.
fn check(hand: &str, object: &str) {
    if gpu().is_none() {
        return;
    }
    let setup = bench_setup(Path::new(hand), Path::new(object), STEPS + 4).unwrap();
    for case in [StepCase::Converged, StepCase::Wide] {
        let log = run(&setup, case).expect("the tracker gave its weigher back");
        let label = format!("{} {}", setup.hand.name, case.name());
        let hinted: Vec<&Record> = log.records.iter().filter(|r| r.hinted).collect();
        // The culling ran as a tracker runs it: hints from the last weighing, >= 64 particles.
        assert!(
            hinted.len() + 1 >= STEPS,
            "{label}: {} of {} weighings hinted",
            hinted.len(),
            log.records.len()
        );
        for (k, r) in log.records.iter().enumerate() {
            eprintln!(
                "{label} weighing {k}: N = {}, hinted {}, searches {} -> {}, BVH nodes {} -> {}, \
                 triangle tests {} -> {}; vs parry: {}",
                r.particles,
                r.hinted,
                r.plain.searches,
                r.culled.searches,
                r.plain.nodes,
                r.culled.nodes,
                r.plain.triangle_tests,
                r.culled.triangle_tests,
                r.against_parry.summary()
            );
            assert!(
                r.particles >= REFERENCE_MIN_PARTICLES,
                "{label}: N = {}",
                r.particles
            );
            assert!(
                r.identical,
                "{label} weighing {k}: culling changed the pairs"
            );
            assert!(
                r.against_parry.passed(),
                "{label} weighing {k}: GPU vs parry: {}",
                r.against_parry.summary()
            );
            assert!(
                r.culled.searches < r.plain.searches && r.culled.nodes < r.plain.nodes,
                "{label} weighing {k}: the culling saved nothing ({:?} vs {:?})",
                r.culled,
                r.plain
            );
        }
        // Warm starts and reference bounds on a coherent cloud: far fewer nodes (measured:
        // 0.28-0.35 of the plain loop's, 0.46 on the Allegro's converged cloud).
        let nodes = |f: fn(&Record) -> u32| hinted.iter().map(|r| f(r) as u64).sum::<u64>();
        let (culled, plain) = (nodes(|r| r.culled.nodes), nodes(|r| r.plain.nodes));
        assert!(
            culled * 2 < plain,
            "{label}: hinted weighings visit {culled} of {plain} nodes"
        );
        // A real cloud: the weighing told particles apart.
        let (out, _) = log.last.as_ref().unwrap();
        let w = &out.log_weights;
        assert!(
            w.iter().any(|&x| x != w[0]),
            "{label}: all log-weights equal"
        );
    }
}

#[test]
fn culled_gpu_matches_unculled_and_parry_on_recorded_clouds() {
    check(HAND, BOTTLE);
}

#[test]
fn culled_gpu_matches_unculled_and_parry_on_the_allegro() {
    check(ALLEGRO, MUSTARD);
}

#[test]
fn perturbed_culled_results_are_rejected() {
    if gpu().is_none() {
        return;
    }
    let setup = bench_setup(Path::new(HAND), Path::new(BOTTLE), STEPS + 4).unwrap();
    let log = run(&setup, StepCase::Converged).unwrap();
    let (culled, parry) = log.last.unwrap();
    let tol = Tolerance::default();
    assert!(compare_pairs(&culled, &parry, &tol).passed());
    let i = culled
        .pairs
        .iter()
        .position(|p| p.distance.abs() > 1e-3 && p.distance.abs() < 0.01)
        .expect("a pair clear of the surface, within the cutoff");
    let mut shifted = culled.clone();
    shifted.pairs[i].distance += 2e-5;
    assert!(
        !compare_pairs(&shifted, &parry, &tol).passed(),
        "a 20 µm error passed"
    );
    let mut flipped = culled.clone();
    flipped.pairs[i].distance = -flipped.pairs[i].distance;
    assert!(
        !compare_pairs(&flipped, &parry, &tol).passed(),
        "a flipped sign passed"
    );
    // The bit-for-bit check sees what the tolerance lets through: one ulp, another sample.
    let mut ulp = culled.clone();
    ulp.pairs[i].distance = f32::from_bits(ulp.pairs[i].distance.to_bits() + 1);
    assert!(compare_pairs(&ulp, &parry, &tol).passed());
    assert!(!same_bits(&ulp, &culled), "a 1-ulp change went unseen");
    let mut other = culled.clone();
    other.pairs[i].sample_index ^= 1;
    assert!(!same_bits(&other, &culled), "another sample went unseen");
}
