//! The phases of [`Tracker::step`](super::Tracker::step), one file each, in the order the
//! step calls them (paper Fig. 6), and the state they work on.
//!
//! Phases (each a function in the file named after it):
//!
//! 1. [`measure`]: validation, the joint filter (on a copy), forward kinematics, the sets' σ;
//! 2. [`prediction`]: copies of the particles and the kept estimate moved by the predictor;
//! 3. [`process_noise`]: noise on the predicted particles;
//! 4. [`calibration`]: the joint-offset update, on a copy (and, after the estimate, whether
//!    the next step calibrates);
//! 5. [`weighing`]: the particles and the kept estimate weighed with pairs;
//! 6. [`commit`]: the one place where the step's results become the tracker's state;
//!    then [`facts`]: the facts' terms added to the weighed log-weights;
//! 7. [`statistics`]: weights, ESS, mean and covariance of the cloud;
//! 8. [`choose`]: the reported pose, with hysteresis (and the mode mean);
//! 9. [`plausibility`]: the implausible-step counts and the contradicting links;
//! 10. [`resampling`], or [`recovery`] after `implausible_steps` implausible steps; then
//!     [`facts`] records the step in the cloud history of the late frames.
//!
//! State (each struct in the module that owns it, with its docs): [`setup::Setup`] (fixed),
//! [`joint_model::JointModel`], [`cloud_state::CloudState`],
//! [`plausibility::Plausibility`], [`facts::Facts`] and the reused buffers of [`scratch::Scratch`]; the phases
//! before the commit write only [`pending::Pending`], the scratch buffers and this step's σ
//! and sensor flags. New state belongs in these structs (or a new phase's own), not in new
//! fields of the `Tracker`.

pub(crate) mod calibration;
pub(crate) mod choose;
pub(crate) mod cloud_state;
pub(crate) mod commit;
pub(crate) mod facts;
pub(crate) mod joint_model;
pub(crate) mod measure;
pub(crate) mod pending;
pub(crate) mod plausibility;
pub(crate) mod prediction;
pub(crate) mod process_noise;
pub(crate) mod recovery;
pub(crate) mod resampling;
pub(crate) mod scratch;
pub(crate) mod setup;
pub(crate) mod statistics;
pub(crate) mod weighing;
