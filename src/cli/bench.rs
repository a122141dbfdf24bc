//! `inhand bench`: median seconds per weighing and pairs per second for each backend and
//! particle count, all backends in one run on the same inputs. With `--step`, the whole
//! tracker step per phase instead (`super::bench_step`).
//!
//! Each (backend, N) is weighed once to warm up (buffers grown, pipelines compiled), then
//! `--repetitions` times; the GPU time includes the submit, the wait and the readback of the
//! log-weights, so it is what a filter step pays. Inputs come from the cross-check scenario
//! generator (half the particles with a penetrating link), seeded.
//!
//! GPU-side time: when the adapter offers `Features::TIMESTAMP_QUERY` the bench asks for it
//! (the weigher itself never needs it) and, after the wall-clock repetitions, records the
//! same weighing `--repetitions` more times with timestamps around each pass
//! ([`GpuWeigher::record_timed`]): the median GPU time of the pair-distance pass and of the
//! particle-weight pass is printed beside the wall time. Without the feature the report says
//! so (`gpu_timing` in the JSON) and the GPU columns stay empty.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use inhand::filter::MemoryEstimate;
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::scenario::random_scenario;
use inhand::weigh::gpu::{GpuContext, GpuWeigher, GpuWeigherOptions, PassTimer, PassTimes};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{Weigh, WeighInput, WeighOutput};
use inhand::{Error, Result};

pub use super::bench_args::Args;
use super::common::{load_models, Models};

#[derive(serde::Serialize)]
struct Row {
    backend: String,
    particles: usize,
    links: usize,
    median_seconds: f64,
    pairs_per_second: f64,
    /// Median GPU time of the pair-distance pass (timestamp queries); `null` without them
    /// or for a CPU backend.
    gpu_pair_distance_seconds: Option<f64>,
    /// Median GPU time of the particle-weight pass.
    gpu_particle_weight_seconds: Option<f64>,
}

#[derive(serde::Serialize)]
struct Report {
    adapter: String,
    /// "timestamp queries", or why there are no GPU pass times.
    gpu_timing: String,
    results: Vec<Row>,
}

/// A backend under test; the GPU one is kept concrete for its timed recordings.
enum Backend {
    Gpu(Box<GpuWeigher>),
    Other(Box<dyn Weigh>),
}

impl Backend {
    fn weigh(&mut self) -> &mut dyn Weigh {
        match self {
            Backend::Gpu(w) => w.as_mut(),
            Backend::Other(w) => w.as_mut(),
        }
    }
}

/// The median of each pass's GPU time over `repetitions` timed recordings of `input`.
fn gpu_pass_times(
    weigher: &mut GpuWeigher,
    timer: &PassTimer,
    ctx: &GpuContext,
    input: &WeighInput<'_>,
    repetitions: usize,
) -> Result<PassTimes> {
    let mut pairs = Vec::with_capacity(repetitions);
    let mut weights = Vec::with_capacity(repetitions);
    for _ in 0..repetitions {
        weigher.upload(input)?;
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inhand bench timed"),
            });
        weigher.record_timed(&mut encoder, Some(&timer.timestamps()));
        timer.record_resolve(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let times = timer.read(&ctx.device, Duration::from_secs(600))?;
        pairs.push(times.pair_distance);
        weights.push(times.particle_weight);
    }
    pairs.sort();
    weights.sort();
    Ok(PassTimes {
        pair_distance: pairs[pairs.len() / 2],
        particle_weight: weights[weights.len() / 2],
    })
}

/// The GPU device of the bench, when a GPU backend is asked for, with its pass timer where
/// the adapter offers timestamp queries.
struct Gpu {
    ctx: Option<GpuContext>,
    timer: Option<PassTimer>,
    /// The adapter's description, "none" without a GPU backend.
    adapter: String,
    /// "timestamp queries", or why there are no GPU pass times.
    timing: String,
}

impl Gpu {
    /// Opens the device if `wanted`, asking for timestamp queries where the adapter offers
    /// them (the device works without).
    fn open(wanted: bool) -> Result<Gpu> {
        let ctx = if wanted {
            Some(GpuContext::with_optional_features(
                wgpu::Features::TIMESTAMP_QUERY,
            )?)
        } else {
            None
        };
        let adapter = ctx
            .as_ref()
            .map_or("none".to_owned(), GpuContext::adapter_description);
        let timer = match &ctx {
            Some(ctx)
                if ctx
                    .device
                    .features()
                    .contains(wgpu::Features::TIMESTAMP_QUERY) =>
            {
                Some(PassTimer::new(&ctx.device, &ctx.queue)?)
            }
            _ => None,
        };
        let timing = match (&ctx, &timer) {
            (None, _) => "no gpu backend".to_owned(),
            (Some(_), Some(_)) => "timestamp queries".to_owned(),
            (Some(_), None) => {
                "unavailable: the adapter does not offer TIMESTAMP_QUERY (wall time only)"
                    .to_owned()
            }
        };
        Ok(Gpu {
            ctx,
            timer,
            adapter,
            timing,
        })
    }
}

/// The backends named by `--backends` (default gpu, cpu, parry), each checked.
fn backend_names(args: &Args) -> Result<Vec<String>> {
    let names = args
        .backends
        .clone()
        .unwrap_or_else(|| ["gpu", "cpu", "parry"].map(String::from).to_vec());
    if args.repetitions == 0 {
        return Err(Error::invalid("--repetitions", "must be at least 1"));
    }
    if let Some(b) = names
        .iter()
        .find(|b| !matches!(b.as_str(), "gpu" | "cpu" | "parry"))
    {
        return Err(Error::invalid(
            "--backends",
            format!("unknown backend '{b}' (gpu, cpu, parry)"),
        ));
    }
    Ok(names)
}

