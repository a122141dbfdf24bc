//! [`JointModel`]: what the tracker knows of the joints between steps: the joint stream's
//! filter, the estimated offsets, and the σ both give the step's links and sample sets.
//!
//! [`super::measure`] runs the filter on a copy and writes this step's σ;
//! [`super::calibration`] updates a copy of the offsets; [`super::commit`] adopts both.

use crate::filter::config::TrackerConfig;
use crate::filter::joints::JointFilter;
use crate::filter::offsets::{spread_covariance, JointOffsetEstimator};
use crate::hand::HandModel;

/// The joint readings' filter, the joint offsets and this step's σ.
#[derive(Clone, Debug)]
pub(crate) struct JointModel {
    /// The joint stream's filter ([`crate::filter::joints`]), as of the last committed step.
    pub filter: JointFilter,
    /// Posterior σ of every filtered joint at this step.
    pub joint_sigmas: Vec<f32>,
    /// Position σ of every sample set at this step ([`crate::filter::uncertainty`]).
    pub set_sigmas: Vec<f32>,
    /// The joint offsets' estimator ([`TrackerConfig::joint_offsets`]; `None`: not estimated).
    pub offsets: Option<JointOffsetEstimator>,
    /// Whether the next step updates the offsets: every cloud so far, the initial one
    /// included, converged and plausible.
    pub calibrate_next: bool,
}

impl JointModel {
    /// Before the first step: the filter knows no reading yet; the offsets start at zero and
    /// are updated from the first step on when the initial cloud is one converged hypothesis.
    pub fn new(config: &TrackerConfig, hand: &HandModel) -> Self {
        let offsets = config
            .joint_offsets
            .map(|c| JointOffsetEstimator::new(c, hand.dof()));
        let calibrate_next = offsets.as_ref().is_some_and(|o| {
            config.init.hypotheses.len() == 1
                && o.cloud_converged(&spread_covariance(&config.init.spread))
        });
        Self {
            filter: JointFilter::new(config.joint_noise.clone(), hand.dof()),
            joint_sigmas: Vec::new(),
            set_sigmas: Vec::new(),
            offsets,
            calibrate_next,
        }
    }
}
