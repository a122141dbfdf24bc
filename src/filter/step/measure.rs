//! Phase 1 of a step, the measurement: the whole input validated before anything changes,
//! the joint readings filtered (on a copy of the filter), forward kinematics
//! `T_WL = T_WP · FK(q)` from the joints corrected by the offsets, each sample set's position
//! σ this step, and the active sensors.

use rand::rngs::StdRng;

use super::cloud_state::CloudState;
use super::joint_model::JointModel;
use super::pending::Pending;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::measurement::Measurement;
use crate::filter::particles::check_world_pose;
use crate::filter::uncertainty::set_position_sigmas;
use crate::{Error, Result};

/// Validates `m` completely and returns the step's [`Pending`] joint filter, joints (as
/// filtered, before the offsets) and link poses (from the corrected joints when offsets are
/// estimated). Writes this step's σ into `joints` and fills `scratch.active` only on success;
/// the joint filter itself is committed with the weighing.
pub(crate) fn measure(
    setup: &Setup,
    m: &Measurement,
    state: &CloudState,
    rng: &StdRng,
    joints: &mut JointModel,
    scratch: &mut Scratch,
) -> Result<Pending> {
    check_time(m.t, state)?;
    check_world_pose(&m.palm_world, "palm_world")?;
    let hand = &setup.hand;
    let measured = m.joints.to_vector(hand)?;
    // The measured vector is checked (count, NaN, limits) before it is filtered.
    hand.check_joint_vector(&measured)?;
    let mut filter = joints.filter.clone();
    let q = hand.clamp_to_limits(&filter.filter(m.t, &measured, &mut joints.joint_sigmas));
    let corrected = match &joints.offsets {
        Some(offsets) => offsets.corrected(hand, &q),
        None => q.clone(),
    };
    let link_poses = hand.link_poses_world(&m.palm_world, &corrected)?;
    set_position_sigmas(
        hand,
        &setup.scene.sets,
        &corrected,
        &joints.joint_sigmas,
        &mut joints.set_sigmas,
    )?;
    let names: Vec<&str> = setup.sensor_names.iter().map(String::as_str).collect();
    let mut active = Vec::new();
    m.active_sensors(&names, &mut active)?;
    scratch.active = active;
    Ok(Pending {
        rng: rng.clone(),
        joint_filter: filter,
        joints: q,
        link_poses,
        offsets: None,
    })
}

/// A finite time, not before the previous step's.
fn check_time(t: f64, state: &CloudState) -> Result<()> {
    if !t.is_finite() {
        return Err(Error::invalid("t", format!("time {t} is not finite")));
    }
    if let Some(prev) = &state.previous {
        if t < prev.t {
            return Err(Error::invalid(
                "t",
                format!(
                    "time went backwards: {} s after {} s; measurements must come in order",
                    t, prev.t
                ),
            ));
        }
    }
    Ok(())
}
