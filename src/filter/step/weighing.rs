//! Phase 5 of a step, the weighing: the N predicted particles plus the kept
//! estimate in slot N, each with its pair per sample set, on the configured backend. Each
//! particle's pair search starts where its ancestor's ended (the same pairs result). The
//! recovery re-weighs its re-drawn cloud through [`weigh_checked`] too.

use super::cloud_state::CloudState;
use super::joint_model::JointModel;
use super::pending::Pending;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::weigh::{PairHints, Weigh, WeighInput, WeighOutput};
use crate::{Error, Result};

/// Weighs `scratch.poses` at the step's link poses into `scratch.output`, the searches
/// hinted by the cloud's pairs.
pub(crate) fn weigh_predicted(
    setup: &Setup,
    weigher: &mut dyn Weigh,
    state: &CloudState,
    joints: &JointModel,
    scratch: &mut Scratch,
    pending: &Pending,
) -> Result<()> {
    let (n, s) = (setup.particles(), setup.sets());
    let hints = PairHints {
        pairs: state.hint_pairs(n, s),
        rows: &scratch.prediction_rows,
    };
    let input = WeighInput {
        particles: &scratch.poses,
        link_poses_world: &pending.link_poses,
        active_sensors: &scratch.active,
        set_sigmas: &joints.set_sigmas,
    };
    weigh_checked(weigher, &input, &hints, s, &mut scratch.output)
}

/// One weighing with pairs, checking that the backend returned what was asked.
pub(crate) fn weigh_checked(
    weigher: &mut dyn Weigh,
    input: &WeighInput<'_>,
    hints: &PairHints<'_>,
    sets: usize,
    out: &mut WeighOutput,
) -> Result<()> {
    let poses = input.particles;
    weigher.weigh_hinted(input, hints, true, out)?;
    if out.log_weights.len() != poses.len() || out.pairs.len() != poses.len() * sets {
        return Err(Error::invalid(
            "backend",
            format!(
                "'{}' returned {} log-weights and {} pairs for {} poses x {sets} sets",
                weigher.name(),
                out.log_weights.len(),
                out.pairs.len(),
                poses.len()
            ),
        ));
    }
    Ok(())
}
