//! `inhand`: online in-hand object localization.
//!
//! A particle filter (Chalon, Reinecke, Pfanne, "Online in-hand object localization", DLR)
//! tracks the 6-DoF pose of an object held in a robot hand from what the hand itself knows:
//! its joint angles (the object cannot be where the links are), its tactile sensors (where a
//! sensor fires, the object touches it) and how its fingers move (the object moves with its
//! contacts). Particle weighting runs in WGSL compute shaders through wgpu, on a device the
//! host application owns, and is cross-checked against an independent CPU reference on parry3d.
//!
//! # Example: track a held object (CPU backend, bundled assets)
//!
//! ```
//! use std::{collections::BTreeMap, path::Path, sync::Arc};
//! use glam::{Quat, Vec3};
//! use inhand::filter::{BackendChoice, InitialGuess, JointReading, Measurement, Spread, Tracker, TrackerConfig};
//! use inhand::hand::{HandModel, HandOptions};
//! use inhand::object::ObjectModel;
//! use inhand::Pose;
//!
//! let root = Path::new(env!("CARGO_MANIFEST_DIR"));
//! let hand = HandModel::load_urdf(&root.join("assets/hands/inhand_hand/inhand_hand.urdf"), &HandOptions::default())?;
//! let object = ObjectModel::load(&root.join("assets/objects/bottle.obj"), Vec3::ONE)?;
//! // Vision's guess of the object pose in the world, with its uncertainty.
//! let guess = Pose::new(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2), Vec3::new(0.05, 0.0, 0.06));
//! let config = TrackerConfig {
//!     particles: 64,
//!     init: InitialGuess::single(guess, Spread::isotropic(0.005, 0.05)),
//!     ..TrackerConfig::default()
//! };
//! let open_hand = hand.clamp_to_limits(&vec![0.0; hand.dof()]);
//! let mut tracker = Tracker::new(Arc::new(hand), Arc::new(object), config, BackendChoice::Cpu)?;
//! for step in 0..3 {
//!     let estimate = tracker.step(&Measurement {
//!         t: step as f64 * 0.05,
//!         joints: JointReading::Ordered(open_hand.clone()),
//!         palm_world: Pose::IDENTITY,
//!         tactile: BTreeMap::new(),
//!     })?;
//!     assert!(estimate.pose.is_finite());
//! }
//! # Ok::<(), inhand::Error>(())
//! ```
//!
//! # Embedding in a wgpu application
//!
//! The host owns the `Device` and `Queue`; [`weigh::gpu::GpuWeigher`] only borrows them,
//! needs no optional features and reads its limits from the device. Either hand the device to
//! the tracker (`BackendChoice::Gpu { device, queue }`), or drive the weigher yourself and
//! record its passes into your own encoder:
//!
//! ```no_run
//! # fn demo(device: &wgpu::Device, queue: &wgpu::Queue, scene: std::sync::Arc<inhand::weigh::WeighScene>,
//! #         input: &inhand::weigh::WeighInput<'_>) -> inhand::Result<()> {
//! use inhand::weigh::gpu::GpuWeigher;
//! let mut weigher = GpuWeigher::new(device, queue, scene)?;
//! weigher.upload(input)?;
//! let mut encoder = device.create_command_encoder(&Default::default());
//! weigher.record(&mut encoder); // pair distances, then per-particle log-weights
//! // ... your own passes may read weigher.log_weight_buffer() / particle_buffer() here ...
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```
//!
//! # Further reading
//!
//! The repository's `README.md` (what it is, the quick start, the headline figures) and its
//! `docs/` folder: `RESULTS.md` (every measured figure), `track.md` (the formats of
//! `inhand track`), `physics.md` (the physics truth), `evaluate.md` (`inhand evaluate`),
//! `gpu-proof.md` (which CPU code mirrors each shader, the tolerances), `embedding.md`,
//! `library.md`, `bad-input.md` and `fuzzing.md`.

// The command line is a library module (so that the Python binding runs the CLI's own code);
// its files name the crate `inhand::` as the binary did, which this alias keeps valid here.
extern crate self as inhand;

pub mod assets_gen;
/// The subcommands of the `inhand` binary (`src/main.rs`), one module each.
pub mod cli;
pub mod distance;
pub mod error;
pub mod eval;
pub mod filter;
pub mod hand;
pub mod io;
pub mod limits;
pub mod mesh;
pub mod model;
pub mod object;
pub mod output;
pub mod plot;
pub mod pose;
pub mod sim;
pub mod time;
pub mod weigh;

pub use error::{Error, Result};
pub use pose::Pose;

/// The README, compiled by `cargo test --doc`: its Rust snippet (a host that hands its wgpu
/// device to the tracker, `no_run`) must keep up with the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme_doctest {}
