//! The bounds grid: exact signed distances at the nodes of a regular grid over the object's
//! box padded by `d_max + 2·cell`. Because the signed distance is 1-Lipschitz, the nearest
//! node bounds any point within half a cell diagonal; the pair algorithm uses that to skip
//! samples and, for points that may be inside, to pick a search radius that surely reaches
//! the surface (a radius-bounded search alone would lose the sign of a deep point).

use glam::Vec3;
use rayon::prelude::*;

use super::layout::GridHeader;
use super::DistanceField;
use crate::{Error, Result};

/// Nodes on the longest side of the grid with the default cell.
pub const GRID_NODES_LONGEST_SIDE: u32 = 64;

/// Refuse grids larger than this (memory and build time): 16.7 M nodes.
const MAX_GRID_NODES: u64 = 1 << 24;

/// The default cell (metres) for an object box of size `extent`: the longest side, padded by
/// `d_max + 2 cell` at both ends, spans [`GRID_NODES_LONGEST_SIDE`] nodes.
pub fn grid_cell_default(extent: Vec3, d_max: f32) -> f32 {
    // (L + 2 d_max + 4 cell) = (N − 1) cell.
    (extent.max_element() + 2.0 * d_max) / (GRID_NODES_LONGEST_SIDE - 5) as f32
}

/// Fills the grid of `field` (whose BVH and box are built) with exact signed distances,
/// in parallel over z-slices.
pub(crate) fn build_grid(
    field: &DistanceField,
    d_max: f32,
    cell: f32,
    name: &str,
) -> Result<(GridHeader, Vec<f32>)> {
    let pad = d_max + 2.0 * cell;
    let origin = field.aabb_min - Vec3::splat(pad);
    let span = field.aabb_max - field.aabb_min + Vec3::splat(2.0 * pad);
    let count = |s: f32| (s / cell).ceil() as u64 + 1;
    let dims = [count(span.x), count(span.y), count(span.z)];
    let total = dims[0] * dims[1] * dims[2];
    if total > MAX_GRID_NODES {
        return Err(Error::invalid(
            "grid cell",
            format!(
                "{cell} m gives {}x{}x{} = {total} grid nodes for '{name}' (limit \
                 {MAX_GRID_NODES}): use a larger cell",
                dims[0], dims[1], dims[2]
            ),
        ));
    }
    let dims = dims.map(|d| d as u32);
    let (nx, ny) = (dims[0] as usize, dims[1] as usize);
    let mut values = vec![0f32; total as usize];
    values
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slice)| {
            for j in 0..ny {
                for i in 0..nx {
                    let node = Vec3::new(i as f32, j as f32, k as f32);
                    let p = origin + node * cell;
                    slice[i + nx * j] = field.signed_distance(p);
                }
            }
        });
    if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::MeshTopology {
            name: name.to_owned(),
            reason: format!("grid node {bad} got a non-finite signed distance"),
        });
    }
    let header = GridHeader {
        origin: origin.to_array(),
        cell,
        dims,
        _pad: 0,
    };
    Ok((header, values))
}
