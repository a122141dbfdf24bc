//! Criterion benchmarks of one weighing: groups `weigh/gpu/N`, `weigh/cpu/N` (fast CPU) and
//! `weigh/parry/N` (the reference), on the bundled hand and bottle with seeded inputs from the
//! cross-check scenario generator. One device, created lazily; small sample sizes so that
//! `cargo bench --bench weigh` finishes in minutes even on lavapipe.
//!
//! Needs in Cargo.toml: `[[bench]] name = "weigh" harness = false`.

use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::scenario::{random_scenario, Scenario};
use inhand::weigh::gpu::{GpuContext, GpuWeigher};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{Weigh, WeighOutput, WeighScene};

const HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const OBJECT: &str = "assets/objects/bottle.obj";
const PARTICLES: [usize; 2] = [1_000, 10_000];
const SEED: u64 = 7;

fn context() -> Option<&'static GpuContext> {
    static CONTEXT: OnceLock<Option<GpuContext>> = OnceLock::new();
    CONTEXT
        .get_or_init(|| match GpuContext::new_default() {
            Ok(ctx) => {
                eprintln!("weigh/gpu on {}", ctx.adapter_description());
                Some(ctx)
            }
            Err(err) => {
                eprintln!("*** weigh/gpu SKIPPED: {err} ***");
                None
            }
        })
        .as_ref()
}

fn bench_backend(c: &mut Criterion, group: &str, backend: &mut dyn Weigh, inputs: &[Scenario]) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    let mut out = WeighOutput::default();
    for scenario in inputs {
        let n = scenario.particles.len();
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                backend
                    .weigh(&scenario.input(), false, &mut out)
                    .expect("weigh")
            })
        });
    }
    g.finish();
}

fn weigh(c: &mut Criterion) {
    let hand = HandModel::load_urdf(Path::new(HAND), &HandOptions::default()).expect("hand");
    let object = ObjectModel::load(Path::new(OBJECT), Vec3::ONE).expect("object");
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).expect("scene"));
    let inputs: Vec<Scenario> = PARTICLES
        .iter()
        .map(|&n| random_scenario(&hand, &object, &scene, n, SEED).expect("scenario"))
        .collect();
    if let Some(ctx) = context() {
        let mut gpu = GpuWeigher::new(&ctx.device, &ctx.queue, scene.clone()).expect("gpu");
        bench_backend(c, "weigh/gpu", &mut gpu, &inputs);
    }
    bench_backend(
        c,
        "weigh/cpu",
        &mut FastCpuWeigher::new(scene.clone()),
        &inputs,
    );
    let mut parry = ParryWeigher::new(scene.clone(), &object).expect("parry");
    bench_backend(c, "weigh/parry", &mut parry, &inputs);
}

criterion_group!(benches, weigh);
criterion_main!(benches);
