//! Rust twins of the host shaders' structs (`shaders/frame.wgsl`); `tests/gpu/embed_render.rs`
//! checks their sizes and offsets against naga's layout of the WGSL.

use inhand::pose::GpuPose;

/// WGSL `FrameUniform` (176 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    /// World to clip, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Eye position, w = 0.
    pub eye: [f32; 4],
    /// Unit direction towards the light, w = 0.
    pub light: [f32; 4],
    /// The estimate (the object is drawn there).
    pub estimate: GpuPose,
    /// Object centroid in the object frame, w = 0.
    pub centroid: [f32; 4],
    /// Width, height (pixels), marker radius (pixels), cloud gain.
    pub viewport: [f32; 4],
    /// Floor brightness, padding.
    pub shading: [f32; 4],
}

/// WGSL `WeightRange` (16 bytes): written by the host's reduction pass, read by the cloud.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WeightRange {
    /// Largest log-weight of the drawn particles.
    pub max_log_weight: f32,
    /// Smallest log-weight.
    pub min_log_weight: f32,
    /// Particles reduced.
    pub count: u32,
    /// Padding.
    pub _pad: u32,
}
