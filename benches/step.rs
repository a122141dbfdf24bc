//! Criterion benchmarks of the whole filter step (`inhand bench --step` prints the same per
//! phase): groups `step/cpu/MODEL/converged/N` and `step/cpu/MODEL/wide/N` on the simulated
//! power grasp ([`inhand::sim::step_bench`]) of the bundled hand and bottle (`bundled`) and of
//! the Allegro hand with the YCB mustard bottle (`allegro-mustard`), at the particle counts of
//! the real-time targets (2,000 and 10,000). Each sample steps one tracker
//! through consecutive measurements; when they run out, a fresh tracker is built and warmed
//! up outside the timed region.
//!
//! Needs in Cargo.toml: `[[bench]] name = "step" harness = false`.

use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use inhand::filter::{Measurement, Tracker};
use inhand::sim::run::{SimBackend, SimSetup};
use inhand::sim::step_bench::{bench_setup, bench_tracker, measurements, StepCase};

/// (name, hand, object) of each model benchmarked.
const MODELS: [(&str, &str, &str); 2] = [
    (
        "bundled",
        "assets/hands/inhand_hand/inhand_hand.urdf",
        "assets/objects/bottle.obj",
    ),
    (
        "allegro-mustard",
        "assets/third_party/allegro_hand/allegro_hand_right.urdf",
        "assets/third_party/ycb/mustard_bottle.obj",
    ),
];
const PARTICLES: [usize; 2] = [2_000, 10_000];
/// Measurements of the simulated run (5 s at 20 Hz).
const MEASUREMENTS: usize = 100;
/// Untimed steps of a fresh converged tracker.
const WARMUP: usize = 3;

/// A tracker of `case` at its next measurement, rebuilt when the run is used up.
struct Stepper<'a> {
    setup: &'a SimSetup,
    measurements: &'a [Measurement],
    case: StepCase,
    particles: usize,
    tracker: Tracker,
    next: usize,
}

impl<'a> Stepper<'a> {
    fn new(
        setup: &'a SimSetup,
        measurements: &'a [Measurement],
        case: StepCase,
        particles: usize,
    ) -> Self {
        let tracker = bench_tracker(setup, case, particles, &SimBackend::Cpu).expect("tracker");
        let mut stepper = Stepper {
            setup,
            measurements,
            case,
            particles,
            tracker,
            next: 0,
        };
        stepper.warm_up();
        stepper
    }

    fn warm_up(&mut self) {
        for m in &self.measurements[..self.case.warmup(WARMUP)] {
            self.tracker.step(m).expect("step");
        }
        self.next = self.case.warmup(WARMUP);
    }

    /// `iters` timed steps.
    fn time(&mut self, iters: u64) -> Duration {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            if self.next == self.measurements.len() {
                self.tracker =
                    bench_tracker(self.setup, self.case, self.particles, &SimBackend::Cpu)
                        .expect("tracker");
                self.warm_up();
            }
            let start = Instant::now();
            self.tracker
                .step(&self.measurements[self.next])
                .expect("step");
            total += start.elapsed();
            self.next += 1;
        }
        total
    }
}

fn step(c: &mut Criterion) {
    for (model, hand, object) in MODELS {
        let setup = bench_setup(Path::new(hand), Path::new(object), MEASUREMENTS).expect("setup");
        let measured = measurements(&setup).expect("measurements");
        for case in [StepCase::Converged, StepCase::Wide] {
            let mut g = c.benchmark_group(format!("step/cpu/{model}/{}", case.name()));
            g.sample_size(10)
                .warm_up_time(Duration::from_secs(1))
                .measurement_time(Duration::from_secs(5));
            for n in PARTICLES {
                let mut stepper = Stepper::new(&setup, &measured, case, n);
                g.bench_function(BenchmarkId::from_parameter(n), |b| {
                    b.iter_custom(|iters| stepper.time(iters))
                });
            }
            g.finish();
        }
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
