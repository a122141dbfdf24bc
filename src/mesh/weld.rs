//! Vertex welding: merge vertices closer than a tolerance, drop the triangles that collapse.

use std::collections::HashMap;

use glam::Vec3;

use super::TriMesh;

impl TriMesh {
    /// Merges vertices closer than `tolerance` metres (inclusive) and drops triangles that
    /// collapse (two corners on one welded vertex); the remaining triangles keep their order.
    ///
    /// Also drops pairs of triangles on the same three vertices with opposite winding: a
    /// zero-thickness fin that encloses nothing. Welding makes those where a scan stored one
    /// point twice (the YCB mustard bottle has one); left in, its edges would count as
    /// non-manifold. Same-winding duplicates are kept, for [`TriMesh::validate`] to report.
    ///
    /// Deterministic: vertices are visited in index order and each joins the first earlier
    /// kept vertex within `tolerance` (first occurrence wins, it keeps its exact position), so
    /// chains of near points do not drift. Vertices no remaining triangle uses are dropped;
    /// the kept ones are numbered in order of first occurrence. A `tolerance` that is zero,
    /// negative or NaN merges only bit-identical positions.
    pub fn weld(&self, tolerance: f32) -> TriMesh {
        let remap = if tolerance > 0.0 && tolerance.is_finite() {
            weld_map_spatial(&self.positions, tolerance)
        } else {
            weld_map_exact(&self.positions)
        };
        // Keep triangles whose three corners stay distinct.
        let distinct: Vec<[u32; 3]> = self
            .triangles
            .iter()
            .map(|tri| tri.map(|i| remap[i as usize]))
            .filter(|&[a, b, c]| a != b && b != c && c != a)
            .collect();
        let keep = cancel_opposite_pairs(&distinct);
        // Renumber the used vertices compactly, in order of first use.
        let mut new_index = vec![u32::MAX; self.positions.len()];
        let mut positions = Vec::new();
        let mut triangles = Vec::with_capacity(distinct.len());
        for (tri, _) in distinct.iter().zip(&keep).filter(|(_, &k)| k) {
            triangles.push(tri.map(|old| {
                let slot = &mut new_index[old as usize];
                if *slot == u32::MAX {
                    *slot = positions.len() as u32;
                    positions.push(self.positions[old as usize]);
                }
                *slot
            }));
        }
        TriMesh {
            name: self.name.clone(),
            positions,
            triangles,
        }
    }
}

/// Grid cell of a point for cells of size `cell`.
fn cell_of(p: Vec3, cell: f32) -> (i64, i64, i64) {
    let c = (p / cell).floor();
    (c.x as i64, c.y as i64, c.z as i64)
}

/// For every vertex, the index of its representative (an earlier or the same vertex), using a
/// hash grid of cell size `tolerance`: a match lies in one of the 27 cells around a point.
fn weld_map_spatial(positions: &[Vec3], tolerance: f32) -> Vec<u32> {
    let tolerance_sq = tolerance * tolerance;
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    let mut remap = Vec::with_capacity(positions.len());
    for (index, &p) in positions.iter().enumerate() {
        let (cx, cy, cz) = cell_of(p, tolerance);
        let mut found: Option<u32> = None;
        // Check all neighbours and keep the smallest index, so the result does not depend on
        // the iteration order of the cells.
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &candidate in list {
                            let close =
                                positions[candidate as usize].distance_squared(p) <= tolerance_sq;
                            if close && found.is_none_or(|f| candidate < f) {
                                found = Some(candidate);
                            }
                        }
                    }
                }
            }
        }
        match found {
            Some(representative) => remap.push(representative),
            None => {
                grid.entry((cx, cy, cz)).or_default().push(index as u32);
                remap.push(index as u32);
            }
        }
    }
    remap
}

/// Representatives merging only bit-identical positions (`-0.0` and `0.0` count as equal).
fn weld_map_exact(positions: &[Vec3]) -> Vec<u32> {
    let mut first: HashMap<[u32; 3], u32> = HashMap::new();
    positions
        .iter()
        .enumerate()
        .map(|(index, p)| {
            let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
            *first.entry(key).or_insert(index as u32)
        })
        .collect()
}

/// Which triangles survive cancelling: a triangle and a later one on the same vertex set with
/// the opposite winding remove each other (each triangle pairs at most once, earliest first).
fn cancel_opposite_pairs(triangles: &[[u32; 3]]) -> Vec<bool> {
    // Key: the vertex set, rotated to start at the smallest index; `odd` tells the winding.
    let mut unmatched: HashMap<([u32; 3], bool), Vec<usize>> = HashMap::new();
    let mut keep = vec![true; triangles.len()];
    for (t, tri) in triangles.iter().enumerate() {
        let start = (0..3).min_by_key(|&k| tri[k]).unwrap_or(0);
        let rotated = [tri[start], tri[(start + 1) % 3], tri[(start + 2) % 3]];
        let odd = rotated[1] > rotated[2];
        let set = [
            rotated[0],
            rotated[1].min(rotated[2]),
            rotated[1].max(rotated[2]),
        ];
        let partner = unmatched
            .get_mut(&(set, !odd))
            .filter(|list| !list.is_empty())
            .map(|list| list.remove(0));
        match partner {
            Some(other) => {
                keep[other] = false;
                keep[t] = false;
            }
            None => unmatched.entry((set, odd)).or_default().push(t),
        }
    }
    keep
}