/// Every particle count checked before the first weighing: 32-bit pair indices, host memory.
fn check_counts(particles: &[usize], links: usize) -> Result<()> {
    for &n in particles {
        if n.checked_mul(links).is_none_or(|p| p > u32::MAX as usize) {
            return Err(Error::invalid(
                "--particles",
                format!("{n} particles x {links} sets exceed 32-bit pair indices"),
            ));
        }
        MemoryEstimate::tracker(n, links, true).check(
            &format!("--particles {n}: {n} particles x {links} sets"),
            None,
            None,
        )?;
    }
    Ok(())
}

/// The weighers of `names` on the scene of `models`, in that order.
fn make_backends(names: &[String], gpu: &Gpu, models: &Models) -> Result<Vec<(String, Backend)>> {
    let mut backends = Vec::new();
    for name in names {
        let backend = match name.as_str() {
            "gpu" => {
                let ctx = gpu.ctx.as_ref().expect("opened for a gpu backend");
                let options = GpuWeigherOptions {
                    label: gpu.adapter.clone(),
                    ..Default::default()
                };
                Backend::Gpu(Box::new(GpuWeigher::with_options(
                    &ctx.device,
                    &ctx.queue,
                    models.scene.clone(),
                    options,
                )?))
            }
            "cpu" => Backend::Other(Box::new(FastCpuWeigher::new(models.scene.clone()))),
            _ => Backend::Other(Box::new(ParryWeigher::new(
                models.scene.clone(),
                &models.object,
            )?)),
        };
        backends.push((name.clone(), backend));
    }
    Ok(backends)
}

/// One backend on one input of `particles` particles x `links` sets: a warm-up weighing,
/// then the median of `--repetitions` timed ones, and the GPU pass times where there are.
fn time_backend(
    name: &str,
    backend: &mut Backend,
    input: &WeighInput<'_>,
    gpu: &Gpu,
    args: &Args,
    (particles, links): (usize, usize),
    out: &mut WeighOutput,
) -> Result<Row> {
    backend.weigh().weigh(input, args.with_pairs, out)?;
    let mut times = Vec::with_capacity(args.repetitions);
    for _ in 0..args.repetitions {
        let start = Instant::now();
        backend.weigh().weigh(input, args.with_pairs, out)?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let passes = match (backend, &gpu.timer, &gpu.ctx) {
        (Backend::Gpu(weigher), Some(timer), Some(ctx)) => Some(gpu_pass_times(
            weigher,
            timer,
            ctx,
            input,
            args.repetitions,
        )?),
        _ => None,
    };
    Ok(Row {
        backend: name.to_owned(),
        particles,
        links,
        median_seconds: median,
        pairs_per_second: (particles * links) as f64 / median,
        gpu_pair_distance_seconds: passes.map(|p| p.pair_distance.as_secs_f64()),
        gpu_particle_weight_seconds: passes.map(|p| p.particle_weight.as_secs_f64()),
    })
}

/// One report line of a row.
fn line(row: &Row) -> String {
    let gpu = match (
        row.gpu_pair_distance_seconds,
        row.gpu_particle_weight_seconds,
    ) {
        (Some(pairs), Some(weights)) => format!(
            "  GPU: pairs {:.3} ms + weights {:.3} ms",
            pairs * 1e3,
            weights * 1e3
        ),
        _ => String::new(),
    };
    let (n, median) = (row.particles, row.median_seconds);
    format!(
        "{:<6} N = {:>7}  L = {}  median {:>10.3} ms  {:>12.0} pairs/s  ({:.2} µs/particle){gpu}",
        row.backend,
        n,
        row.links,
        median * 1e3,
        row.pairs_per_second,
        median * 1e6 / n as f64
    )
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    if let Some(n) = args.particles.iter().find(|&&n| n == 0) {
        return Err(Error::invalid(
            "--particles",
            format!("{n}: need at least 1"),
        ));
    }
    if args.step {
        return super::bench_step::run(&args);
    }
    let backend_names = backend_names(&args)?;
    let models = load_models(&args.hand, &args.object, &args.mesh)?;
    let links = models.scene.sets.len();
    check_counts(&args.particles, links)?;
    let gpu = Gpu::open(backend_names.iter().any(|b| b == "gpu"))?;
    let mut backends = make_backends(&backend_names, &gpu, &models)?;
    if !args.json {
        println!(
            "adapter: {}; {links} sets; {} threads; GPU pass times: {}",
            gpu.adapter,
            rayon::current_num_threads(),
            gpu.timing
        );
    }
    let mut results = Vec::new();
    let mut out = WeighOutput::default();
    for &n in &args.particles {
        let scenario = random_scenario(&models.hand, &models.object, &models.scene, n, args.seed)?;
        let input = scenario.input();
        for (name, backend) in backends.iter_mut() {
            let row = time_backend(name, backend, &input, &gpu, &args, (n, links), &mut out)?;
            if !args.json {
                println!("{}", line(&row));
            }
            results.push(row);
        }
    }
    if args.json {
        let text = serde_json::to_string_pretty(&Report {
            adapter: gpu.adapter,
            gpu_timing: gpu.timing,
            results,
        })
        .map_err(|e| Error::invalid("--json", e.to_string()))?;
        println!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
