//! `inhand track`: the tracker over a recording (a ROS 2 bag in MCAP) or a stream of JSON
//! lines (a file or stdin), estimates out as JSON lines and/or an MCAP with a Foxglove 3-D
//! scene. A thin layer over `inhand::io`.
//!
//! A bag written by `inhand simulate --record` carries its setup in its metadata
//! ([`inhand::io::record::RecordingMeta`]): hand, object, sensors, topics, rate and tracker
//! configuration fill in every flag not given, so `inhand track --input run.mcap` replays it.

use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use glam::{Quat, Vec3};
use inhand::filter::{BackendChoice, InitialGuess, Spread, Tracker, TrackerConfig};
use inhand::hand::{HandModel, HandOptions};
use inhand::io::bag::StepOptions;
use inhand::io::reading::JointRenames;
use inhand::io::record::{read_recording_meta, tactile_topics, RecordingMeta};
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
           from the URDF and may not be given); missing ones: error, or --hold-missing;
           names renamed by --joint-map, then --joint-prefix stripped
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

MCAP output (--output F.mcap): F.mcap, a ROS 2 bag (ros2 profile, CDR): /inhand/pose
(geometry_msgs/msg/PoseWithCovarianceStamped, covariance row-major over x y z and rotations
about the world's X Y Z), /inhand/estimate (PoseStamped), /inhand/particle_cloud (PoseArray),
/tf (world -> inhand/estimate, inhand/truth); and F.scene.mcap, Foxglove's JSON scene:
foxglove.SceneUpdate (/inhand/scene, meshes once), foxglove.FrameTransforms
(/inhand/transforms) and foxglove.PointCloud (/inhand/particles).

Bags: JointState messages carrying none of the hand's joints (another publisher's) are
skipped; subsets are merged by name (latest value per joint; a step needs every joint fresh
within --joint-staleness-ms); a joint that no message gives is an error naming the names the
messages carry. --joint-map F is a JSON object {\"incoming name\": \"URDF joint\", ...}, applied
before --joint-prefix. Header-less tactile readings (Bool, Float32, Float64) count by log time
less --tactile-latency-ms, for the step nearest them within --tactile-window-ms; a
WrenchStamped by its header stamp. Tactile-like topics that no sensor reads are listed on
stderr. A bag of `inhand simulate --record` carries hand, object, sensors, topics, rate and
tracker configuration in its metadata: `inhand track --input run.mcap` alone replays it;
flags override the metadata.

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
    #[command(flatten)]
    mesh: super::common::MeshArgs,
    /// The recording: a ROS 2 bag (MCAP, sqlite3 .db3, either zstd-compressed, or a rosbag2
    /// directory) or JSON lines, told by content; - for JSON lines on stdin.
    #[arg(long)]
    input: String,
    /// Input format (default: told by the file's content).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Where to write estimates: F.mcap (a ROS 2 bag, and the Foxglove scene in F.scene.mcap),
    /// any other name (JSON lines), - (JSON lines on stdout). Repeatable. Default: -.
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
    /// (0: every joint message carrying the hand's joints). Default: 20, or the recording's.
    /// JSON lines: every line is a step.
    #[arg(long)]
    rate: Option<f64>,
    /// Weighing backend.
    #[arg(long, value_enum, default_value = "cpu")]
    backend: BackendArg,
    /// Tactile sensors of the hand: its own (one pad per fingertip) or a skin on every
    /// phalanx (as `inhand simulate` uses by default). Default: hand, or the recording's.
    #[arg(long, value_enum)]
    sensors: Option<TactileMode>,
    /// Bag: the JointState topic. Default: /joint_states, or the recording's.
    #[arg(long)]
    joints_topic: Option<String>,
    /// Bag: the world frame of the palm pose. Default: world, or the recording's.
    #[arg(long)]
    world_frame: Option<String>,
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
    /// Bag: subtracted from the log time of a header-less tactile reading (Bool, Float32,
    /// Float64: the recorder's receive latency), milliseconds.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    tactile_latency_ms: f64,
    /// Bag: a header-less tactile reading counts for the step nearest it within this,
    /// milliseconds (several: the nearest; none: the latest before). Default: half the step
    /// period, or half the median joint period at --rate 0.
    #[arg(long)]
    tactile_window_ms: Option<f64>,
    /// Bag: the truth topic (PoseStamped), used when present. Default: /inhand/truth, or the
    /// recording's.
    #[arg(long)]
    truth_topic: Option<String>,
    /// Bag: a joint's latest value is stale after this, milliseconds; a step with a stale
    /// joint is an error unless --hold-missing.
    #[arg(long, default_value_t = 100.0)]
    joint_staleness_ms: f64,
    /// Strip this prefix from incoming joint names (e.g. rh_ for rh_index_mcp).
    #[arg(long)]
    joint_prefix: Option<String>,
    /// Rename incoming joint names by a JSON object {"incoming": "URDF joint", ...} (before
    /// --joint-prefix).
    #[arg(long)]
    joint_map: Option<PathBuf>,
    /// Hold a joint missing from a message (JSON lines) or stale (bags) at its last value,
    /// instead of an error. A joint that a bag never gives is an error all the same.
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

/// The tracker configuration: the file (else the recording's), then the flags.
fn tracker_config(args: &Args, settings: &Settings) -> inhand::Result<TrackerConfig> {
    let source = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            Some((path.display().to_string(), text))
        }
        None => settings
            .meta_config
            .clone()
            .map(|text| (format!("{} (metadata)", args.input), text)),
    };
    configure(
        args,
        source
            .as_ref()
            .map(|(name, text)| (text.as_str(), name.as_str())),
    )
}

