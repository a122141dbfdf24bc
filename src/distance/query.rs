//! Point queries on a [`DistanceField`]: the radius-bounded nearest-triangle search the pair
//! algorithm runs per sample, the unbounded signed distance, and the grid bounds
//! `lo <= sd(p) <= hi` that decide whether and how far to search.

use glam::{Vec3, Vec3A};

use super::build::MAX_STACK;
use super::layout::BvhNode;
use super::triangle::{closest_point_a, load_a, sign_by_feature_a, Feature};
use super::DistanceField;

/// Squared distance from `p` to the box `[min, max]` (0 inside), four lanes at a time: the
/// same operations in the same order as `super::box_distance_squared`, so the same bits.
#[inline(always)]
fn box_distance_squared_a(p: Vec3A, min: Vec3A, max: Vec3A) -> f32 {
    let d = (min - p).max(p - max).max(Vec3A::ZERO);
    d.dot(d)
}

/// Squared distance from `p` to a node's box.
#[inline(always)]
fn node_distance_squared(p: Vec3A, node: &BvhNode) -> f32 {
    box_distance_squared_a(p, Vec3A::from_array(node.min), Vec3A::from_array(node.max))
}

/// Slack added to both grid bounds, metres: covers the f32 rounding of `g` and `|p − node|`.
pub const BOUNDS_EPS: f32 = 1e-6;

/// Slack on candidate-list distances, metres: far above the f32 rounding of a computed
/// point-triangle distance at hand scale (about 1e-8 m).
pub(crate) const LIST_SLACK: f32 = 4e-6;

/// A triangle whose plane is farther than `sqrt(best_d2 · margin)` is skipped unseen.
const PLANE_REJECT_MARGIN: f32 = 1.0 + 1e-4;

/// Work counters of queries, summed (for reports; the results do not depend on them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QueryStats {
    /// Samples considered by pair queries.
    pub samples: u64,
    /// Samples whose grid lower bound already reached the running minimum (no search).
    pub samples_skipped: u64,
    /// Nearest-triangle searches run.
    pub searches: u64,
    /// Inner BVH nodes popped and expanded.
    pub inner_nodes: u64,
    /// Leaves popped.
    pub leaves: u64,
    /// Point-triangle tests.
    pub triangle_tests: u64,
    /// Searches that lowered the running minimum of their pair.
    pub improvements: u64,
    /// Pairs culled by the bounding-sphere test.
    pub pairs_culled: u64,
    /// Pairs evaluated (not culled, not inactive).
    pub pairs_evaluated: u64,
}

impl QueryStats {
    /// Adds another set of counters to this one.
    pub fn add(&mut self, other: &QueryStats) {
        self.samples += other.samples;
        self.samples_skipped += other.samples_skipped;
        self.searches += other.searches;
        self.improvements += other.improvements;
        self.inner_nodes += other.inner_nodes;
        self.leaves += other.leaves;
        self.triangle_tests += other.triangle_tests;
        self.pairs_culled += other.pairs_culled;
        self.pairs_evaluated += other.pairs_evaluated;
    }
}

impl DistanceField {
    /// The nearest triangle to `p` (object frame) closer than `radius` metres, as
    /// `(signed distance, triangle index)`; `None` when no triangle lies strictly within.
    pub fn closest(&self, p: Vec3, radius: f32) -> Option<(f32, u32)> {
        self.closest_counted(p, radius, &mut QueryStats::default())
    }

    /// [`DistanceField::closest`], counting its work into `stats`.
    ///
    /// Depth-first with an explicit stack of `MAX_STACK` entries (one pending sibling per
    /// level; the build guarantees depth <= `MAX_STACK − 1`). At an inner node both
    /// children's box distances are computed; the farther is pushed first and the nearer
    /// last, so the nearer is expanded first, each only if below the best so far. In a leaf a
    /// triangle whose plane is already farther than the best is skipped before the exact
    /// test (a CPU-only shortcut with a margin, so it skips only what the test would reject).
    pub fn closest_counted(
        &self,
        p: Vec3,
        radius: f32,
        stats: &mut QueryStats,
    ) -> Option<(f32, u32)> {
        self.closest_or_stop(p, radius, -1.0, stats)
    }

    /// [`DistanceField::closest_counted`] that gives up, returning `None`, as soon as it finds
    /// a triangle with squared distance `<= stop_d2` (never, for a negative `stop_d2`): the
    /// pair loop only needs to know that a point lies within `sqrt(stop_d2)` of the surface
    /// to rule it out, and a nearer-first traversal usually finds such a triangle at once.
    pub fn closest_or_stop(
        &self,
        p: Vec3,
        radius: f32,
        stop_d2: f32,
        stats: &mut QueryStats,
    ) -> Option<(f32, u32)> {
        self.closest_or_stop_a(Vec3A::from(p), radius, stop_d2, stats)
    }

