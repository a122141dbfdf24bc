//! `cargo bench --bench track_io`: the figures of `inhand track` (issue targets), measured in
//! one run on this machine and printed as the bench's own lines:
//!
//! 1. a 30 s, 1 kHz JointState recording (30,001 messages, with TF, one tactile topic per
//!    sensor and the truth at 1 kHz) tracked at 20 Hz with 200 particles on the CPU backend:
//!    wall time and the real-time factor (30 s / wall), reading and tracking apart;
//! 2. the size of the MCAP `inhand track` writes for the 30 s, 20 Hz run with 200
//!    particles (PoseStamped, Foxglove scene, frames, particle cloud), and of the
//!    `simulate --record` bag of that run;
//! 3. streaming latency: `inhand track --input -` in a child process, one JSON line written,
//!    its estimate line awaited, 601 times; the mean latency against the child's own mean
//!    step time (the target: latency <= 1.5 x step time).
//!
//! The 1 kHz recording interpolates the simulated 20 Hz measurements (joints and truth
//! linearly, the palm by lerp and slerp, tactile readings held): the simulated truth itself
//! costs minutes at 1 kHz, and the bench measures reading and tracking, not the simulation.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::Instant;

use inhand::filter::{BackendChoice, Tracker};
use inhand::hand::{HandModel, HandOptions};
use inhand::io::record::{tactile_topics, write_bag, write_json_lines, RecordedStep};
use inhand::io::scene::{scene_path, McapSink};
use inhand::io::{read_bag, track_readings, BagOptions};
use inhand::object::ObjectModel;
use inhand::sim::measure::SimMeasurement;
use inhand::sim::run::{run_measurements, run_tracker_config, SimSetup};
use inhand::sim::SimConfig;
use inhand::Pose;

/// CPU seconds (user + system) of this process so far, from /proc (Linux).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or(vec![], |(_, rest)| rest.split_whitespace().collect());
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

fn lerp_pose(a: &Pose, b: &Pose, u: f32) -> Pose {
    Pose::new(
        a.rotation.slerp(b.rotation, u),
        a.translation.lerp(b.translation, u),
    )
}

/// The 20 Hz measurements and truths, interpolated to `rate` Hz.
fn upsample(
    measurements: &[SimMeasurement],
    truths: &[Pose],
    dt: f32,
    rate: f32,
) -> (Vec<SimMeasurement>, Vec<Pose>) {
    let end = measurements.last().unwrap().t;
    let n = (end * rate).round() as usize + 1;
    let (mut ms, mut ts) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let t = k as f32 / rate;
        let i = ((t / dt).floor() as usize).min(measurements.len() - 2);
        let u = ((t - measurements[i].t) / dt).clamp(0.0, 1.0);
        let (a, b) = (&measurements[i], &measurements[i + 1]);
        ms.push(SimMeasurement {
            t,
            joints: a
                .joints
                .iter()
                .zip(&b.joints)
                .map(|(x, y)| x + (y - x) * u)
                .collect(),
            palm_world: lerp_pose(&a.palm_world, &b.palm_world, u),
            tactile: a.tactile.clone(),
        });
        ts.push(lerp_pose(&truths[i], &truths[i + 1], u));
    }
    (ms, ts)
}

fn steps<'a>(ms: &'a [SimMeasurement], ts: &'a [Pose]) -> Vec<RecordedStep<'a>> {
    ms.iter()
        .zip(ts)
        .map(|(measurement, truth)| RecordedStep { measurement, truth })
        .collect()
}

fn mb(path: &std::path::Path) -> f64 {
    std::fs::metadata(path).map_or(0.0, |m| m.len() as f64 / 1e6)
}

