//! `inhand track`: the tracker over a recording (a ROS 2 bag in MCAP) or a stream of JSON
//! lines (a file or stdin), estimates out as JSON lines and/or an MCAP with a Foxglove 3-D
//! scene. A thin layer over `inhand::io`.

use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use glam::{Quat, Vec3};
use inhand::filter::{BackendChoice, InitialGuess, Spread, Tracker, TrackerConfig};
use inhand::hand::{HandModel, HandOptions};
use inhand::io::record::tactile_topics;
use inhand::io::scene::McapSink;
use inhand::io::{
    read_bag, track_readings, track_stream, BagOptions, EstimateSink, JsonLinesDecoder,
    JsonLinesOptions, JsonLinesSink, OnError, RunSummary,
};
use inhand::object::ObjectModel;
use inhand::sim::run::SimSetup;
use inhand::sim::TactileMode;
use inhand::{Error, Pose};

use super::common::{bundled, BackendArg, BUNDLED_BOTTLE, BUNDLED_HAND};

const JSON_LINES_HELP: &str = "\
JSON-lines input (--input F.jsonl or -), one measurement per line:
  {\"t\": 0.05, \"joints\": {\"index_mcp\": 0.4, ...}, \"palm\": {\"p\": [x, y, z], \"q\": [x, y, z, w]},
   \"tactile\": {\"index_distal\": true, \"thumb_distal\": 2.5}, \"truth\": {\"p\": [...], \"q\": [...]}}
  t        seconds, required, never decreasing
  joints   radians (metres: prismatic) by name, every actuated joint (mimic joints are computed
           from the URDF and may not be given); missing ones: error, or --hold-missing
  palm     optional: the URDF root link in the world (metres, unit quaternion x y z w); a line
           without it keeps the previous palm (the world frame on the first line)
  tactile  optional: sensor -> true/false, or a force in newtons (contact above
           --tactile-threshold); sensors not given are not in contact
  truth    optional: the object's true pose, passed to the outputs
  Blank lines are ignored; any other field is an error. One estimate line is written and
  flushed per input line; a bad line is reported on stderr (naming the line and field) and
  answered by {\"line\": n, \"error\": \"...\"}, then --on-error skip|stop decides.

Estimate lines (--output F.jsonl or -):
  {\"line\": n (JSON-lines input), \"t\": s, \"stamp_ns\": ns, \"pose\": {\"p\": [..], \"q\": [..]},
   \"covariance\": 6x6 [v (m), w (rad)], \"ess\", \"plausible\", \"plausible_now\", \"acquired\",
   \"contradicting_links\": [{\"link\", \"distance_m\"}], \"log_likelihood\", \"best_log_likelihood\",
   \"switched\", \"recovered\", \"contacts\", \"mean\": {\"p\", \"q\"}, \"truth\" (when known)}

MCAP output (--output F.mcap): geometry_msgs/msg/PoseStamped on /inhand/estimate (CDR), and
Foxglove's foxglove.SceneUpdate (/inhand/scene, meshes once), foxglove.FrameTransforms
(/inhand/transforms) and foxglove.PointCloud (/inhand/particles), JSON-encoded.

Exit status: 0, 1 when lines were skipped or the bag was cut short (read up to the cut), 2 on
an error.";

/// Input format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// A ROS 2 bag: MCAP, sqlite3 db3, either zstd-compressed, or a rosbag2 directory.
    Mcap,
    /// JSON lines.
    Jsonl,
}

/// What to do with a bad JSON line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnErrorArg {
    /// Report it and go on.
    Skip,
    /// Report it and stop (exit status 2).
    Stop,
}

/// Arguments of `inhand track`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = JSON_LINES_HELP)]
pub struct Args {
    /// URDF hand (default: the bundled hand).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Object mesh, OBJ or STL in metres (default: the bundled bottle).
    #[arg(long)]
    object: Option<PathBuf>,
    /// The recording: a ROS 2 bag (MCAP, sqlite3 .db3, either zstd-compressed, or a rosbag2
    /// directory) or JSON lines, told by content; - for JSON lines on stdin.
    #[arg(long)]
    input: String,
    /// Input format (default: told by the file's content).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Where to write estimates: F.mcap (PoseStamped + Foxglove scene), any other name (JSON
    /// lines), - (JSON lines on stdout). Repeatable. Default: -.
    #[arg(long)]
    output: Vec<String>,
    /// Initial guess of the object pose in the world: "x y z qx qy qz qw" (metres, unit
    /// quaternion). Required unless --config has an "init".
    #[arg(long, allow_hyphen_values = true)]
    init: Option<String>,
    /// σ of the initial cloud's position, millimetres (with --init).
    #[arg(long, default_value_t = 10.0)]
    init_sigma_mm: f32,
    /// σ of the initial cloud's rotation, degrees (with --init).
    #[arg(long, default_value_t = 10.0)]
    init_sigma_deg: f32,
    /// Tracker parameters as JSON (any subset of `inhand::filter::TrackerConfig`'s fields).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Particles (overrides --config).
    #[arg(long)]
    particles: Option<usize>,
    /// Seed (overrides --config).
    #[arg(long)]
    seed: Option<u64>,
    /// Tracker rate on a bag, Hz: one step per tick, on the joint message nearest the tick
    /// (0: every joint message). JSON lines: every line is a step.
    #[arg(long, default_value_t = 20.0)]
    rate: f64,
    /// Weighing backend.
    #[arg(long, value_enum, default_value = "cpu")]
    backend: BackendArg,
    /// Tactile sensors of the hand: its own (one pad per fingertip) or a skin on every
    /// phalanx (as `inhand simulate` uses by default).
    #[arg(long, value_enum, default_value = "hand")]
    sensors: TactileMode,
    /// Bag: the JointState topic.
    #[arg(long, default_value = "/joint_states")]
    joints_topic: String,
    /// Bag: the world frame of the palm pose.
    #[arg(long, default_value = "world")]
    world_frame: String,
    /// Bag: the palm frame in TF (default: the URDF's root link).
    #[arg(long)]
    palm_frame: Option<String>,
    /// Bag: a tactile sensor's topic, SENSOR=TOPIC (Bool, Float32, Float64 or WrenchStamped).
    /// Repeatable.
    #[arg(long)]
    tactile: Vec<String>,
    /// Bag: every sensor S of the hand on the topic PREFIX/S (characters a topic cannot hold
    /// become _), as `inhand simulate --record` writes them under /tactile.
    #[arg(long)]
    tactile_prefix: Option<String>,
    /// Contact threshold of numeric tactile readings (force), newtons.
    #[arg(long, default_value_t = 0.5)]
    tactile_threshold: f64,
    /// Bag: the truth topic (PoseStamped), used when present.
    #[arg(long, default_value = "/inhand/truth")]
    truth_topic: String,
    /// Hold a joint missing from a message at its last value (instead of an error).
    #[arg(long)]
    hold_missing: bool,
    /// JSON lines: what to do after a bad line.
    #[arg(long, value_enum, default_value = "stop")]
    on_error: OnErrorArg,
}

fn parse_init(text: &str) -> inhand::Result<Pose> {
    let values: Vec<f32> = text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f32>()
                .map_err(|e| Error::invalid("--init", format!("'{s}' is not a number: {e}")))
        })
        .collect::<inhand::Result<_>>()?;
    let [x, y, z, qx, qy, qz, qw] = values[..] else {
        return Err(Error::invalid(
            "--init",
            format!(
                "expected 7 numbers \"x y z qx qy qz qw\", got {}",
                values.len()
            ),
        ));
    };
    let q = Quat::from_xyzw(qx, qy, qz, qw);
    if !(q.is_finite() && (q.length() - 1.0).abs() <= 1e-3) {
        return Err(Error::invalid(
            "--init",
            format!("the quaternion ({qx} {qy} {qz} {qw}) must be finite with norm 1"),
        ));
    }
    Ok(Pose::new(q, Vec3::new(x, y, z)))
}

