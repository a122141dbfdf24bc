//! [`CloudState`]: what the filter carries from one step to the next besides the joint model
//! ([`super::joint_model`]) and the plausibility count ([`super::plausibility`]).
//!
//! Only [`super::commit`], [`super::choose`], [`super::resampling`] and [`super::recovery`]
//! change it, after the weighing succeeded; the phases before the commit read it (the
//! prediction also writes the kept estimate's pairs into row N of the cloud's pairs, a row no
//! particle carries).

use crate::filter::particles::ParticleCloud;
use crate::pose::Pose;
use crate::weigh::PairDistance;

/// The previous step, which the prediction starts from.
#[derive(Clone, Debug)]
pub(crate) struct Previous {
    /// Its measurement time, seconds.
    pub t: f64,
    /// From the joints corrected by the offsets as they are now (the step's update included).
    pub link_poses_world: Vec<Pose>,
}

/// The particles, the kept estimate and the previous step.
#[derive(Debug, Default)]
pub(crate) struct CloudState {
    /// The particles and the pairs of their last weighing (after the last resampling).
    pub cloud: ParticleCloud,
    /// Accumulated log-weights of steps without resampling (empty: all zero).
    pub carried_log_weights: Vec<f32>,
    /// The kept estimate: the pose the last estimate reported.
    pub kept: Pose,
    /// The kept estimate's pairs, one per sample set.
    pub kept_pairs: Vec<PairDistance>,
    /// The previous step (`None` before the first).
    pub previous: Option<Previous>,
    /// The particles as the last step weighed them, before its resampling or recovery (the
    /// poses of `Scratch::total_log_weights`; empty before the first step), for
    /// [`crate::filter::Tracker::weighed_cloud`].
    pub weighed: Vec<Pose>,
}

impl CloudState {
    /// Whether the prediction and the weighing start from the last weighing's pairs: after a
    /// first step, with a row for every particle and the kept estimate (`n` particles, `s`
    /// sets).
    pub fn has_pairs(&self, n: usize, s: usize) -> bool {
        self.previous.is_some()
            && self.cloud.pairs.len() >= (n + 1) * s
            && self.kept_pairs.len() == s
    }

    /// The pairs the prediction reads and the weighing's searches start from: the cloud's
    /// `n + 1` rows (row `n`: the kept estimate's), or none.
    pub fn hint_pairs(&self, n: usize, s: usize) -> &[PairDistance] {
        match self.has_pairs(n, s) {
            true => &self.cloud.pairs[..(n + 1) * s],
            false => &[],
        }
    }
}