fn main() {
    // `cargo bench --no-run` only builds; `cargo test --benches` passes --bench-less args.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("track_io_bench");
    std::fs::create_dir_all(&dir).unwrap();
    let hand = HandModel::load_urdf(
        &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let object =
        ObjectModel::load(&root.join("assets/objects/bottle.obj"), glam::Vec3::ONE).unwrap();
    let config = SimConfig {
        particles: 200,
        ..SimConfig::default()
    };
    let dt = config.dt();
    let setup = SimSetup::new(Arc::new(hand), Arc::new(object), config).unwrap();
    let measurements = run_measurements(&setup, 0).unwrap();
    let truths: Vec<Pose> = setup
        .truth
        .steps()
        .map(|s| s.unwrap().object_world)
        .collect();
    let (tracker_config, _) = run_tracker_config(&setup, 0).unwrap();
    let tactile = tactile_topics(&setup.hand, "/tactile").unwrap();
    let threads = rayon::current_num_threads();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load = load.split_whitespace().next().unwrap_or("?").to_owned();
    println!(
        "track_io: bundled hand + bottle, 200 particles, CPU backend, {threads} threads \
         (load average {load})"
    );

    // 1. The 1 kHz recording.
    let (ms, ts) = upsample(&measurements, &truths, dt, 1000.0);
    let khz = dir.join("run_1khz.mcap");
    write_bag(&khz, &setup.hand, &steps(&ms, &ts)).unwrap();
    let options = BagOptions {
        tactile: tactile.clone(),
        rate_hz: 20.0,
        ..BagOptions::default()
    };
    let (cpu0, start) = (cpu_seconds(), Instant::now());
    let (readings, report) = read_bag(&khz, &setup.hand, &options).unwrap();
    let read_s = start.elapsed().as_secs_f64();
    let mut tracker = Tracker::new(
        setup.hand.clone(),
        setup.object.clone(),
        tracker_config.clone(),
        BackendChoice::Cpu,
    )
    .unwrap();
    let scene = dir.join("estimates_200.mcap");
    let mut sink =
        McapSink::create(&scene, setup.hand.clone(), setup.object.clone(), "world").unwrap();
    let summary = track_readings(&mut tracker, &readings, &mut [&mut sink]).unwrap();
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let span = summary.input_seconds();
    println!(
        "1 kHz bag: {} JointState messages ({:.1} MB), {} steps at 20 Hz over {span:.1} s",
        report.joint_messages,
        mb(&khz),
        summary.steps
    );
    println!(
        "1 kHz bag: read {read_s:.2} s + track {:.2} s = {wall:.2} s wall ({cpu:.2} s CPU): \
         {:.2} x real time ({:.1} ms per step; {:.2} s of input per CPU second)",
        wall - read_s,
        span / wall,
        1e3 * summary.step_seconds / summary.steps as f64,
        span / cpu
    );

    // 2. Sizes at 20 Hz.
    let bag20 = dir.join("run_20hz.mcap");
    write_bag(&bag20, &setup.hand, &steps(&measurements, &truths)).unwrap();
    println!(
        "sizes: track --output F.mcap (30 s, 20 Hz, 200 particles, bag + scene file): {:.2} MB; \
         simulate --record F.mcap (30 s, 20 Hz): {:.2} MB; target <= 50 MB",
        mb(&scene) + mb(&scene_path(&scene)),
        mb(&bag20)
    );

    // 3. Streaming latency through the command, line by line.
    let lines = dir.join("run_20hz.jsonl");
    write_json_lines(&lines, &setup.hand, &steps(&measurements, &truths)).unwrap();
    let config_path = dir.join("tracker.json");
    std::fs::write(
        &config_path,
        serde_json::to_string(&tracker_config).unwrap(),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(["track", "--input", "-", "--sensors", "skin", "--config"])
        .arg(&config_path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let mut output = BufReader::new(child.stdout.take().unwrap());
    let mut latencies = Vec::new();
    let mut answer = String::new();
    for line in std::fs::read_to_string(&lines).unwrap().lines() {
        let start = Instant::now();
        writeln!(input, "{line}").unwrap();
        input.flush().unwrap();
        answer.clear();
        output.read_line(&mut answer).unwrap();
        latencies.push(start.elapsed().as_secs_f64());
        assert!(answer.contains("\"pose\""), "unexpected answer: {answer}");
    }
    drop(input);
    let finished = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&finished.stderr);
    let step_ms: f64 = stderr
        .split("; ")
        .find_map(|s| {
            s.strip_suffix(" ms per step)\n")
                .or(s.strip_suffix(" ms per step)"))
        })
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(f64::NAN);
    latencies.sort_by(f64::total_cmp);
    let mean = 1e3 * latencies.iter().sum::<f64>() / latencies.len() as f64;
    let median = 1e3 * latencies[latencies.len() / 2];
    let p95 = 1e3 * latencies[latencies.len() * 95 / 100];
    println!(
        "streaming: {} lines, latency mean {mean:.2} ms (median {median:.2}, p95 {p95:.2}); \
         the child's mean step {step_ms:.2} ms: latency / step = {:.3} (target <= 1.5)",
        latencies.len(),
        mean / step_ms
    );
}