/// The tracker configuration: the file, then the flags.
fn tracker_config(args: &Args) -> inhand::Result<TrackerConfig> {
    let (mut config, has_init) = match &args.config {
        None => (TrackerConfig::default(), false),
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let at = |e: serde_json::Error| {
                Error::invalid(
                    "--config",
                    format!("{}:{}:{}: {e}", path.display(), e.line(), e.column()),
                )
            };
            let value: serde_json::Value = serde_json::from_str(&text).map_err(at)?;
            let has_init = value.get("init").is_some();
            (serde_json::from_value(value).map_err(at)?, has_init)
        }
    };
    if let Some(n) = args.particles {
        config.particles = n;
    }
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    match &args.init {
        Some(text) => {
            config.init = InitialGuess::single(
                parse_init(text)?,
                Spread::isotropic(args.init_sigma_mm * 1e-3, args.init_sigma_deg.to_radians()),
            )
        }
        None if has_init => {}
        None => {
            return Err(Error::invalid(
                "--init",
                "is required (\"x y z qx qy qz qw\", the object's pose in the world) unless \
                 --config has an \"init\"",
            ))
        }
    }
    Ok(config)
}

fn tactile_map(args: &Args, hand: &HandModel) -> inhand::Result<Vec<(String, String)>> {
    let mut map = match &args.tactile_prefix {
        Some(prefix) => tactile_topics(hand, prefix)?,
        None => Vec::new(),
    };
    for entry in &args.tactile {
        let Some((sensor, topic)) = entry.split_once('=') else {
            return Err(Error::invalid(
                format!("--tactile {entry}"),
                "expected SENSOR=TOPIC",
            ));
        };
        map.retain(|(s, _)| s != sensor);
        map.push((sensor.to_owned(), topic.to_owned()));
    }
    Ok(map)
}

