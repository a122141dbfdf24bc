//! Phase 2 of a step, the prediction (paper III.E): copies of the particles and of the kept
//! estimate moved by the predictor ([`crate::filter::predict`]; default: each by its own
//! contacts through the grasp matrix), from the previous step's link poses to this step's.
//! Nothing is committed here: the cloud moves only when the weighing succeeded.

use super::cloud_state::CloudState;
use super::joint_model::JointModel;
use super::pending::Pending;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::predict::{PredictContext, Predictor};
use crate::Result;

/// Fills `scratch.poses` with the particles and the kept estimate (slot N) and, after a
/// first step, moves them by `predictor` to `t_now`; returns the previous step's time when
/// it predicted (`None` on the first step, which has nothing to predict from).
pub(crate) fn predict(
    setup: &Setup,
    predictor: &mut dyn Predictor,
    state: &mut CloudState,
    joints: &JointModel,
    scratch: &mut Scratch,
    pending: &Pending,
    t_now: f64,
) -> Result<Option<f64>> {
    copy_cloud(setup, state, scratch);
    let (n, s) = (setup.particles(), setup.sets());
    let Some(prev) = &state.previous else {
        return Ok(None);
    };
    let ctx = PredictContext {
        sets: &setup.scene.sets,
        field: &setup.scene.field,
        unilateral: setup.config.unilateral_contacts,
        sliding: setup.config.grasp.tangential_weight < 1.0,
        link_poses_before: &prev.link_poses_world,
        link_poses_now: &pending.link_poses,
        pairs: state.hint_pairs(n, s),
        rows: &scratch.prediction_rows,
        active_sensors: &scratch.active,
        solo_from: n,
        contact_distance: setup.config.contact_distance,
        centroid_object: setup.object.centroid,
        set_sigmas: &joints.set_sigmas,
        t_before: prev.t,
        t_now,
    };
    predictor.predict(&ctx, &mut scratch.poses, &mut scratch.contacts)?;
    Ok(Some(prev.t))
}

/// The poses to predict (the particles, then the kept estimate) and their rows of pairs: the
/// kept estimate predicts from its own pairs, written into row N of the cloud's pairs (the
/// row its pose was weighed in, which no particle carries).
fn copy_cloud(setup: &Setup, state: &mut CloudState, scratch: &mut Scratch) {
    let (n, s) = (setup.particles(), setup.sets());
    scratch.poses.clear();
    scratch.poses.extend_from_slice(&state.cloud.poses);
    scratch.poses.push(state.kept);
    scratch.contacts.clear();
    scratch.prediction_rows.clear();
    if state.has_pairs(n, s) {
        state.cloud.pairs[n * s..(n + 1) * s].copy_from_slice(&state.kept_pairs);
        if !state.cloud.rows.is_empty() {
            scratch.prediction_rows.extend_from_slice(&state.cloud.rows);
            scratch.prediction_rows.push(n as u32);
        }
    }
}
