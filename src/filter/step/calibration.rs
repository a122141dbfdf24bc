//! Phase 4 of a step, the joint-offset update (when [`TrackerConfig::joint_offsets`] is set;
//! [`crate::filter::offsets`]), on a copy committed with the weighing: if every cloud so far
//! (the initial one included) had converged on a plausible estimate, a Kalman update of the
//! offsets with the predicted kept estimate taken as the object pose, then the link poses
//! again from the newly corrected joints. The prediction ran before it, on the offsets of the
//! previous step on both of its sides, so a change of the offsets does not move the object;
//! the weighing and the next step's prediction use the corrected joints.
//!
//! After the estimate, [`plan_next`] decides whether the next step updates them again.
//!
//! [`TrackerConfig::joint_offsets`]: crate::filter::TrackerConfig::joint_offsets

use super::joint_model::JointModel;
use super::pending::Pending;
use super::plausibility::Verdict;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::measurement::Measurement;
use crate::filter::offsets::OffsetEvidence;
use crate::Result;

/// Updates a copy of the offsets into `pending` (and its link poses when the update had
/// rows) if this step calibrates; returns whether it did.
pub(crate) fn calibrate(
    setup: &Setup,
    m: &Measurement,
    joints: &JointModel,
    scratch: &Scratch,
    pending: &mut Pending,
) -> Result<bool> {
    let Some(estimator) = joints.offsets.as_ref().filter(|_| joints.calibrate_next) else {
        return Ok(false);
    };
    let mut estimator = estimator.clone();
    let n = setup.particles();
    let rows = estimator.update(&OffsetEvidence {
        hand: &setup.hand,
        scene: &setup.scene,
        palm_world: &m.palm_world,
        joints_measured: &pending.joints,
        active_sensors: &scratch.active,
        object_world: &scratch.poses[n],
    })?;
    if rows > 0 {
        let q = estimator.corrected(&setup.hand, &pending.joints);
        pending.link_poses = setup.hand.link_poses_world(&m.palm_world, &q)?;
    }
    pending.offsets = Some(estimator);
    Ok(true)
}

/// Whether the next step updates the offsets, after this step's `verdict` and the cloud's
/// `covariance`: only while the cloud has stayed converged since the initial guess. Offsets
/// fitted to a pose the biased joints themselves produced would be circular (the pose and the
/// offsets trade off), so the reference is the guess the tracker started from; a recovery or
/// an implausible step ends the calibration for good.
pub(crate) fn plan_next(joints: &mut JointModel, verdict: &Verdict, covariance: &[[f32; 6]; 6]) {
    joints.calibrate_next = joints.calibrate_next
        && verdict.plausible_now
        && !verdict.recover
        && joints
            .offsets
            .as_ref()
            .is_some_and(|o| o.cloud_converged(covariance));
}
