//! GPU integration tests: one binary, one shared device (see `gpu/common.rs`). Run in release.

mod gpu {
    pub mod analytic;
    pub mod common;
    pub mod crosscheck;
    pub mod cull;
    pub mod embed_render;
    pub mod layout;
    pub mod timing;
    pub mod tracking;
}
