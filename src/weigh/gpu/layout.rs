//! Rust twins of the GPU backend's own WGSL structs (`shaders/common/types.wgsl`) and the
//! constants both sides share.
//!
//! `tests/gpu/layout.rs` parses the WGSL with naga and asserts every struct's size and member
//! offsets equal these types'. Padding is named; no glam SIMD types, no `bool`.

/// Invocations per workgroup of both passes (WGSL `WORKGROUP_SIZE`).
pub const WORKGROUP_SIZE: u32 = 64;
/// Capacity of the uniform set table (WGSL `MAX_SETS`): the most sample sets a scene may have.
pub const MAX_SETS: usize = 128;
/// Capacity of the uniform link-pose table (WGSL `MAX_LINKS`): the most hand links.
pub const MAX_LINKS: usize = 128;
/// Bit of the status word set when a BVH traversal overflowed its stack (WGSL
/// `STATUS_STACK_OVERFLOW`).
pub const STATUS_STACK_OVERFLOW: u32 = 1;
/// Depth of the traversal stack (WGSL `MAX_STACK`); BVHs deeper than `MAX_STACK - 1` are
/// refused when the distance field is built.
pub const MAX_STACK: u32 = 32;
/// WGSL `SET_KIND_LINK`.
pub const SET_KIND_LINK: u32 = 0;
/// WGSL `SET_KIND_SENSOR`.
pub const SET_KIND_SENSOR: u32 = 1;

/// One sample set as the shaders read it (WGSL `SetRecord`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SetRecord {
    /// Bounding-sphere centre, link frame, metres.
    pub centre: [f32; 3],
    /// Bounding-sphere radius, metres.
    pub radius: f32,
    /// Index of the carrying link in the link-pose table.
    pub link: u32,
    /// [`SET_KIND_LINK`] or [`SET_KIND_SENSOR`].
    pub kind: u32,
    /// First point of the set in the shared point buffer.
    pub point_first: u32,
    /// Number of points.
    pub point_count: u32,
}

/// The fixed part of a scene (WGSL `SceneParams`, 80 bytes): bounds grid, object box, model
/// parameters and the set count.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SceneParams {
    /// Bounds-grid header.
    pub grid: crate::distance::GridHeader,
    /// Object box minimum, object frame, metres.
    pub aabb_min: [f32; 3],
    /// Padding.
    pub _pad_min: f32,
    /// Object box maximum, object frame, metres.
    pub aabb_max: [f32; 3],
    /// Padding.
    pub _pad_max: f32,
    /// Distance cutoff, metres.
    pub d_max: f32,
    /// `ln(1 − ε)` of the sensor term's mixture ([`crate::model::SensorMixture`]).
    pub sensor_log_inlier: f32,
    /// `ln ε` of the mixture (`f32::MIN` for the paper's term, ε = 0: WGSL has no −∞).
    pub sensor_log_outlier: f32,
    /// Number of sample sets (pairs per particle).
    pub set_count: u32,
}

/// One dispatch over a chunk of particles (WGSL `DispatchParams`, 16 bytes). The chunk's
/// storage ranges are bound from its first particle, so the shaders index chunk-relative.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DispatchParams {
    /// Particles in this chunk.
    pub particle_count: u32,
    /// `particle_count * set_count`.
    pub pair_count: u32,
    /// The chunk's first particle in the whole weighing (indexes the hints of the `cull`
    /// buffer, which is bound whole).
    pub first_particle: u32,
    /// Padding.
    pub _pad1: u32,
}

/// Bit of [`CullParams::flags`] (WGSL `CULL_BOUNDS`): the coarse grid's bounds at the set's
/// centre (a pair cull) and at each sample cluster (a cap on the pair's minimum).
pub const CULL_BOUNDS: u32 = 1;
/// Bit of [`CullParams::flags`] (WGSL `CULL_REFERENCE`): the cloud's reference bounds.
pub const CULL_REFERENCE: u32 = 2;
/// Bit of [`CullParams::flags`] (WGSL `CULL_WARM`): each pair's hint is searched first.
pub const CULL_WARM: u32 = 4;
/// One set's culling record (WGSL `SetCull`, 32 bytes): its reference bounds of this
/// weighing and where its cluster spheres lie in the points buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SetCull {
    /// The set's centre at the cloud's reference placement, object frame, metres.
    pub centre: [f32; 3],
    /// The smallest lower bound of the set's samples at the reference, metres.
    pub lower_min: f32,
    /// The smallest strict upper bound at the reference, metres (1e30 where none is exact).
    pub upper_min: f32,
    /// 1 when the set was placed this weighing, else 0.
    pub placed: u32,
    /// Index of the set's first cluster sphere in the points buffer.
    pub cluster_first: u32,
    /// Number of the set's clusters.
    pub cluster_count: u32,
}

/// One weighing's culling switches (WGSL `CullParams`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CullParams {
    /// The cloud's reference rotation, unit quaternion `[x, y, z, w]`.
    pub reference_rotation: [f32; 4],
    /// `CULL_*` bits in force.
    pub flags: u32,
    /// Index in the `cull` buffer of the first pair's hint.
    pub hint_first: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}
