//! Weighing: the paper's update step (III.B, eq. 8-13) for many particles at once.
//!
//! For every particle `i` (an object pose `T_WO`) and every sample set `j` (a hand link's
//! surface samples, or a tactile sensor's patch) the pair distance is
//! `d(i, j) = min_{s in S_j} sd_O(T_WO(i)⁻¹ · T_WL[link(j)] · s)`, clamped to `d_max`, and the
//! particle's log-weight is `Σ_links log Φ(d/σ_l) + Σ_active sensors −½ (d/σ_s)²`, each set's σ
//! widened by its own position uncertainty that step ([`WeighInput::set_sigmas`]) and the
//! sensor term made robust to misfires ([`crate::model::ModelParams::sensor_outlier`]).
//!
//! Backends implement [`Weigh`]:
//! - [`gpu::GpuWeigher`]: WGSL compute shaders through wgpu, two passes, one WGSL file each;
//! - [`fast_cpu::FastCpuWeigher`]: the production CPU backend, on all cores: the fast pair
//!   loop of `crate::distance` (the same distances as the shader's port, with less work);
//! - [`parry_ref::ParryWeigher`]: the independent reference on parry3d's `TriMesh`.
//!
//! Each pass has a CPU port of the same name, line by line, and one independent reference:
//!
//! | WGSL | CPU port | independent reference |
//! |---|---|---|
//! | `shaders/pair_distance.wgsl` | `src/distance/pair_distance.rs`: [`crate::distance::pair_distance_reference`] | [`parry_ref`] |
//! | `shaders/particle_weight.wgsl` | `src/weigh/particle_weight.rs`: [`WeighScene::log_weight_with`] | the terms against libm (`tests/cpu/model.rs`) |
//!
//! (The common WGSL files have their ports in `crate::distance`, `crate::model` and
//! `crate::pose`; the map is in the `crate::distance` docs.) All three backends read the same
//! [`WeighScene`]; they must agree within the tolerances stated in `tests/gpu/crosscheck.rs`.

pub mod compare;
pub mod fast_cpu;
pub mod gpu;
pub mod parry_ref;
mod particle_weight;
mod scene;

// The pair types live on the floor that computes them (`crate::distance`); re-exported
// here so that `inhand::weigh::PairDistance` and the other weighing paths keep working.
pub use crate::distance::{PairDistance, SampleCluster, SampleSet, SetKind};
pub use scene::WeighScene;

use std::time::Duration;

use crate::pose::Pose;
use crate::Result;

/// The per-step input of a weighing.
#[derive(Clone, Copy, Debug)]
pub struct WeighInput<'a> {
    /// Particle poses: the object pose in the world `T_WO`, one per particle.
    pub particles: &'a [Pose],
    /// Pose in the world of every hand link `T_WL`, indexed like `HandModel::links`.
    pub link_poses_world: &'a [Pose],
    /// One flag per sensor set of the scene (in `WeighScene::sensor_sets()` order):
    /// true where the tactile sensor reports contact.
    pub active_sensors: &'a [bool],
    /// Per sample set (scene order), the position σ of its points from the joints'
    /// uncertainty, metres (see `filter::uncertainty`); it widens that set's σ_l or σ_s
    /// ([`crate::model::widened_sigma`]). Empty: no uncertainty (the model's σ as they are).
    pub set_sigmas: &'a [f32],
}

/// Each particle's pairs from its last weighing, as hints for this one: `pairs` in rows of
/// `sets` pair distances, `rows[i]` the row of particle `i` (empty: row `i`). The tracker
/// passes what each (resampled, predicted) particle carries from its ancestor.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairHints<'a> {
    /// Rows of pair distances (empty: no hints).
    pub pairs: &'a [PairDistance],
    /// The row of each particle; empty: particle `i` has row `i`.
    pub rows: &'a [u32],
}

impl PairHints<'_> {
    /// The hint of particle `i` for set `j` of `sets`: its closest sample at the last
    /// weighing, if there is one.
    #[inline]
    pub fn sample(&self, i: usize, j: usize, sets: usize) -> Option<u32> {
        let row = self.rows.get(i).map_or(i, |&r| r as usize);
        self.pairs
            .get(row * sets + j)
            .map(|p| p.sample_index)
            .filter(|&k| k != PairDistance::NO_SAMPLE)
    }
}

/// The result of a weighing.
#[derive(Clone, Debug, Default)]
pub struct WeighOutput {
    /// One log-weight per particle (natural log, unnormalised, `-inf` never produced:
    /// the link term is bounded below by the cutoff and the asymptotic branch).
    pub log_weights: Vec<f32>,
    /// Pair distances, particle-major: `pairs[i * scene.sets.len() + j]`; empty unless asked for.
    pub pairs: Vec<PairDistance>,
}

/// A backend that weighs particles. Implementations keep their buffers between calls:
/// nothing is allocated per step once N stops growing.
pub trait Weigh {
    /// A short description, e.g. "gpu (llvmpipe (LLVM 15.0.6, 256 bits))" or "cpu-parry".
    fn name(&self) -> String;

    /// Weighs `input.particles` into `out` (resized to N). With `want_pairs`, `out.pairs` is
    /// filled too (N × sets), which the grasp-matrix prediction needs.
    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()>;

    /// Of the last [`Weigh::weigh`], the wall time spent waiting for a device (the GPU's
    /// work and the readback's mapping) rather than working on the calling thread; zero for
    /// backends that compute on the host. What a step costs the host's CPU is its time
    /// without this wait (`inhand bench --step`).
    fn last_device_wait(&self) -> Duration {
        Duration::ZERO
    }

    /// [`Weigh::weigh`] with hints from the particles' last weighing, which a backend may
    /// use to start its searches (the fast CPU backend searches each pair's previous closest
    /// sample first); the results are exactly those of [`Weigh::weigh`]. The default ignores
    /// the hints.
    fn weigh_hinted(
        &mut self,
        input: &WeighInput<'_>,
        hints: &PairHints<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        let _ = hints;
        self.weigh(input, want_pairs, out)
    }
}
