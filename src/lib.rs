//! `inhand`: online in-hand object localization.
//!
//! A particle filter (Chalon, Reinecke, Pfanne, "Online in-hand object localization", DLR)
//! tracks the 6-DoF pose of an object held in a robot hand from what the hand itself knows:
//! its joint angles (the object cannot be where the links are), its tactile sensors (where a
//! sensor fires, the object touches it) and how its fingers move (the object moves with its
//! contacts). Particle weighting runs in WGSL compute shaders through wgpu, on a device the
//! host application owns, and is cross-checked against an independent CPU reference on parry3d.

pub mod assets_gen;
pub mod distance;
pub mod error;
pub mod filter;
pub mod hand;
pub mod mesh;
pub mod model;
pub mod object;
pub mod plot;
pub mod pose;
pub mod sim;
pub mod weigh;

pub use error::{Error, Result};
pub use pose::Pose;
