//! [`Pending`]: what a step has computed of the joints before its weighing succeeded, held
//! apart from the tracker's state so that a failed step changes nothing; [`super::commit`]
//! adopts it.

use rand::rngs::StdRng;

use crate::filter::joints::JointFilter;
use crate::filter::offsets::JointOffsetEstimator;
use crate::pose::Pose;

/// The step's generator, joint filter, joints, link poses and (when updated) offsets, not yet
/// committed.
#[derive(Debug)]
pub(crate) struct Pending {
    /// A copy of the tracker's generator, which this step's process noise draws from; the
    /// commit adopts it, so a failed step leaves the tracker's generator as it was.
    pub rng: StdRng,
    /// The joint filter after this step's reading.
    pub joint_filter: JointFilter,
    /// The filtered joints, clamped to their limits, before the offsets.
    pub joints: Vec<f32>,
    /// The link poses in the world, `T_WP · FK(q)`, from the joints corrected by the offsets
    /// (by the updated ones once [`super::calibration`] ran).
    pub link_poses: Vec<Pose>,
    /// The offsets after this step's update (`None`: not updated this step).
    pub offsets: Option<JointOffsetEstimator>,
}
