//! Phase 6 of a step, the commit: the one place where a step changes the tracker's state
//! before its estimate. Every phase before it worked on copies ([`Pending`]: the generator and the
//! joints; the scratch poses), so a step that fails up to here (invalid input, a failed prediction, offset update
//! or weighing) leaves the tracker as it was, and an `Err` can be followed by a corrected
//! measurement.

use rand::rngs::StdRng;

use super::cloud_state::CloudState;
use super::joint_model::JointModel;
use super::pending::Pending;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::pose::Pose;

/// Adopts the generator the process noise drew from, the joint filter, the offsets, the prediction and the weighing: the predicted kept
/// estimate (slot N) with its new pairs, the predicted particles with theirs (the weighing's
/// pair buffer becomes the cloud's by a swap, not a copy). Returns the step's link poses,
/// which a recovery weighs at and the next step predicts from.
pub(crate) fn commit(
    setup: &Setup,
    pending: Pending,
    rng: &mut StdRng,
    joints: &mut JointModel,
    state: &mut CloudState,
    scratch: &mut Scratch,
) -> Vec<Pose> {
    let (n, s) = (setup.particles(), setup.sets());
    *rng = pending.rng;
    joints.filter = pending.joint_filter;
    if pending.offsets.is_some() {
        joints.offsets = pending.offsets;
    }
    state.kept = scratch.poses[n];
    state.kept_pairs.clear();
    state
        .kept_pairs
        .extend_from_slice(&scratch.output.pairs[n * s..]);
    state
        .cloud
        .replace_weighed(&scratch.poses[..n], &mut scratch.output.pairs);
    // Kept for inspection (`Tracker::weighed_cloud`): the resampling and a recovery replace
    // the cloud's poses, and its weights are those of these rows.
    state.weighed.clear();
    state.weighed.extend_from_slice(&scratch.poses[..n]);
    pending.link_poses
}