    /// [`DistanceField::closest_or_stop`] on a SIMD point (the same arithmetic lane by lane,
    /// so the same result).
    pub(crate) fn closest_or_stop_a(
        &self,
        p: Vec3A,
        radius: f32,
        stop_d2: f32,
        stats: &mut QueryStats,
    ) -> Option<(f32, u32)> {
        stats.searches += 1;
        let mut best_d2 = radius * radius;
        let mut best: Option<(u32, Vec3A, Feature)> = None;
        let mut stack = [(0u32, 0f32); MAX_STACK];
        let root_d2 = node_distance_squared(p, &self.nodes[0]);
        if root_d2 >= best_d2 {
            return None;
        }
        stack[0] = (0, root_d2);
        let mut len = 1usize;
        while len > 0 {
            len -= 1;
            let (index, node_d2) = stack[len];
            // The best may have improved since this node was pushed.
            if node_d2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count == 0 {
                stats.inner_nodes += 1;
                let (i0, i1) = (node.first, node.first + 1);
                let d0 = node_distance_squared(p, &self.nodes[i0 as usize]);
                let d1 = node_distance_squared(p, &self.nodes[i1 as usize]);
                let (near, d_near, far, d_far) = if d1 < d0 {
                    (i1, d1, i0, d0)
                } else {
                    (i0, d0, i1, d1)
                };
                if d_far < best_d2 {
                    stack[len] = (far, d_far);
                    len += 1;
                }
                if d_near < best_d2 {
                    stack[len] = (near, d_near);
                    len += 1;
                }
            } else {
                stats.leaves += 1;
                let first = node.first as usize;
                for index in first..first + node.count as usize {
                    let Some((d2, q, feature)) = self.nearer_triangle(p, index, best_d2, stats)
                    else {
                        continue;
                    };
                    if d2 < best_d2 {
                        if d2 <= stop_d2 {
                            return None;
                        }
                        best_d2 = d2;
                        best = Some((index as u32, q, feature));
                    }
                }
            }
        }
        best.map(|(index, q, feature)| {
            let tri = &self.triangles[index as usize];
            (sign_by_feature_a(tri, p, q, feature), index)
        })
    }

    /// Every triangle whose computed distance to `p` is at most `reach`, as `(distance,
    /// index)`, nearest first (ties by index): a sample's candidate list
    /// (`super::coherent`). Boxes are pruned with a margin, so no triangle within `reach` is
    /// missed.
    pub(crate) fn triangles_within(&self, p: Vec3A, reach: f32) -> Box<[(f32, u32)]> {
        let reach_d2 = reach * reach * PLANE_REJECT_MARGIN;
        let mut found = Vec::new();
        let mut stack = [0u32; MAX_STACK];
        let mut len = 0usize;
        if node_distance_squared(p, &self.nodes[0]) <= reach_d2 {
            len = 1;
        }
        while len > 0 {
            len -= 1;
            let node = &self.nodes[stack[len] as usize];
            if node.count == 0 {
                for child in [node.first, node.first + 1] {
                    if node_distance_squared(p, &self.nodes[child as usize]) <= reach_d2 {
                        stack[len] = child;
                        len += 1;
                    }
                }
                continue;
            }
            let first = node.first as usize;
            for index in first..first + node.count as usize {
                let tri = &self.triangles[index];
                let (q, _) = closest_point_a(p, load_a(&tri.a), load_a(&tri.b), load_a(&tri.c));
                let d = (p - q).length();
                if d <= reach {
                    found.push((d, index as u32));
                }
            }
        }
        found.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        found.into_boxed_slice()
    }

    /// Triangle `index`'s closest point to `p`, as `(squared distance, point, feature)`, or
    /// `None` where its plane alone is farther than `best_d2`: the plane is never farther than
    /// the triangle, a cheap rejection with a margin far above rounding, so it only skips
    /// triangles the exact test would reject too (results stay identical to the shader's,
    /// which has none). Shared by the BVH search and the candidate-list scan.
    #[inline(always)]
    fn nearer_triangle(
        &self,
        p: Vec3A,
        index: usize,
        best_d2: f32,
        stats: &mut QueryStats,
    ) -> Option<(f32, Vec3A, Feature)> {
        let tri = &self.triangles[index];
        let a = load_a(&tri.a);
        let plane = (p - a).dot(load_a(&tri.normal_face));
        if plane * plane > best_d2 * PLANE_REJECT_MARGIN {
            return None;
        }
        stats.triangle_tests += 1;
        let (q, feature) = closest_point_a(p, a, load_a(&tri.b), load_a(&tri.c));
        Some(((p - q).length_squared(), q, feature))
    }

