//! `inhand crosscheck`: weighs random particles on the GPU, on the parry reference and on the
//! fast CPU backend, and compares them with `weigh::compare`. Exit status 1 when a tolerance
//! is broken (GPU vs parry, or fast CPU vs parry), 2 on an error.
//!
//! The input comes from `weigh::gpu::scenario::random_scenario`: the hand at a random joint
//! configuration, about half the particles placed so that some link sample sits inside the
//! object (up to 3 d_max below the surface), the rest scattered around the hand.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use inhand::filter::MemoryEstimate;
use inhand::weigh::compare::{compare_pairs, Comparison, Tolerance};
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::scenario::{random_scenario, Scenario};
use inhand::weigh::gpu::{GpuContext, GpuWeigher, GpuWeigherOptions};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{PairDistance, Weigh, WeighOutput};
use inhand::{Error, Result};

use super::common::{load_models, Models};

/// Arguments of `inhand crosscheck`.
#[derive(clap::Args)]
pub struct Args {
    /// URDF file of the hand.
    #[arg(long)]
    pub hand: PathBuf,
    /// Object mesh (.obj or .stl, metres).
    #[arg(long)]
    pub object: PathBuf,
    #[command(flatten)]
    pub mesh: super::common::MeshArgs,
    /// Number of (particle, set) pairs to compare at least (particles = pairs / sets, rounded up).
    #[arg(long, default_value_t = 100_000)]
    pub pairs: usize,
    /// Seed of the random input.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write one JSON line per pair to this file.
    #[arg(long)]
    pub dump: Option<PathBuf>,
}

/// Weighs `scenario` (pairs included) and returns the output and the seconds it took.
pub fn timed_weigh(backend: &mut dyn Weigh, scenario: &Scenario) -> Result<(WeighOutput, f64)> {
    let mut out = WeighOutput::default();
    let start = Instant::now();
    backend.weigh(&scenario.input(), true, &mut out)?;
    Ok((out, start.elapsed().as_secs_f64()))
}

#[derive(serde::Serialize)]
struct Report {
    pairs: usize,
    adapter: String,
    band_m: f32,
    max_abs_diff_m: f32,
    sign_mismatches: usize,
    max_log_weight_rel_diff: f32,
    cpu_seconds: f64,
    gpu_seconds: f64,
}