/// The tracker configuration of `args` with `config` as `--config`'s JSON text and the name
/// its errors give it (the file; `None`: no `--config`), then the flags. The Python binding's
/// `Tracker.from_files` passes its `config` text here.
pub fn configure(args: &Args, config: Option<(&str, &str)>) -> inhand::Result<TrackerConfig> {
    let (mut config, has_init) = match config {
        None => (TrackerConfig::default(), false),
        Some((text, name)) => {
            let at = |e: serde_json::Error| {
                Error::invalid(
                    "--config",
                    format!("{name}:{}:{}: {e}", e.line(), e.column()),
                )
            };
            let value: serde_json::Value = serde_json::from_str(text).map_err(at)?;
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

fn tactile_map(
    args: &Args,
    settings: &Settings,
    hand: &HandModel,
) -> inhand::Result<Vec<(String, String)>> {
    if args.tactile.is_empty() && args.tactile_prefix.is_none() {
        return Ok(settings.meta_tactile.clone().unwrap_or_default());
    }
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
    settings: &Settings,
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
                &settings.world_frame,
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

/// What the run uses: each flag given, else the recording's metadata, else the default.
struct Settings {
    hand: PathBuf,
    object: PathBuf,
    sensors: TactileMode,
    joints_topic: String,
    world_frame: String,
    truth_topic: String,
    rate: f64,
    /// The recording's tactile topics (no tactile flag given, the recording's sensors).
    meta_tactile: Option<Vec<(String, String)>>,
    /// The recording's tracker configuration, JSON (no --config given).
    meta_config: Option<String>,
}

/// A path of the recording's metadata: as recorded (relative to the working directory),
/// else its absolute form, else relative to the recording's folder, else a bundled asset
/// (relative to the crate, as `simulate --record` names them).
fn recorded_path(
    flag: &str,
    given: &str,
    absolute: Option<&str>,
    input: &Path,
) -> inhand::Result<PathBuf> {
    let mut candidates = vec![PathBuf::from(given)];
    candidates.extend(absolute.map(PathBuf::from));
    if Path::new(given).is_relative() {
        candidates.extend(input.parent().map(|dir| dir.join(given)));
        candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join(given));
    }
    candidates
        .iter()
        .find(|p| p.exists())
        .cloned()
        .ok_or_else(|| {
            Error::invalid(
                format!("{}: metadata", input.display()),
                format!(
                    "the recording's {flag} '{given}' is not found (looked at {}): give --{flag}",
                    candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
}

/// The settings of the run from the flags and `meta` (the recording's metadata).
fn settings(args: &Args, meta: Option<&RecordingMeta>) -> inhand::Result<Settings> {
    let input = Path::new(&args.input);
    let from_meta = |flag: &str, given: &str, absolute: Option<&str>| {
        recorded_path(flag, given, absolute, input)
    };
    let hand = match (&args.hand, meta) {
        (Some(p), _) => p.clone(),
        (None, Some(m)) => from_meta("hand", &m.hand, m.hand_absolute.as_deref())?,
        (None, None) => bundled(BUNDLED_HAND),
    };
    let object = match (&args.object, meta) {
        (Some(p), _) => p.clone(),
        (None, Some(m)) => from_meta("object", &m.object, m.object_absolute.as_deref())?,
        (None, None) => bundled(BUNDLED_BOTTLE),
    };
    let meta_sensors = match meta {
        Some(m) => Some(
            <TactileMode as clap::ValueEnum>::from_str(&m.sensors, false)
                .map_err(|e| Error::invalid(format!("{}: metadata 'sensors'", args.input), e))?,
        ),
        None => None,
    };
    let sensors = args.sensors.or(meta_sensors).unwrap_or(TactileMode::Hand);
    let text = |flag: &Option<String>, recorded: Option<&String>, default: &str| {
        flag.clone()
            .or_else(|| recorded.cloned())
            .unwrap_or_else(|| default.to_owned())
    };
    Ok(Settings {
        hand,
        object,
        sensors,
        joints_topic: text(
            &args.joints_topic,
            meta.map(|m| &m.joints_topic),
            "/joint_states",
        ),
        world_frame: text(&args.world_frame, meta.map(|m| &m.world_frame), "world"),
        truth_topic: text(
            &args.truth_topic,
            meta.map(|m| &m.truth_topic),
            "/inhand/truth",
        ),
        rate: args.rate.or(meta.map(|m| m.rate_hz)).unwrap_or(20.0),
        // The recording's topics name its sensors: not those of other --sensors.
        meta_tactile: meta
            .filter(|_| Some(sensors) == meta_sensors)
            .map(|m| m.tactile.clone()),
        meta_config: meta.map(|m| m.tracker_config.clone()),
    })
}

/// Says on stderr what the recording's metadata filled in.
fn report_metadata(args: &Args, settings: &Settings) {
    let mut used = Vec::new();
    let mut note = |given: bool, what: String| {
        if !given {
            used.push(what);
        }
    };
    note(
        args.hand.is_some(),
        format!("hand {}", settings.hand.display()),
    );
    note(
        args.object.is_some(),
        format!("object {}", settings.object.display()),
    );
    note(args.sensors.is_some(), "sensors".into());
    note(args.rate.is_some(), format!("rate {} Hz", settings.rate));
    note(
        !args.tactile.is_empty()
            || args.tactile_prefix.is_some()
            || settings.meta_tactile.is_none(),
        "tactile topics".into(),
    );
    note(args.config.is_some(), "tracker configuration".into());
    note(
        args.joints_topic.is_some() && args.world_frame.is_some() && args.truth_topic.is_some(),
        "topics".into(),
    );
    if !used.is_empty() {
        eprintln!(
            "{}: from the recording's metadata (flags override): {}",
            args.input,
            used.join(", ")
        );
    }
}

/// The hand of `--hand` with the tactile sensors of `--sensors`, and the object of
/// `--object` (the bundled ones by default; no recording's metadata). The Python binding's
/// `Tracker.from_files` loads its models here.
pub fn models(args: &Args) -> inhand::Result<(Arc<HandModel>, Arc<ObjectModel>)> {
    load_models(args, &settings(args, None)?)
}

/// The hand and object that `settings` name, the object checked with `--mesh-tolerance-mm`.
fn load_models(
    args: &Args,
    settings: &Settings,
) -> inhand::Result<(Arc<HandModel>, Arc<ObjectModel>)> {
    let hand = HandModel::load_urdf(&settings.hand, &HandOptions::default())?;
    let hand = Arc::new(SimSetup::with_tactile(hand, settings.sensors)?);
    let mesh = args.mesh.options()?;
    let object = Arc::new(ObjectModel::load_with(&settings.object, Vec3::ONE, &mesh)?);
    Ok((hand, object))
}

/// The weighing backend of `--backend` (the GPU: the default adapter).
pub fn backend(args: &Args) -> inhand::Result<BackendChoice> {
    Ok(match args.backend {
        BackendArg::Cpu => BackendChoice::Cpu,
        BackendArg::Gpu => {
            let context = inhand::weigh::gpu::GpuContext::new_default()?;
            BackendChoice::Gpu {
                device: context.device.clone(),
                queue: context.queue.clone(),
            }
        }
    })
}

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    // The format by content (a renamed bag, a rosbag2 directory, a db3), unless given.
    let format = match args.format {
        Some(format) => format,
        None if inhand::io::input_format(Path::new(&args.input))?.is_bag() => FormatArg::Mcap,
        None => FormatArg::Jsonl,
    };
    let meta = match format {
        FormatArg::Mcap => read_recording_meta(Path::new(&args.input))?,
        FormatArg::Jsonl => None,
    };
    let settings = settings(&args, meta.as_ref())?;
    if meta.is_some() {
        report_metadata(&args, &settings);
    }
    let (hand, object) = load_models(&args, &settings)?;
    let config = tracker_config(&args, &settings)?;
    let backend = backend(&args)?;
    let renames = joint_renames(&args)?;
    let mut truncated = false;
    let bag = if format == FormatArg::Mcap {
        Some(read_input_bag(
            &args,
            &settings,
            renames.clone(),
            &hand,
            &mut truncated,
        )?)
    } else {
        None
    };
    let mut tracker = Tracker::new(hand.clone(), object.clone(), config, backend)?;
    let mut owned = sinks(&args, &settings, &hand, &object)?;
    let mut sinks: Vec<&mut dyn EstimateSink> = owned
        .iter_mut()
        .map(|s| s.as_mut() as &mut dyn EstimateSink)
        .collect();
    let start = Instant::now();
    let summary = match bag {
        Some(readings) => track_readings(&mut tracker, &readings, &mut sinks)?,
        None => stream(&args, renames, &hand, &mut tracker, &mut sinks)?,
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

/// The renames of incoming joint names: `--joint-map`, then `--joint-prefix`.
fn joint_renames(args: &Args) -> inhand::Result<JointRenames> {
    Ok(JointRenames {
        prefix: args.joint_prefix.clone(),
        map: match &args.joint_map {
            Some(path) => JointRenames::read_map(path)?,
            None => Default::default(),
        },
    })
}

/// Milliseconds of `flag` as nanoseconds, refused unless finite within `lo..=hi` ms.
fn millis(flag: &str, ms: f64, lo: f64, hi: f64) -> inhand::Result<i64> {
    if !(ms.is_finite() && (lo..=hi).contains(&ms)) {
        return Err(Error::invalid(
            flag,
            format!("{ms} must be a number of milliseconds in [{lo}, {hi}]"),
        ));
    }
    Ok((ms * 1e6).round() as i64)
}

/// How the bag's steps are chosen, from the flags.
fn step_options(args: &Args) -> inhand::Result<StepOptions> {
    const HOUR_MS: f64 = 3.6e6;
    Ok(StepOptions {
        tactile_latency_ns: millis(
            "--tactile-latency-ms",
            args.tactile_latency_ms,
            -HOUR_MS,
            HOUR_MS,
        )?,
        tactile_window_ns: args
            .tactile_window_ms
            .map(|w| millis("--tactile-window-ms", w, 0.0, HOUR_MS))
            .transpose()?,
        joint_staleness_ns: millis(
            "--joint-staleness-ms",
            args.joint_staleness_ms,
            0.0,
            HOUR_MS,
        )?,
    })
}

fn read_input_bag(
    args: &Args,
    settings: &Settings,
    joint_renames: JointRenames,
    hand: &HandModel,
    truncated: &mut bool,
) -> inhand::Result<Vec<inhand::io::Reading>> {
    let options = BagOptions {
        joints_topic: settings.joints_topic.clone(),
        world_frame: settings.world_frame.clone(),
        palm_frame: args.palm_frame.clone(),
        tactile: tactile_map(args, settings, hand)?,
        tactile_threshold: args.tactile_threshold,
        truth_topic: settings.truth_topic.clone(),
        rate_hz: settings.rate,
        hold_missing: args.hold_missing,
        joint_renames,
        steps: step_options(args)?,
    };
    if !(options.rate_hz.is_finite() && options.rate_hz >= 0.0) {
        return Err(Error::invalid("--rate", "must be a finite rate >= 0 Hz"));
    }
    let (readings, report) = read_bag(Path::new(&args.input), hand, &options)?;
    if let Some(cut) = &report.truncated {
        eprintln!("warning: {}: {cut}", args.input);
        *truncated = true;
    }
    report_bag(args, &options, hand, &readings, &report);
    Ok(readings)
}

/// Says on stderr what reading the bag found: ignored names, held joints, skipped
/// messages and steps, unread tactile-like topics, and the steps it gives.
fn report_bag(
    args: &Args,
    options: &BagOptions,
    hand: &HandModel,
    readings: &[inhand::io::Reading],
    report: &inhand::io::BagReport,
) {
    if !report.ignored_joints.is_empty() {
        let list: Vec<&str> = report.ignored_joints.iter().map(String::as_str).collect();
        eprintln!(
            "{}: ignored joint names (not actuated joints of '{}'; mimic joints are computed \
             from the URDF): {}",
            options.joints_topic,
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
    let steps = &report.steps;
    if steps.foreign_joint_messages > 0 {
        eprintln!(
            "{}: skipped {} messages carrying none of the hand's joints (another publisher's)",
            options.joints_topic, steps.foreign_joint_messages
        );
    }
    if steps.skipped_before_joints > 0 {
        eprintln!(
            "{}: skipped {} steps before every actuated joint was received",
            options.joints_topic, steps.skipped_before_joints
        );
    }
    if !steps.unread_tactile.is_empty() {
        let list: Vec<String> = steps
            .unread_tactile
            .iter()
            .map(|(t, k)| format!("{t} ({k})"))
            .collect();
        eprintln!(
            "warning: tactile-like topics that no sensor reads (tracking without them; map \
             them with --tactile SENSOR=TOPIC or --tactile-prefix P, sensors: {}): {}",
            hand.sensors
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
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
        options.rate_hz,
        report.chain,
        if report.has_truth { ", with truth" } else { "" }
    );
}

/// How the JSON-lines input is read (`--hold-missing`, `--tactile-threshold`).
pub fn json_lines_options(args: &Args) -> JsonLinesOptions {
    JsonLinesOptions {
        hold_missing: args.hold_missing,
        tactile_threshold: args.tactile_threshold,
    }
}

fn stream(
    args: &Args,
    renames: JointRenames,
    hand: &HandModel,
    tracker: &mut Tracker,
    sinks: &mut [&mut dyn EstimateSink],
) -> inhand::Result<RunSummary> {
    let source = if args.input == "-" {
        "stdin".to_owned()
    } else {
        args.input.clone()
    };
    let mut decoder =
        JsonLinesDecoder::new(hand, source.clone(), json_lines_options(args)).with_renames(renames);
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