fn sinks(
    args: &Args,
    hand: &Arc<HandModel>,
    object: &Arc<ObjectModel>,
) -> inhand::Result<Vec<Box<dyn EstimateSink>>> {
    let outputs = if args.output.is_empty() {
        vec!["-".to_owned()]
    } else {
        args.output.clone()
    };
    let mut sinks: Vec<Box<dyn EstimateSink>> = Vec::new();
    for output in outputs {
        if output == "-" {
            sinks.push(Box::new(JsonLinesSink::new(std::io::stdout(), "stdout")));
        } else if output.ends_with(".mcap") {
            sinks.push(Box::new(McapSink::create(
                Path::new(&output),
                hand.clone(),
                object.clone(),
                &args.world_frame,
            )?));
        } else {
            let file = std::fs::File::create(&output).map_err(|e| Error::io(&output, e))?;
            sinks.push(Box::new(JsonLinesSink::new(
                std::io::BufWriter::new(file),
                output,
            )));
        }
    }
    Ok(sinks)
}

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    let hand_path = args.hand.clone().unwrap_or_else(|| bundled(BUNDLED_HAND));
    let object_path = args
        .object
        .clone()
        .unwrap_or_else(|| bundled(BUNDLED_BOTTLE));
    let hand = HandModel::load_urdf(&hand_path, &HandOptions::default())?;
    let hand = Arc::new(SimSetup::with_tactile(hand, args.sensors)?);
    let object = Arc::new(ObjectModel::load(&object_path, Vec3::ONE)?);
    let config = tracker_config(&args)?;
    let backend = match args.backend {
        BackendArg::Cpu => BackendChoice::Cpu,
        BackendArg::Gpu => {
            let context = inhand::weigh::gpu::GpuContext::new_default()?;
            BackendChoice::Gpu {
                device: context.device.clone(),
                queue: context.queue.clone(),
            }
        }
    };
    // The format by content (a renamed bag, a rosbag2 directory, a db3), unless given.
    let format = match args.format {
        Some(format) => format,
        None if inhand::io::input_format(Path::new(&args.input))?.is_bag() => FormatArg::Mcap,
        None => FormatArg::Jsonl,
    };
    let mut truncated = false;
    let bag = if format == FormatArg::Mcap {
        Some(read_input_bag(&args, &hand, &mut truncated)?)
    } else {
        None
    };
    let mut tracker = Tracker::new(hand.clone(), object.clone(), config, backend)?;
    let mut owned = sinks(&args, &hand, &object)?;
    let mut sinks: Vec<&mut dyn EstimateSink> = owned
        .iter_mut()
        .map(|s| s.as_mut() as &mut dyn EstimateSink)
        .collect();
    let start = Instant::now();
    let summary = match bag {
        Some(readings) => track_readings(&mut tracker, &readings, &mut sinks)?,
        None => stream(&args, &hand, &mut tracker, &mut sinks)?,
    };
    let input_seconds = summary.input_seconds();
    let wall = start.elapsed().as_secs_f64();
    eprintln!(
        "tracked {} steps ({:.2} s of input) in {wall:.2} s ({:.1} x real time; {:.2} ms per step)",
        summary.steps,
        input_seconds,
        input_seconds / wall.max(1e-9),
        1e3 * summary.step_seconds / summary.steps.max(1) as f64
    );
    if summary.skipped > 0 {
        eprintln!("skipped {} bad lines", summary.skipped);
        return Ok(ExitCode::from(1));
    }
    if truncated {
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn read_input_bag(
    args: &Args,
    hand: &HandModel,
    truncated: &mut bool,
) -> inhand::Result<Vec<inhand::io::Reading>> {
    let options = BagOptions {
        joints_topic: args.joints_topic.clone(),
        world_frame: args.world_frame.clone(),
        palm_frame: args.palm_frame.clone(),
        tactile: tactile_map(args, hand)?,
        tactile_threshold: args.tactile_threshold,
        truth_topic: args.truth_topic.clone(),
        rate_hz: args.rate,
        hold_missing: args.hold_missing,
    };
    if !(options.rate_hz.is_finite() && options.rate_hz >= 0.0) {
        return Err(Error::invalid("--rate", "must be a finite rate >= 0 Hz"));
    }
    let (readings, report) = read_bag(Path::new(&args.input), hand, &options)?;
    if let Some(cut) = &report.truncated {
        eprintln!("warning: {}: {cut}", args.input);
        *truncated = true;
    }
    if !report.ignored_joints.is_empty() {
        let list: Vec<&str> = report.ignored_joints.iter().map(String::as_str).collect();
        eprintln!(
            "{}: ignored joint names (not actuated joints of '{}'; mimic joints are computed \
             from the URDF): {}",
            args.joints_topic,
            hand.name,
            list.join(", ")
        );
    }
    if !report.never_received.is_empty() {
        let list: Vec<&str> = report.never_received.iter().map(String::as_str).collect();
        eprintln!(
            "--hold-missing: held at 0 (clamped into their limits) until first received: {}",
            list.join(", ")
        );
    }
    if report.skipped_before_tf + report.skipped_after_tf > 0 {
        eprintln!(
            "TF {}: skipped {} steps before its first transform and {} after its last",
            report.chain, report.skipped_before_tf, report.skipped_after_tf
        );
    }
    eprintln!(
        "{}: {} joint messages, {} steps at {} Hz, palm from TF {}{}",
        args.input,
        report.joint_messages,
        readings.len(),
        args.rate,
        report.chain,
        if report.has_truth { ", with truth" } else { "" }
    );
    Ok(readings)
}

fn stream(
    args: &Args,
    hand: &HandModel,
    tracker: &mut Tracker,
    sinks: &mut [&mut dyn EstimateSink],
) -> inhand::Result<RunSummary> {
    let source = if args.input == "-" {
        "stdin".to_owned()
    } else {
        args.input.clone()
    };
    let mut decoder = JsonLinesDecoder::new(
        hand,
        source.clone(),
        JsonLinesOptions {
            hold_missing: args.hold_missing,
            tactile_threshold: args.tactile_threshold,
        },
    );
    let on_error = match args.on_error {
        OnErrorArg::Skip => OnError::Skip,
        OnErrorArg::Stop => OnError::Stop,
    };
    let mut report = |message: &str| eprintln!("error: {message}");
    let summary = if args.input == "-" {
        let stdin = std::io::stdin();
        track_stream(
            tracker,
            stdin.lock(),
            &mut decoder,
            sinks,
            on_error,
            &mut report,
            &source,
        )?
    } else {
        let file = std::fs::File::open(&args.input).map_err(|e| Error::io(&args.input, e))?;
        track_stream(
            tracker,
            BufReader::new(file),
            &mut decoder,
            sinks,
            on_error,
            &mut report,
            &source,
        )?
    };
    if !decoder.never_received().is_empty() {
        let list: Vec<&str> = decoder
            .never_received()
            .iter()
            .map(String::as_str)
            .collect();
        eprintln!(
            "--hold-missing: held at 0 (clamped into their limits) until first received: {}",
            list.join(", ")
        );
    }
    Ok(summary)
}
