//! `inhand bench --step`: the whole tracker step on the simulated power grasp
//! ([`inhand::sim::step_bench`]), per phase, for each case, backend and particle count, in
//! one run: the median and the 95th percentile of the step, the median milliseconds of each
//! phase and its share of the step; on the GPU backend also the step without the wait for the
//! device (what the host's CPU pays). The load average is printed (and kept in the JSON)
//! before the run: on a shared machine it says how much the numbers can be trusted.

use std::process::ExitCode;

use inhand::sim::run::SimBackend;
use inhand::sim::step_bench::{
    bench_setup_with, measurements, run_case_measured, StepCase, StepSummary,
};
use inhand::weigh::gpu::GpuContext;
use inhand::{Error, Result};

use super::bench_args::Args;

#[derive(serde::Serialize)]
struct Row {
    case: StepCase,
    backend: String,
    particles: usize,
    /// The process's CPU seconds per timed step, all threads (`null` without `/proc`).
    cpu_seconds_per_step: Option<f64>,
    #[serde(flatten)]
    summary: StepSummary,
}

#[derive(serde::Serialize)]
struct Report {
    hand: String,
    object: String,
    threads: usize,
    /// `/proc/loadavg`'s 1, 5 and 15 minute load averages before the run (empty where
    /// there is none).
    load_average: Vec<f64>,
    adapter: String,
    results: Vec<Row>,
}

/// One report line (module docs).
fn line(row: &Row) -> String {
    let s = &row.summary;
    let ms = |x: f64| x * 1e3;
    let mut text = format!(
        "step {:<9} {:<4} N = {:>7}  step {:>9.2} ms ({:>6.1} steps/s, {:>6.2} µs/particle)  \
         p95 {:>9.2} ms",
        row.case.name(),
        row.backend,
        row.particles,
        ms(s.step_seconds),
        1.0 / s.step_seconds.max(1e-12),
        s.step_seconds * 1e6 / row.particles as f64,
        ms(s.p95_step_seconds),
    );
    if let Some(cpu) = row.cpu_seconds_per_step {
        text += &format!("  cpu {:.1} ms/step", ms(cpu));
    }
    for ((phase, seconds), (_, share)) in s.phases.iter().zip(s.shares()) {
        text += &format!(
            "  {} {:.2} ({:.0}%)",
            phase.name(),
            ms(*seconds),
            share * 100.0
        );
    }
    if row.backend == "gpu" {
        text += &format!(
            "  | host (no device wait) {:.2} ms, device wait {:.2} ms",
            ms(s.host_seconds),
            ms(s.device_wait_seconds)
        );
    }
    text
}

/// The 1, 5 and 15 minute load averages of `/proc/loadavg` (empty where it cannot be read).
fn load_average() -> Vec<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .map(|text| {
            text.split_whitespace()
                .take(3)
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .unwrap_or_default()
}

/// The backends named in `--backends`, and the GPU adapter's description ("none" without).
fn backend_choices(backends: &[String]) -> Result<(Vec<(String, SimBackend)>, String)> {
    let mut adapter = "none".to_owned();
    let mut choices = Vec::new();
    for name in backends {
        let backend = if name == "gpu" {
            let ctx = GpuContext::new_default()?;
            adapter = ctx.adapter_description();
            SimBackend::Gpu {
                device: ctx.device,
                queue: ctx.queue,
            }
        } else {
            SimBackend::Cpu
        };
        choices.push((name.clone(), backend));
    }
    Ok((choices, adapter))
}

/// Runs `inhand bench --step`.
pub fn run(args: &Args) -> Result<ExitCode> {
    if args.steps == 0 {
        return Err(Error::invalid("--steps", "must be at least 1"));
    }
    let backends: Vec<String> = args
        .backends
        .clone()
        .unwrap_or_else(|| vec!["cpu".to_owned()]);
    if let Some(b) = backends
        .iter()
        .find(|b| !matches!(b.as_str(), "gpu" | "cpu"))
    {
        return Err(Error::invalid(
            "--backends",
            format!("'{b}': the step bench runs the tracker on gpu or cpu"),
        ));
    }
    let cases = args
        .cases
        .iter()
        .map(|c| StepCase::parse(c))
        .collect::<Result<Vec<_>>>()?;
    let longest = cases
        .iter()
        .map(|c| c.warmup(args.warmup) + args.steps)
        .max()
        .unwrap_or(0);
    let setup = bench_setup_with(&args.hand, &args.object, longest, &args.mesh.options()?)?;
    let measured = measurements(&setup)?;
    let (choices, adapter) = backend_choices(&backends)?;
    let load = load_average();
    if !args.json {
        let shown: Vec<String> = load.iter().map(|l| format!("{l:.2}")).collect();
        println!(
            "load average before the run (1, 5, 15 min): {}",
            if shown.is_empty() {
                "unknown".to_owned()
            } else {
                shown.join(" ")
            }
        );
        println!(
            "step bench: hand {}, object {}, {} sets; {} threads; adapter {adapter}; median of {} \
             steps (ms, share of the step)",
            args.hand.display(),
            args.object.display(),
            setup.scene.sets.len(),
            rayon::current_num_threads(),
            args.steps
        );
    }
    let mut results = Vec::new();
    for &case in &cases {
        for &n in &args.particles {
            for (name, backend) in &choices {
                let run = run_case_measured(
                    &setup,
                    &measured,
                    case,
                    n,
                    backend,
                    args.warmup,
                    args.steps,
                )?;
                let row = Row {
                    case,
                    backend: name.clone(),
                    particles: n,
                    cpu_seconds_per_step: run.cpu_seconds_per_step,
                    summary: StepSummary::of(&run.times),
                };
                if !args.json {
                    println!("{}", line(&row));
                }
                results.push(row);
            }
        }
    }
    if args.json {
        let report = Report {
            hand: args.hand.display().to_string(),
            object: args.object.display().to_string(),
            threads: rayon::current_num_threads(),
            load_average: load,
            adapter,
            results,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::invalid("--json", e.to_string()))?;
        println!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