    /// [`DistanceField::closest_or_stop_a`] over a candidate list instead of the BVH: the
    /// same answer when `candidates` holds every triangle that may be nearest to `p`.
    ///
    /// `candidates` are `(distance from a reference point, index)`, nearest first, and `p`
    /// lies within `offset` of that reference point, so a candidate at `d` is at least
    /// `d − offset` from `p`: the scan stops at the first one that cannot come below the
    /// best so far. The caller guarantees completeness (the list holds every triangle within
    /// `|sd(p)| + offset` of the reference point), so the nearest triangle is in it and
    /// the distance, the sign and the stop rule are those of the BVH search. Of triangles
    /// at bit-equal distances the BVH keeps the first it meets, the list the nearest to the
    /// reference point: they share the closest point (an edge or a vertex) and its
    /// pseudo-normal, so the signed distance is the same.
    pub(crate) fn closest_or_stop_listed(
        &self,
        p: Vec3A,
        (radius, stop_d2): (f32, f32),
        candidates: &[(f32, u32)],
        offset: f32,
        stats: &mut QueryStats,
    ) -> Option<(f32, u32)> {
        stats.searches += 1;
        let mut best_d2 = radius * radius;
        let mut best: Option<(u32, Vec3A, Feature)> = None;
        for &(d, index) in candidates {
            let floor = d - offset - LIST_SLACK;
            if floor > 0.0 && floor * floor >= best_d2 {
                break;
            }
            let Some((d2, q, feature)) = self.nearer_triangle(p, index as usize, best_d2, stats)
            else {
                continue;
            };
            if d2 < best_d2 {
                if d2 <= stop_d2 {
                    return None;
                }
                best_d2 = d2;
                best = Some((index, q, feature));
            }
        }
        best.map(|(index, q, feature)| {
            let tri = &self.triangles[index as usize];
            (sign_by_feature_a(tri, p, q, feature), index)
        })
    }

    /// The exact signed distance from `p` (object frame) to the surface, metres, unbounded.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.closest(p, f32::INFINITY)
            .map(|(sd, _)| sd)
            // Only a non-finite `p` finds nothing; keep it visible.
            .unwrap_or(f32::NAN)
    }

    /// Bounds `(lo, hi)` with `lo <= sd(p) <= hi` from the bounds grid.
    ///
    /// Outside the grid box: `lo` = distance to the object box, `hi = +inf`. Inside: the
    /// nearest node (`floor((p − origin)/cell + ½)`, clamped) with value `g` at distance `e`
    /// gives `g − e − EPS ..= g + e + EPS` (the signed distance is 1-Lipschitz).
    #[inline]
    pub fn bounds(&self, p: Vec3) -> (f32, f32) {
        self.bounds_a(Vec3A::from(p))
    }

    /// [`DistanceField::bounds`] on a SIMD point (the same arithmetic lane by lane).
    #[inline]
    pub(crate) fn bounds_a(&self, p: Vec3A) -> (f32, f32) {
        let Some(([i, j, k], index, _)) = self.grid_node_a(p) else {
            let lo = box_distance_squared_a(p, self.aabb_min.into(), self.aabb_max.into()).sqrt();
            return (lo, f32::INFINITY);
        };
        let grid = &self.grid;
        let origin = Vec3A::from_array(grid.origin);
        let node = Vec3A::new(i as f32, j as f32, k as f32);
        let g = self.grid_values[index];
        let e = (p - (origin + node * grid.cell)).length();
        (g - e - BOUNDS_EPS, g + e + BOUNDS_EPS)
    }

    /// The grid node nearest to `p` (`floor((p − origin)/cell + ½)`, clamped) as
    /// `((i, j, k), index into grid_values, (p − origin)/cell)`; `None` outside the grid box.
    #[inline(always)]
    pub(crate) fn grid_node_a(&self, p: Vec3A) -> Option<([u32; 3], usize, Vec3A)> {
        let grid = &self.grid;
        let origin = Vec3A::from_array(grid.origin);
        let dims = grid.dims;
        let rel = (p - origin) * (1.0 / grid.cell);
        let top = Vec3A::new(
            (dims[0] - 1) as f32,
            (dims[1] - 1) as f32,
            (dims[2] - 1) as f32,
        );
        // Written so that NaN coordinates take the outside branch too.
        if !(rel.cmpge(Vec3A::ZERO) & rel.cmple(top)).all() {
            return None;
        }
        // 0 <= rel <= top here, so truncation is floor; the shader's floor(rel + 0.5) picks
        // the same node.
        let r = (rel + 0.5).min(top);
        // SAFETY: every lane of `r` is finite and in [0, top] (checked above), so it fits i32.
        let (i, j, k) = unsafe {
            (
                r.x.to_int_unchecked::<i32>(),
                r.y.to_int_unchecked::<i32>(),
                r.z.to_int_unchecked::<i32>(),
            )
        };
        let index = i as usize + dims[0] as usize * (j as usize + dims[1] as usize * k as usize);
        Some(([i as u32, j as u32, k as u32], index, rel))
    }
}
