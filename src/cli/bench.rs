//! `inhand bench`: median seconds per weighing and pairs per second for each backend and
//! particle count, all backends in one run on the same inputs.
//!
//! Each (backend, N) is weighed once to warm up (buffers grown, pipelines compiled), then
//! `--repetitions` times; the GPU time includes the submit, the wait and the readback of the
//! log-weights, so it is what a filter step pays. Inputs come from the cross-check scenario
//! generator (half the particles with a penetrating link), seeded.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::scenario::random_scenario;
use inhand::weigh::gpu::{GpuContext, GpuWeigher, GpuWeigherOptions};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{Weigh, WeighOutput};
use inhand::{Error, Result};

use super::crosscheck::load_models;

/// Arguments of `inhand bench`.
#[derive(clap::Args)]
pub struct Args {
    /// URDF file of the hand.
    #[arg(long, default_value = "assets/hands/inhand_hand/inhand_hand.urdf")]
    pub hand: PathBuf,
    /// Object mesh (.obj or .stl, metres).
    #[arg(long, default_value = "assets/objects/bottle.obj")]
    pub object: PathBuf,
    /// Particle counts, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000")]
    pub particles: Vec<usize>,
    /// Backends, comma separated: gpu, cpu (the fast CPU backend), parry (the reference).
    #[arg(long, value_delimiter = ',', default_value = "gpu,cpu,parry")]
    pub backends: Vec<String>,
    /// Timed weighings per (backend, N) after one warm-up.
    #[arg(long, default_value_t = 5)]
    pub repetitions: usize,
    /// Also read back the pair distances (what the prediction step needs).
    #[arg(long)]
    pub with_pairs: bool,
    /// Seed of the random inputs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct Row {
    backend: String,
    particles: usize,
    links: usize,
    median_seconds: f64,
    pairs_per_second: f64,
}

#[derive(serde::Serialize)]
struct Report {
    adapter: String,
    results: Vec<Row>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.repetitions == 0 {
        return Err(Error::invalid("--repetitions", "must be at least 1"));
    }
    if let Some(n) = args.particles.iter().find(|&&n| n == 0) {
        return Err(Error::invalid(
            "--particles",
            format!("{n}: need at least 1"),
        ));
    }
    if let Some(b) = args
        .backends
        .iter()
        .find(|b| !matches!(b.as_str(), "gpu" | "cpu" | "parry"))
    {
        return Err(Error::invalid(
            "--backends",
            format!("unknown backend '{b}' (gpu, cpu, parry)"),
        ));
    }
    let models = load_models(&args.hand, &args.object)?;
    let links = models.scene.sets.len();
    let wants_gpu = args.backends.iter().any(|b| b == "gpu");
    let ctx = if wants_gpu {
        Some(GpuContext::new_default()?)
    } else {
        None
    };
    let adapter = ctx
        .as_ref()
        .map_or("none".to_owned(), GpuContext::adapter_description);
    let mut backends: Vec<(String, Box<dyn Weigh>)> = Vec::new();
    for name in &args.backends {
        let backend: Box<dyn Weigh> = match name.as_str() {
            "gpu" => {
                let ctx = ctx.as_ref().expect("created above");
                let options = GpuWeigherOptions {
                    label: adapter.clone(),
                    ..Default::default()
                };
                Box::new(GpuWeigher::with_options(
                    &ctx.device,
                    &ctx.queue,
                    models.scene.clone(),
                    options,
                )?)
            }
            "cpu" => Box::new(FastCpuWeigher::new(models.scene.clone())),
            _ => Box::new(ParryWeigher::new(models.scene.clone(), &models.object)?),
        };
        backends.push((name.clone(), backend));
    }
    if !args.json {
        println!(
            "adapter: {adapter}; {links} sets; {} threads",
            rayon::current_num_threads()
        );
    }
    let mut results = Vec::new();
    let mut out = WeighOutput::default();
    for &n in &args.particles {
        let scenario = random_scenario(&models.hand, &models.object, &models.scene, n, args.seed)?;
        let input = scenario.input();
        for (name, backend) in backends.iter_mut() {
            backend.weigh(&input, args.with_pairs, &mut out)?;
            let mut times = Vec::with_capacity(args.repetitions);
            for _ in 0..args.repetitions {
                let start = Instant::now();
                backend.weigh(&input, args.with_pairs, &mut out)?;
                times.push(start.elapsed().as_secs_f64());
            }
            times.sort_by(f64::total_cmp);
            let median = times[times.len() / 2];
            let row = Row {
                backend: name.clone(),
                particles: n,
                links,
                median_seconds: median,
                pairs_per_second: (n * links) as f64 / median,
            };
            if !args.json {
                println!(
                    "{:<6} N = {:>7}  L = {links}  median {:>10.3} ms  {:>12.0} pairs/s  ({:.2} µs/particle)",
                    row.backend,
                    n,
                    median * 1e3,
                    row.pairs_per_second,
                    median * 1e6 / n as f64
                );
            }
            results.push(row);
        }
    }
    if args.json {
        let text = serde_json::to_string_pretty(&Report { adapter, results })
            .map_err(|e| Error::invalid("--json", e.to_string()))?;
        println!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
