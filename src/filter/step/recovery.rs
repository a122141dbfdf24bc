//! Phase 10 of a step (after `implausible_steps` implausible steps), the recovery: the cloud
//! re-drawn around the kept estimate with the initial spread × `recovery_inflation`, then
//! re-weighed so that it has contacts for the next prediction. It replaces the resampling.

use rand::rngs::StdRng;

use super::cloud_state::CloudState;
use super::joint_model::JointModel;
use super::scratch::Scratch;
use super::setup::Setup;
use super::weighing::weigh_checked;
use crate::filter::particles::{perturb_about, SpreadSampler};
use crate::filter::timing::{Phase, PhaseClock};
use crate::pose::Pose;
use crate::weigh::{PairHints, Weigh, WeighInput};
use crate::Result;

/// Re-draws the cloud around the kept estimate (N centred draws from `rng`, in particle
/// order), weighs it with the kept estimate in slot N at the step's `link_poses` and adopts
/// it with its pairs; the carried log-weights start again.
#[allow(clippy::too_many_arguments)]
pub(crate) fn recover(
    setup: &Setup,
    rng: &mut StdRng,
    weigher: &mut dyn Weigh,
    state: &mut CloudState,
    joints: &JointModel,
    scratch: &mut Scratch,
    link_poses: &[Pose],
    clock: &mut PhaseClock<'_>,
) -> Result<()> {
    let config = &setup.config;
    let spread = config.init.spread.scaled(config.recovery_inflation);
    let sampler = SpreadSampler::new(&spread, "init.spread")?;
    let n = setup.particles();
    scratch.poses.clear();
    sampler.draw_centred(n, rng, &mut scratch.noise_deltas);
    let (kept, centroid) = (state.kept, setup.object.centroid);
    scratch.poses.extend(
        scratch
            .noise_deltas
            .iter()
            .map(|d| perturb_about(&kept, centroid, *d)),
    );
    scratch.poses.push(state.kept);
    clock.lap(Phase::Resampling);
    let input = WeighInput {
        particles: &scratch.poses,
        link_poses_world: link_poses,
        active_sensors: &scratch.active,
        set_sigmas: &joints.set_sigmas,
    };
    let hints = PairHints::default();
    weigh_checked(weigher, &input, &hints, setup.sets(), &mut scratch.output)?;
    clock.lap(Phase::Weighing);
    clock.add_device_wait(weigher.last_device_wait());
    state
        .cloud
        .replace_weighed(&scratch.poses[..n], &mut scratch.output.pairs);
    state.carried_log_weights.clear();
    Ok(())
}
