//! CPU-only integration tests (one binary: links once). Modules by concern.

mod cpu {
    pub mod assets;
    pub mod cli_commands;
    pub mod cli_help;
    pub mod common;
    pub mod distance;
    pub mod docs;
    pub mod eval;
    pub mod eval_particles;
    pub mod eval_shard;
    pub mod fidelity;
    pub mod filter;
    pub mod hand;
    pub mod hold;
    pub mod house;
    pub mod io;
    pub mod mesh;
    pub mod model;
    pub mod noise;
    pub mod physics;
    pub mod robust;
    pub mod scripted_truth;
    pub mod sim;
    pub mod step_unchanged;
    pub mod unchanged;
    pub mod vision;
}
