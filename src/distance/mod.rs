//! Signed distance from points to the object surface: a flattened obvhs BVH over triangles
//! with pseudo-normals, and a coarse bounds grid that culls samples and settles the sign of
//! points a bounded search cannot reach; and the pair distance built on them, the minimum
//! over one sample set, which is the first pass of a weighing.
//!
//! CPU ports of the WGSL (`shaders/`), one file each, in the same steps and order:
//!
//! | WGSL | CPU port |
//! |---|---|
//! | `shaders/pair_distance.wgsl` (pass 1) | `pair_distance.rs`: [`pair_distance_reference`] |
//! | `shaders/common/bvh.wgsl` | `query.rs`: [`DistanceField::closest_counted`] (plus a plane test that skips only triangles the exact test rejects) |
//! | `shaders/common/bounds.wgsl` | `query.rs`: [`DistanceField::bounds`] |
//! | `shaders/common/triangle.wgsl` | `triangle.rs`: [`closest_point_on_triangle`] |
//! | `shaders/common/types.wgsl` (`BvhNode`, `TriangleRecord`, `GridHeader`, `PairDistance`) | `layout.rs` |
//!
//! The independent reference of the distances is the parry3d backend
//! (`src/weigh/parry_ref.rs`); the layouts are checked against naga's by
//! `tests/gpu/layout.rs`. The fast CPU loop (`fast.rs`, behind [`pair_distance()`],
//! [`pair_distance_counted`] and [`pair_distance_coherent`], which the fast CPU backend
//! runs) is no port: it adds speed-ups that return the same distances as the port
//! (`tests/cpu/distance/speed.rs`).
//!
//! - `build.rs`: BVH (obvhs PLOC) flattened into [`BvhNode`]s, triangles in leaf order;
//! - `triangle.rs`: closest point on a triangle with its Voronoi feature (Ericson 5.1.5);
//! - `query.rs`: bounded nearest-triangle search, unbounded signed distance, grid bounds;
//! - `grid.rs`: the bounds grid (exact signed distances at regular nodes);
//! - `layout.rs`: the GPU-readable structs, [`PairDistance`] among them;
//! - `samples.rs`: the sample sets ([`SampleSet`]) whose minimum a pair distance is;
//! - `pair_distance.rs`: the pair algorithm, its port of the shader and the entry points of
//!   the fast loop; `fast.rs`: the fast loop;
//! - `coherent.rs`: bounds from a reference placement of a coherent cloud;
//! - `fine.rs`: a finer bounds grid near the surface, filled lazily, cube by cube.

mod build;
mod coherent;
mod fast;
mod fine;
mod grid;
mod layout;
mod pair_distance;
mod query;
mod samples;
mod triangle;

pub use build::MAX_STACK;
pub use coherent::{ReferenceBounds, ReferenceView, SetReference};
pub use fast::Coherence as PairCoherence;
pub use fine::{FineGrid, FINE_SUBDIVISION};
pub use grid::{grid_cell_default, GRID_NODES_LONGEST_SIDE};
pub use layout::{BvhNode, GridHeader, PairDistance, TriangleRecord};
pub use pair_distance::{
    pair_distance, pair_distance_coherent, pair_distance_counted, pair_distance_reference,
};
pub use query::{QueryStats, BOUNDS_EPS};
pub use samples::{SampleCluster, SampleSet, SetKind};
pub use triangle::{closest_point_on_triangle, Feature};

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

/// Squared distance from `p` to the box `[min, max]` (0 inside).
#[inline]
pub(crate) fn box_distance_squared(p: Vec3, min: Vec3, max: Vec3) -> f32 {
    let d = (min - p).max(p - max).max(Vec3::ZERO);
    d.dot(d)
}
