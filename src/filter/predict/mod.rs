//! Prediction (paper III.E): how each particle moves between two measurements.
//!
//! [`GraspMatrixPredictor`] (the default) moves every particle with its own contacts: its link
//! pairs closer than δ_contact at the previous weighing (the pair's closest link sample, in the
//! link frame) plus the active tactile sensors (the sensor's closest sample, or its patch
//! centre when the pair had none). Each contact point is carried by its link from the
//! previous link pose to the current one, `Δc = T_WL(t)·s − T_WL(t−1)·s`, which covers finger
//! motion and palm (arm) motion alike; [`GraspSolver`] turns the displacements into a motion
//! about the particle's object centre. A particle without contacts stays where it is in the
//! world: after a release the object stays put (paper IV.B).
//!
//! Contacts are unilateral (an addition to the paper, on by default: `unilateral`): a link
//! contact whose point moves away from the object along the surface normal (more than
//! [`SEPARATION_SLOPE`] of its displacement) is separating, not sticking, and is dropped.
//! Without this a palm that backs off after a release, or fingers that open, would drag the
//! object with them, since a sticking contact pulls as well as pushes. The normal is the
//! object's pseudo-normal at the closest surface feature. An active tactile sensor is kept
//! whatever its motion: it still touches the object now, so the object went with it.
//!
//! With [`GraspSolver::tangential_weight`] below 1, every contact (sensors too) also carries
//! that normal, and the solver weighs the contact's slide along the surface less than its push
//! along the normal, as long as it creeps slower than [`GraspSolver::slip_speed_m_per_s`]
//! (see [`super::grasp`]).
//!
//! [`StaticPredictor`] never moves anything; [`GivenMotionPredictor`] applies a planner's
//! expected object trajectory. Process noise is added by the tracker afterwards, to the
//! particles only: the kept estimate is predicted without noise.
//!
//! One concern in files that only depend downwards:
//!
//! - [`context`]: [`PredictContext`], what a predictor sees of a step, and the contact points
//!   it reads from the pairs (the floor: it depends on no other file here);
//! - [`groups`]: particles with equal contact lists, which share one grasp solve (on
//!   `context`);
//! - [`predictor`]: the [`Predictor`] trait (on `context`);
//! - [`grasp_matrix`]: [`GraspMatrixPredictor`], the default (on all three);
//! - [`static_motion`]: [`StaticPredictor`]; [`given_motion`]: [`GivenMotionPredictor`].
//!
//! [`GraspSolver`]: super::GraspSolver
//! [`GraspSolver::tangential_weight`]: super::GraspSolver::tangential_weight
//! [`GraspSolver::slip_speed_m_per_s`]: super::GraspSolver::slip_speed_m_per_s

pub mod context;
pub mod given_motion;
pub mod grasp_matrix;
pub mod groups;
pub mod predictor;
pub mod static_motion;

pub use context::{PredictContext, SEPARATION_SLOPE};
pub use given_motion::GivenMotionPredictor;
pub use grasp_matrix::GraspMatrixPredictor;
pub use predictor::Predictor;
pub use static_motion::StaticPredictor;
