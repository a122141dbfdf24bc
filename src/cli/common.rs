//! What the subcommands share: where the bundled assets are, how a JSON configuration file is
//! read (errors that name the flag, the file, the line and the column), the weighing backend
//! flag, the object mesh checks (`--mesh-tolerance-mm`, flattened into every command taking
//! `--object`), the hand-object-scene triple of the weighing commands, the progress bar, and
//! where a `--json` object goes (stdout, or a caller's string: [`capture_json`]).
//!
//! Every subcommand imports these from here and from nowhere else, so no subcommand depends
//! on another one's module.

use std::cell::RefCell;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use inhand::filter::TrackerConfig;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::{MeshOptions, ObjectModel};
use inhand::sim::Scenario;
use inhand::weigh::WeighScene;
use inhand::{Error, Result};

/// Bundled hand, relative to the crate root.
pub const BUNDLED_HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";

/// Bundled bottle, relative to the crate root: the default object.
pub const BUNDLED_BOTTLE: &str = "assets/objects/bottle.obj";

/// Weighing backend of the tracker.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendArg {
    /// WGSL compute on the first wgpu adapter.
    Gpu,
    /// The fast CPU backend.
    Cpu,
}

/// The object mesh checks, flattened into every command that takes `--object`.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct MeshArgs {
    /// Self-intersection tolerance of the object mesh, millimetres: a crossing whose segment
    /// is at most this long and whose triangles reach at most this far behind each other is
    /// accepted with a warning (scans touch themselves by micrometres); 0 refuses every one.
    #[arg(long = "mesh-tolerance-mm", default_value_t = 0.05)]
    pub mesh_tolerance_mm: f64,
}

impl MeshArgs {
    /// The load options these flags give.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming `--mesh-tolerance-mm` for a value outside 0..=1 mm.
    pub fn options(&self) -> Result<MeshOptions> {
        MeshOptions::from_tolerance_mm("--mesh-tolerance-mm", self.mesh_tolerance_mm)
    }
}

/// The bundled object of a scenario: the box for the precision grasp, else the bottle.
pub fn bundled_object(scenario: Scenario) -> &'static str {
    match scenario {
        Scenario::PrecisionGrasp => "assets/objects/box.obj",
        _ => BUNDLED_BOTTLE,
    }
}

/// Resolves a bundled asset against the working directory, then the crate root.
pub fn bundled(path: &str) -> PathBuf {
    let here = PathBuf::from(path);
    if here.exists() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Reads a tracker configuration file; errors name the file, line and column, or the field.
pub fn read_tracker_config(path: &Path) -> Result<TrackerConfig> {
    TrackerConfig::from_json_file(path).map_err(|e| match e {
        Error::InvalidInput { field, reason } => {
            Error::invalid(format!("--tracker-config {field}"), reason)
        }
        other => other,
    })
}

/// Reads a JSON configuration file given by `flag`; errors name the file, line and column.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path, flag: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| {
        Error::invalid(
            flag,
            format!("{}:{}:{}: {e}", path.display(), e.line(), e.column()),
        )
    })
}

/// The hand, object and scene every weighing subcommand starts from.
pub struct Models {
    /// The hand.
    pub hand: HandModel,
    /// The object.
    pub object: ObjectModel,
    /// Sample sets and the object's distance field with default model parameters.
    pub scene: Arc<WeighScene>,
}

/// Loads the hand (default options) and the object (unit scale, checked as `mesh` says) and
/// builds the scene.
pub fn load_models(hand: &Path, object: &Path, mesh: &MeshArgs) -> Result<Models> {
    let hand = HandModel::load_urdf(hand, &HandOptions::default())?;
    let object = ObjectModel::load_with(object, Vec3::ONE, &mesh.options()?)?;
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default())?);
    Ok(Models {
        hand,
        object,
        scene,
    })
}

/// A progress bar on stderr for `len` units of `what` (`len` 0: set by the first
/// [`advance`]). Drawn only for a person watching: when stderr is not a terminal (a pipe, a
/// file, a test) the bar is hidden and writes nothing.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let style = ProgressStyle::with_template("[{bar:20}] {percent:>3}%  {msg} {pos}/{len}")
        .expect("the template is valid")
        .progress_chars("#>-");
    let bar = ProgressBar::with_draw_target(Some(len), target).with_style(style);
    bar.set_message(what.to_owned());
    bar
}

/// Moves `bar` to `done` of `total` (the callbacks of the run loops report both) and leaves
/// it drawn, finished, at the last one. Reports that arrive late from another thread (a
/// smaller `done`) do not move it back.
pub fn advance(bar: &ProgressBar, done: usize, total: usize) {
    bar.set_length(total as u64);
    if done as u64 > bar.position() {
        bar.set_position(done as u64);
    }
    if done == total {
        bar.finish();
    }
}

thread_local! {
    /// The `--json` text written on this thread while [`capture_json`] runs (`None`: stdout).
    static JSON_CAPTURE: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Writes a subcommand's `--json` object: a line on stdout, or, inside [`capture_json`] on
/// this thread, into its string (how the Python binding gets the object without a process).
pub fn print_json(text: &str) {
    let printed = JSON_CAPTURE.with(|capture| match capture.borrow_mut().as_mut() {
        Some(out) => {
            out.push_str(text);
            out.push('\n');
            false
        }
        None => true,
    });
    if printed {
        println!("{text}");
    }
}

/// Runs `f` (a subcommand's `run`) with its [`print_json`] output kept instead of printed;
/// returns `f`'s result and that text (empty when it wrote none). Per thread: runs on other
/// threads still print.
pub fn capture_json<R>(f: impl FnOnce() -> R) -> (R, String) {
    /// Puts the enclosing capture (or none) back, also when `f` unwinds.
    struct Restore(Option<String>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let outer = self.0.take();
            JSON_CAPTURE.with(|capture| *capture.borrow_mut() = outer);
        }
    }
    let restore = Restore(JSON_CAPTURE.with(|capture| capture.replace(Some(String::new()))));
    let result = f();
    let text = JSON_CAPTURE.with(|capture| capture.borrow_mut().take());
    drop(restore);
    (result, text.unwrap_or_default())
}
