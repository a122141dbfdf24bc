//! Signed distance from points to the object surface: a flattened obvhs BVH over triangles
//! with pseudo-normals, and a coarse bounds grid that culls samples and settles the sign of
//! points a bounded search cannot reach. This module is the Rust twin of the WGSL traversal.

mod layout;

pub use layout::{BvhNode, GridHeader, TriangleRecord};

use glam::Vec3;

/// The object's signed-distance structure, shared by the fast CPU backend and the GPU
/// (which uploads these arrays as they are).
#[derive(Clone, Debug)]
pub struct DistanceField {
    /// Flattened BVH2, root at index 0.
    pub nodes: Vec<BvhNode>,
    /// Non-degenerate triangles in leaf order, with pseudo-normals.
    pub triangles: Vec<TriangleRecord>,
    /// Bounds-grid header.
    pub grid: GridHeader,
    /// Signed distance at every grid node, `i + nx * (j + ny * k)`.
    pub grid_values: Vec<f32>,
    /// Object mesh box minimum (object frame).
    pub aabb_min: Vec3,
    /// Object mesh box maximum (object frame).
    pub aabb_max: Vec3,
    /// Deepest root-to-leaf path of the BVH (root alone: 1).
    pub depth: u32,
}