/// The particles that give at least `pairs` pairs over `sets` sets, refused when their pairs
/// exceed 32-bit pair indices (every backend's) or the three backends' outputs held at once
/// exceed the host's memory.
fn particles_for(pairs: usize, sets: usize) -> Result<usize> {
    let particles = pairs.div_ceil(sets);
    if particles
        .checked_mul(sets)
        .is_none_or(|p| p > u32::MAX as usize)
    {
        return Err(Error::invalid(
            "--pairs",
            format!(
                "{pairs} pairs exceed the {} that 32-bit pair indices address",
                u32::MAX
            ),
        ));
    }
    let estimate = MemoryEstimate::tracker(particles, sets, true);
    MemoryEstimate {
        host_bytes: estimate.host_bytes.saturating_mul(3),
        ..estimate
    }
    .check(
        &format!("--pairs {pairs}: {particles} particles x {sets} sets on three backends"),
        None,
        None,
    )?;
    Ok(particles)
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.pairs == 0 {
        return Err(Error::invalid("--pairs", "must be at least 1"));
    }
    // Outputs first: a dump path that cannot be written fails before the weighing.
    let dump_file = args
        .dump
        .as_deref()
        .map(inhand::output::create)
        .transpose()?;
    let models = load_models(&args.hand, &args.object, &args.mesh)?;
    let sets = models.scene.sets.len();
    let particles = particles_for(args.pairs, sets)?;
    let scenario = random_scenario(
        &models.hand,
        &models.object,
        &models.scene,
        particles,
        args.seed,
    )?;
    let ctx = GpuContext::new_default()?;
    let options = GpuWeigherOptions {
        label: ctx.adapter_description(),
        ..Default::default()
    };
    let mut gpu = GpuWeigher::with_options(&ctx.device, &ctx.queue, models.scene.clone(), options)?;
    // The first submit compiles the pipelines on some drivers: warm up on one particle.
    let warm = Scenario {
        particles: scenario.particles[..1].to_vec(),
        ..scenario.clone()
    };
    timed_weigh(&mut gpu, &warm)?;
    let (on_gpu, gpu_seconds) = timed_weigh(&mut gpu, &scenario)?;
    let mut parry = ParryWeigher::new(models.scene.clone(), &models.object)?;
    let (on_parry, cpu_seconds) = timed_weigh(&mut parry, &scenario)?;
    let mut fast = FastCpuWeigher::new(models.scene.clone());
    let (on_fast, fast_seconds) = timed_weigh(&mut fast, &scenario)?;
    let tolerance = Tolerance::default();
    let gpu_vs_parry = compare_pairs(&on_gpu, &on_parry, &tolerance);
    let fast_vs_parry = compare_pairs(&on_fast, &on_parry, &tolerance);
    if let (Some(path), Some(file)) = (&args.dump, dump_file) {
        dump(path, file, &models, &scenario, &on_gpu, &on_parry)?;
    }
    let passed = gpu_vs_parry.passed() && fast_vs_parry.passed();
    if args.json {
        let report = Report {
            pairs: gpu_vs_parry.pairs,
            adapter: ctx.adapter_description(),
            band_m: tolerance.sign_band,
            max_abs_diff_m: gpu_vs_parry.max_abs_diff,
            sign_mismatches: gpu_vs_parry.sign_mismatches,
            max_log_weight_rel_diff: gpu_vs_parry.max_log_weight_rel_diff,
            cpu_seconds,
            gpu_seconds,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::invalid("--json", e.to_string()))?;
        println!("{text}");
    } else {
        print_human(&models, &ctx, &on_parry, &gpu_vs_parry, &fast_vs_parry);
        println!(
            "time: gpu {gpu_seconds:.3} s, parry {cpu_seconds:.3} s, fast cpu {fast_seconds:.3} s"
        );
        println!("{}", if passed { "PASS" } else { "FAIL" });
    }
    if !passed && args.json {
        eprintln!("tolerance broken: gpu vs parry: {}", gpu_vs_parry.summary());
        eprintln!("fast cpu vs parry: {}", fast_vs_parry.summary());
    }
    Ok(if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_human(
    models: &Models,
    ctx: &GpuContext,
    reference: &WeighOutput,
    gpu_vs_parry: &Comparison,
    fast_vs_parry: &Comparison,
) {
    let d_max = models.scene.params.d_max;
    let sets = models.scene.sets.len();
    let negative = reference.pairs.iter().filter(|p| p.distance < 0.0).count();
    let deep = reference
        .pairs
        .iter()
        .filter(|p| p.distance < -d_max)
        .count();
    let penetrating = reference
        .pairs
        .chunks(sets)
        .filter(|ps| ps.iter().any(|p| p.distance < 0.0))
        .count();
    println!("adapter: {}", ctx.adapter_description());
    println!(
        "input: {} particles x {sets} sets; {penetrating} particles with a penetrating set, \
         {negative} penetrating pairs ({deep} deeper than d_max = {d_max} m)",
        reference.log_weights.len()
    );
    println!("gpu vs parry:      {}", gpu_vs_parry.summary());
    println!("fast cpu vs parry: {}", fast_vs_parry.summary());
}

/// One line of `--dump`, keys in this order.
#[derive(serde::Serialize)]
struct DumpLine<'a> {
    particle: usize,
    link: &'a str,
    /// `null` when neither backend had a sample below d_max (culled or far).
    point_object: Option<[f32; 3]>,
    gpu_m: f32,
    cpu_m: f32,
}

/// One JSON line per pair: the sample that gave the GPU minimum (the reference's when the
/// GPU reports none), in the object frame, and both distances.
fn dump(
    path: &Path,
    file: File,
    models: &Models,
    scenario: &Scenario,
    on_gpu: &WeighOutput,
    on_cpu: &WeighOutput,
) -> Result<()> {
    let mut w = BufWriter::new(file);
    let sets = &models.scene.sets;
    for (i, particle) in scenario.particles.iter().enumerate() {
        let to_object = particle.inverse();
        for (j, set) in sets.iter().enumerate() {
            let (g, c) = (
                on_gpu.pairs[i * sets.len() + j],
                on_cpu.pairs[i * sets.len() + j],
            );
            let sample = [g.sample_index, c.sample_index]
                .into_iter()
                .find(|&k| k != PairDistance::NO_SAMPLE);
            let point = sample.map(|k| {
                let link = scenario.link_poses_world[set.link];
                (to_object * link)
                    .transform_point(set.points[k as usize])
                    .to_array()
            });
            let line = DumpLine {
                particle: i,
                link: &set.name,
                point_object: point,
                gpu_m: g.distance,
                cpu_m: c.distance,
            };
            let line = serde_json::to_string(&line)
                .map_err(|e| Error::invalid("--dump", e.to_string()))?;
            writeln!(w, "{line}").map_err(|e| Error::write(path, e))?;
        }
    }
    w.flush().map_err(|e| Error::write(path, e))
}
