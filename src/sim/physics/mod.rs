//! The physics truth (issue 13): grasp acquisition, tilting, slipping and dropped objects
//! simulated with rapier3d, beside the scripted truth of [`crate::sim::truth_run`].
//!
//! rapier is used here only. The truth shares nothing with the tracker but the hand model
//! and the object mesh: its contacts are rapier's (convex hulls of the link meshes against a
//! convex decomposition of the object), its tactile readings come from rapier's contact
//! graph, its joints are a multibody's. A bug in the tracker's contact model cannot hide in
//! the truth.
//!
//! The pieces, in the order a run uses them:
//! - [`config`]: [`PhysicsConfig`] (world, controllers, solver, vision error, [`Phases`]);
//! - [`hull`]: convex hulls whose flat faces rest stably (parry keeps four vertices of a face);
//! - [`object_body`]: the object's collider and mass properties;
//! - [`hand_body`]: the hand as a multibody with a kinematic arm and compliant motors;
//! - [`world`]: table, gravity, stepping, contacts;
//! - [`plan`]: what the robot does in each scenario, planned for vision's guess;
//! - [`slip`]: slip's grip controller;
//! - [`hold`]: hold's disturbance (a push that turns and slides the held object) and its figures;
//! - [`record`]: one simulation, recorded at the measurement instants;
//! - [`cache`]: records shared by every run of a configuration;
//! - [`facts`]: events and checks of the truth;
//! - [`fidelity`]: the truth measured on the tracker's own shapes (link samples and meshes
//!   against the object mesh; tactile pads against the geometry);
//! - [`truth`]: the record as the [`crate::sim::truth_run::TrueTrajectory`] the tracker is
//!   measured against.

pub mod cache;
pub mod config;
pub mod facts;
pub mod fidelity;
pub mod hand_body;
pub mod hold;
pub mod hull;
pub mod object_body;
pub mod plan;
pub mod record;
pub mod slip;
pub mod truth;
pub mod world;

pub use cache::TruthCache;
pub use config::{Phases, PhysicsConfig};
pub use facts::{Events, PhysicsFacts};
pub use fidelity::{Fidelity, FidelityMeter};
pub use truth::{physics_trajectory, vision_guess, PhysicsScene};
