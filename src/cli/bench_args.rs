//! The flags of `inhand bench`, read by both of its modes: one weighing per backend
//! (`super::bench`) and the whole tracker step (`super::bench_step`). In a module of their own
//! so that `bench` calls `bench_step` and `bench_step` does not import `bench` back.

use std::path::PathBuf;

/// Arguments of `inhand bench`.
#[derive(clap::Args)]
pub struct Args {
    /// URDF file of the hand.
    #[arg(long, default_value = "assets/hands/inhand_hand/inhand_hand.urdf")]
    pub hand: PathBuf,
    /// Object mesh (.obj or .stl, metres).
    #[arg(long, default_value = "assets/objects/bottle.obj")]
    pub object: PathBuf,
    #[command(flatten)]
    pub mesh: super::common::MeshArgs,
    /// Particle counts, comma separated. Default: 1000,10000,100000; with --step, the
    /// tracker's default count (`TrackerConfig::default().particles`).
    #[arg(long, value_delimiter = ',')]
    pub particles: Vec<usize>,
    /// Backends, comma separated: gpu, cpu (the fast CPU backend), parry (the reference).
    /// Default: gpu,cpu,parry; with --step: cpu.
    #[arg(long, value_delimiter = ',')]
    pub backends: Option<Vec<String>>,
    /// Timed weighings per (backend, N) after one warm-up.
    #[arg(long, default_value_t = 5)]
    pub repetitions: usize,
    /// Time the whole tracker step per phase on the simulated power grasp instead of one
    /// weighing (FK, prediction, process noise, weighing, estimate, resampling).
    #[arg(long)]
    pub step: bool,
    /// With --step: the clouds, comma separated: converged (a held grasp), wide (a guess
    /// 20 mm / 20° off).
    #[arg(long, value_delimiter = ',', default_value = "converged,wide")]
    pub cases: Vec<String>,
    /// With --step: timed steps per (case, backend, N); the median is reported.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// With --step: untimed steps of the converged case before the timed ones (the wide case
    /// always skips only its first step).
    #[arg(long, default_value_t = 3)]
    pub warmup: usize,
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

/// The weighing bench's particle counts without `--particles`.
const WEIGHING_PARTICLES: [usize; 3] = [1000, 10_000, 100_000];

impl Args {
    /// `--particles`, or its default: with `--step`, the tracker's default count (what
    /// `simulate`, `evaluate` and `track` run), else the weighing sweep 1,000, 10,000, 100,000.
    pub fn with_default_particles(mut self) -> Args {
        if self.particles.is_empty() {
            self.particles = if self.step {
                vec![inhand::filter::TrackerConfig::default().particles]
            } else {
                WEIGHING_PARTICLES.to_vec()
            };
        }
        self
    }
}
