//! The flattened, GPU-readable form of the object's distance structure, and the pair
//! distance the first pass writes.
//!
//! Each struct here has a WGSL twin in `shaders/common/types.wgsl`; `tests/gpu/layout.rs` parses
//! the WGSL with naga and asserts equal sizes and member offsets. No glam SIMD types, no bare
//! `vec3` arrays, no `bool`: explicit `[f32; 4]` with the padding named.

/// One node of the flattened obvhs BVH2 (32 bytes).
///
/// Inner node (`count == 0`): children at `first` and `first + 1`.
/// Leaf (`count > 0`): triangles `first .. first + count` of [`TriangleRecord`]s, which are
/// stored in leaf order so no index indirection is needed.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    /// Box minimum, object frame, metres.
    pub min: [f32; 3],
    /// First child (inner) or first triangle (leaf).
    pub first: u32,
    /// Box maximum, object frame, metres.
    pub max: [f32; 3],
    /// Number of triangles; 0 for an inner node.
    pub count: u32,
}

/// One object triangle with the angle-weighted pseudo-normals of its seven features
/// (Bærentzen & Aanæs 2005), 160 bytes. The `w` components are padding (0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TriangleRecord {
    /// Vertex a, object frame.
    pub a: [f32; 4],
    /// Vertex b.
    pub b: [f32; 4],
    /// Vertex c.
    pub c: [f32; 4],
    /// Unit face normal (outward).
    pub normal_face: [f32; 4],
    /// Pseudo-normal of edge ab (normalised sum of the two adjacent face normals).
    pub normal_ab: [f32; 4],
    /// Pseudo-normal of edge bc.
    pub normal_bc: [f32; 4],
    /// Pseudo-normal of edge ca.
    pub normal_ca: [f32; 4],
    /// Angle-weighted pseudo-normal of vertex a.
    pub normal_a: [f32; 4],
    /// Angle-weighted pseudo-normal of vertex b.
    pub normal_b: [f32; 4],
    /// Angle-weighted pseudo-normal of vertex c.
    pub normal_c: [f32; 4],
}

/// Header of the bounds grid: signed distances at the nodes of a regular grid covering the
/// object's box padded by more than `d_max`. For a point `p` with nearest node value `g` at
/// distance `e`, `g - e <= sd(p) <= g + e` (the signed distance is 1-Lipschitz). 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GridHeader {
    /// Position of node (0, 0, 0), object frame.
    pub origin: [f32; 3],
    /// Node spacing, metres.
    pub cell: f32,
    /// Node counts along x, y, z; node (i, j, k) is value `i + nx * (j + ny * k)`.
    pub dims: [u32; 3],
    /// Padding.
    pub _pad: u32,
}

/// The distance of one (particle, sample set) pair. GPU mirror: `struct PairDistance` in
/// `shaders/common/types.wgsl`, kept equal by `tests/gpu/layout.rs`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PairDistance {
    /// Signed distance in metres (negative: penetration), clamped to `d_max`.
    pub distance: f32,
    /// Index into the set's points of the sample that gave the minimum;
    /// [`PairDistance::NO_SAMPLE`] when the pair was culled or no sample came below `d_max`.
    pub sample_index: u32,
}

impl PairDistance {
    /// Marks a pair whose minimum is the cutoff itself (culled, or every sample beyond `d_max`).
    pub const NO_SAMPLE: u32 = u32::MAX;
}
