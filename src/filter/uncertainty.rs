//! How uncertain each sample set's position is, given the joints' uncertainty: the joint σ
//! carried through the finger's kinematics (beyond the paper).
//!
//! For a set on link `l` with bounding sphere `(c, r)` (link frame), a change `δ` of actuated
//! joint `k` moves its points by at most `|T'·c − T·c| + θ·r`, with `T'` the link pose after the
//! change and `θ` the angle it turned by; divided by `δ` this is the set's lever arm `λ_{l,k}`
//! about joint `k` (mimic joints that follow `k` included, since forward kinematics expands
//! them). The set's position σ is `√(Σ_k (σ_k λ_{l,k})²)` (joints independent).
//!
//! The weighing widens its σ_l and σ_s by it (`σ² = σ_model² + σ_set²`, see
//! [`crate::model::widened_sigma`]): a fingertip whose reading is uncertain by 0.5 mm should
//! not veto a pose by what its nominal position says. The prediction weighs each contact by
//! it ([`super::grasp`]): a contact on a long, uncertain finger says less about the object's
//! motion than one on the palm.

use crate::hand::HandModel;
use crate::pose::Pose;
use crate::weigh::SampleSet;
use crate::Result;

/// Finite-difference step of the lever arms, radians (metres for prismatic joints).
const LEVER_STEP: f32 = 1e-3;

/// The position σ (metres) of every set at the joints `q` (actuated, valid) with per-joint
/// σ `joint_sigmas`, into `out` (one per set); all zero when every σ is zero.
pub fn set_position_sigmas(
    hand: &HandModel,
    sets: &[SampleSet],
    q: &[f32],
    joint_sigmas: &[f32],
    out: &mut Vec<f32>,
) -> Result<()> {
    out.clear();
    out.resize(sets.len(), 0.0);
    if joint_sigmas.iter().all(|&s| s <= 0.0) {
        return Ok(());
    }
    let base = hand.forward_kinematics(q)?;
    let limits = hand.joint_limits();
    let mut variances = vec![0.0f64; sets.len()];
    let mut moved_q = q.to_vec();
    for (k, &sigma) in joint_sigmas.iter().enumerate() {
        if sigma <= 0.0 || k >= q.len() {
            continue;
        }
        // Step inwards from an upper limit, so the moved vector stays valid.
        let step = if q[k] + LEVER_STEP <= limits[k].1 {
            LEVER_STEP
        } else {
            -LEVER_STEP
        };
        moved_q[k] = q[k] + step;
        let moved = hand.forward_kinematics(&moved_q)?;
        moved_q[k] = q[k];
        for (set, variance) in sets.iter().zip(&mut variances) {
            let lever = lever_arm(&base[set.link], &moved[set.link], set) / step.abs();
            *variance += f64::from(sigma * lever).powi(2);
        }
    }
    for (o, v) in out.iter_mut().zip(variances) {
        *o = v.sqrt() as f32;
    }
    Ok(())
}

/// How far the set's bounding sphere moves at most between two poses of its link.
fn lever_arm(before: &Pose, after: &Pose, set: &SampleSet) -> f32 {
    let centre_shift =
        (after.transform_point(set.centre) - before.transform_point(set.centre)).length();
    let turn = (after.rotation * before.rotation.conjugate()).normalize();
    // From the vector part: `acos(w)` of a 1 mrad turn is off by tens of percent in f32.
    let angle = 2.0 * turn.xyz().length().atan2(turn.w.abs());
    centre_shift + angle * set.radius
}
