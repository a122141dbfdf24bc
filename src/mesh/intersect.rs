//! Self-intersections: two triangles of one mesh that cross, overlap in a common plane or are
//! folded onto each other — what a closed, consistently wound mesh can still hide, and what
//! makes its signed distances wrong (a point inside two overlapping sheets gets the sign of
//! whichever it meets first).
//!
//! A bounding-volume hierarchy over the triangles' boxes (median splits, four triangles a
//! leaf) is traversed against itself; every pair of triangles whose boxes overlap is tested
//! in `f64` by the interval method (Möller 1997) with the shared corners of neighbours taken
//! into account:
//! - no shared corner: the triangles meet by more than the tolerance (crossing, or overlapping
//!   when coplanar);
//! - one shared corner: the edge opposite it in one triangle crosses the other's interior, or
//!   (coplanar) their corners at it overlap;
//! - a shared edge: folded flat onto each other (the other two corners on one side of it in a
//!   common plane);
//! - three shared corners: the same triangle twice.
//!
//! Touching is not intersecting: everything is decided with a margin of
//! [`SELF_INTERSECTION_RELATIVE`] of the mesh's size, so that rounding in a scanned surface
//! cannot make a crossing out of a contact. Zero-area triangles (tolerated elsewhere) take no
//! part.

use glam::{DVec2, DVec3};

use super::TriMesh;

/// Margin of the intersection tests, as a fraction of the mesh's bounding-box diagonal: two
/// triangles intersect only when they cross by more than this (1e-7: 20 nm on a 20 cm
/// object, about the resolution of `f32` coordinates there).
pub const SELF_INTERSECTION_RELATIVE: f64 = 1e-7;

/// Triangles per BVH leaf.
const LEAF_SIZE: usize = 4;

/// One triangle prepared for the tests.
struct Tri {
    index: usize,
    ids: [u32; 3],
    p: [DVec3; 3],
    /// Unit normal.
    n: DVec3,
    /// Bounding box, grown by the margin.
    lo: DVec3,
    hi: DVec3,
}

/// A BVH node: a box and either two children or a range of `order`.
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Children (internal) or `[start, end)` into the triangle order (leaf).
    kids: [usize; 2],
    leaf: bool,
}

/// A self-intersection measured for the tolerance of [`TriMesh::self_intersection`]: the pair
/// that decides whether the mesh is accepted (the first refused pair, else the deepest
/// accepted one).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SelfIntersection {
    /// The two triangles (indices of the welded mesh, the smaller first).
    pub triangles: [usize; 2],
    /// How far the farthest corner of either triangle lies behind the other's plane, metres
    /// (0 for a coplanar overlap or a fold).
    pub depth_m: f64,
    /// Length of the segment the two triangles cross along, metres; `None` for a coplanar
    /// overlap, a fold or a repeated triangle, which have no such segment (always refused).
    pub segment_m: Option<f64>,
    /// Within the tolerance: the segment is no longer and no corner deeper than it.
    pub accepted: bool,
    /// Intersecting pairs in the mesh, all of them, refused or not.
    pub pairs: usize,
}

impl TriMesh {
    /// The first pair of triangles (indices, the smaller first) that intersect other than
    /// along their shared corners and edges, or `None`: a BVH over the triangles traversed
    /// against itself, each close pair tested in `f64` with shared corners and edges taken
    /// into account, within a margin of [`SELF_INTERSECTION_RELATIVE`] of the mesh's size.
    /// Welded meshes only (neighbours must share vertex indices). About 0.1 s for the
    /// 16,384-triangle YCB scans on one core.
    pub fn find_self_intersection(&self) -> Option<[usize; 2]> {
        let mut found: Option<[usize; 2]> = None;
        self.for_each_intersecting_pair(|s, t, _| {
            let pair = [s.index.min(t.index), s.index.max(t.index)];
            // The smallest pair, so the answer does not depend on the tree.
            if found.is_none_or(|f| pair < f) {
                found = Some(pair);
            }
        });
        found
    }

    /// The self-intersection that decides whether the mesh is usable at `tolerance_m`
    /// metres, or `None` when no two triangles intersect ([`TriMesh::find_self_intersection`]'s
    /// test).
    ///
    /// A pair is accepted when the segment it crosses along is at most `tolerance_m` long and
    /// no corner of either triangle lies more than `tolerance_m` behind the other's plane
    /// (behind: against its outward normal): a scanned surface that touches itself that
    /// little moves no signed distance by more than the tolerance. Coplanar overlaps, folds
    /// and repeated triangles are never accepted. The answer is the refused pair with the
    /// smallest indices when there is one (`accepted` false), else the accepted pair with
    /// the largest depth; `pairs` counts every intersecting pair.
    pub fn self_intersection(&self, tolerance_m: f64) -> Option<SelfIntersection> {
        let mut refused: Option<SelfIntersection> = None;
        let mut deepest: Option<SelfIntersection> = None;
        let mut pairs = 0;
        self.for_each_intersecting_pair(|s, t, eps| {
            pairs += 1;
            let (s, t) = if s.index < t.index { (s, t) } else { (t, s) };
            let (depth_m, segment_m) = crossing_measure(s, t, eps);
            let accepted = segment_m.is_some_and(|l| l <= tolerance_m) && depth_m <= tolerance_m;
            let found = SelfIntersection {
                triangles: [s.index, t.index],
                depth_m,
                segment_m,
                accepted,
                pairs: 0,
            };
            if !accepted {
                if refused.is_none_or(|r| found.triangles < r.triangles) {
                    refused = Some(found);
                }
            } else if deepest.is_none_or(|d| {
                (found.depth_m, std::cmp::Reverse(found.triangles))
                    > (d.depth_m, std::cmp::Reverse(d.triangles))
            }) {
                deepest = Some(found);
            }
        });
        refused
            .or(deepest)
            .map(|found| SelfIntersection { pairs, ..found })
    }

    /// Calls `visit` on every pair of (non zero-area) triangles that intersect (module docs),
    /// each pair once, in an order that depends on the tree.
    fn for_each_intersecting_pair(&self, mut visit: impl FnMut(&Tri, &Tri, f64)) {
        let (lo, hi) = self.aabb();
        let eps = SELF_INTERSECTION_RELATIVE * (hi.as_dvec3() - lo.as_dvec3()).length();
        let tris: Vec<Tri> = (0..self.triangles.len())
            .filter(|&t| !self.is_zero_area(t))
            .map(|t| {
                let ids = self.triangles[t];
                let p = ids.map(|i| self.positions[i as usize].as_dvec3());
                Tri {
                    index: t,
                    ids,
                    n: (p[1] - p[0]).cross(p[2] - p[0]).normalize(),
                    lo: p[0].min(p[1]).min(p[2]) - eps,
                    hi: p[0].max(p[1]).max(p[2]) + eps,
                    p,
                }
            })
            .collect();
        if tris.len() < 2 {
            return;
        }
        let mut order: Vec<usize> = (0..tris.len()).collect();
        let mut nodes = Vec::new();
        build(&tris, &mut order, 0, tris.len(), eps, &mut nodes);
        let mut stack = vec![(0usize, 0usize)];
        while let Some((a, b)) = stack.pop() {
            let (na, nb) = (&nodes[a], &nodes[b]);
            if na.lo.cmpgt(nb.hi).any() || nb.lo.cmpgt(na.hi).any() {
                continue;
            }
            match (na.leaf, nb.leaf) {
                (true, true) => {
                    for x in na.kids[0]..na.kids[1] {
                        let start = if a == b { x + 1 } else { nb.kids[0] };
                        for y in start..nb.kids[1] {
                            let (s, t) = (&tris[order[x]], &tris[order[y]]);
                            let apart = s.lo.cmpgt(t.hi).any() || t.lo.cmpgt(s.hi).any();
                            if !apart && intersect(s, t, eps) {
                                visit(s, t, eps);
                            }
                        }
                    }
                }
                _ if a == b => {
                    let [l, r] = na.kids;
                    stack.extend([(l, l), (r, r), (l, r)]);
                }
                (false, true) => stack.extend(na.kids.map(|k| (k, b))),
                (true, false) => stack.extend(nb.kids.map(|k| (a, k))),
                (false, false) => {
                    let [l, r] = na.kids;
                    stack.extend([(l, b), (r, b)]);
                }
            }
        }
    }
}

/// Depth and crossing segment of two intersecting triangles: how far the farthest corner of
/// either lies behind the other's plane, and the length of the overlap of their intervals on
/// the planes' common line (`None` for a coplanar overlap within `eps`, a fold onto a shared
/// edge or the same triangle twice: no crossing line there).
fn crossing_measure(a: &Tri, b: &Tri, eps: f64) -> (f64, Option<f64>) {
    let da = plane_distances(b, &a.p);
    let db = plane_distances(a, &b.p);
    let depth = da.iter().chain(&db).fold(0.0f64, |m, &d| m.max(-d));
    let shared = a.ids.iter().filter(|i| b.ids.contains(i)).count();
    let coplanar = db.iter().all(|d| d.abs() <= eps) || da.iter().all(|d| d.abs() <= eps);
    let direction = a.n.cross(b.n);
    if shared >= 2 || coplanar || direction.length() <= 1e-12 {
        return (depth, None);
    }
    let direction = direction.normalize();
    let segment = match (
        interval(&a.p, &da, direction),
        interval(&b.p, &db, direction),
    ) {
        (Some(ia), Some(ib)) => Some((ia.1.min(ib.1) - ia.0.max(ib.0)).max(0.0)),
        _ => None,
    };
    (depth, segment)
}

/// Builds the subtree of `order[start..end]`; returns its node index.
fn build(
    tris: &[Tri],
    order: &mut [usize],
    start: usize,
    end: usize,
    eps: f64,
    nodes: &mut Vec<Node>,
) -> usize {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let mut clo = lo;
    let mut chi = hi;
    for &t in &order[start..end] {
        for p in tris[t].p {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let c = (tris[t].p[0] + tris[t].p[1] + tris[t].p[2]) / 3.0;
        clo = clo.min(c);
        chi = chi.max(c);
    }
    let index = nodes.len();
    nodes.push(Node {
        lo: lo - eps,
        hi: hi + eps,
        kids: [start, end],
        leaf: true,
    });
    if end - start <= LEAF_SIZE {
        return index;
    }
    // Median split along the longest axis of the centroids: depth stays log2(n).
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = (start + end) / 2;
    let key = |t: &usize| (tris[*t].p[0] + tris[*t].p[1] + tris[*t].p[2])[axis];
    order[start..end].select_nth_unstable_by(mid - start, |a, b| key(a).total_cmp(&key(b)));
    let left = build(tris, order, start, mid, eps, nodes);
    let right = build(tris, order, mid, end, eps, nodes);
    nodes[index].kids = [left, right];
    nodes[index].leaf = false;
    index
}

/// Whether two triangles intersect (module docs), `eps` the margin in metres.
fn intersect(a: &Tri, b: &Tri, eps: f64) -> bool {
    let mut shared = [(0usize, 0usize); 3];
    let mut count = 0;
    for i in 0..3 {
        for j in 0..3 {
            if a.ids[i] == b.ids[j] && count < 3 {
                shared[count] = (i, j);
                count += 1;
            }
        }
    }
    let shared = &shared[..count];
    match shared.len() {
        0 => disjoint_pair(a, b, eps),
        1 => {
            let (i, j) = shared[0];
            corner_pair(a, i, b, j, eps)
        }
        2 => {
            // The corners not on the shared edge.
            let third_a = (0..3)
                .find(|&i| shared.iter().all(|s| s.0 != i))
                .unwrap_or(0);
            let third_b = (0..3)
                .find(|&j| shared.iter().all(|s| s.1 != j))
                .unwrap_or(0);
            let u = a.p[shared[0].0];
            let w = a.p[shared[1].0];
            folded(u, w, a.p[third_a], b.p[third_b], a.n, eps)
        }
        _ => true,
    }
}

/// Signed distances of `points` from the plane of `t`.
fn plane_distances(t: &Tri, points: &[DVec3; 3]) -> [f64; 3] {
    points.map(|p| (p - t.p[0]).dot(t.n))
}

/// Two triangles without a shared corner.
fn disjoint_pair(a: &Tri, b: &Tri, eps: f64) -> bool {
    let db = plane_distances(a, &b.p);
    if db.iter().all(|&d| d > eps) || db.iter().all(|&d| d < -eps) {
        return false;
    }
    let da = plane_distances(b, &a.p);
    if da.iter().all(|&d| d > eps) || da.iter().all(|&d| d < -eps) {
        return false;
    }
    if db.iter().all(|d| d.abs() <= eps) {
        return coplanar_overlap(a, b, eps);
    }
    // Both cross the other's plane: compare their intervals on the planes' common line.
    let direction = a.n.cross(b.n);
    if direction.length() <= 1e-12 {
        return false;
    }
    let direction = direction.normalize();
    let (Some(ia), Some(ib)) = (
        interval(&a.p, &da, direction),
        interval(&b.p, &db, direction),
    ) else {
        return false;
    };
    ia.1.min(ib.1) - ia.0.max(ib.0) > eps
}

/// The interval along `direction` of the points of triangle `p` on the plane where its corner
/// distances `d` vanish, or `None` when it only touches it.
fn interval(p: &[DVec3; 3], d: &[f64; 3], direction: DVec3) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |t: f64| {
        lo = lo.min(t);
        hi = hi.max(t);
    };
    for k in 0..3 {
        let (i, j) = (k, (k + 1) % 3);
        if d[i] == 0.0 {
            add(p[i].dot(direction));
        }
        if (d[i] < 0.0 && d[j] > 0.0) || (d[i] > 0.0 && d[j] < 0.0) {
            let s = d[i] / (d[i] - d[j]);
            add((p[i] + (p[j] - p[i]) * s).dot(direction));
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// 2-D coordinates in the plane of unit normal `n` (u × v = n).
fn plane_basis(n: DVec3) -> (DVec3, DVec3) {
    let u = n.any_orthonormal_vector();
    (u, n.cross(u))
}

/// `(b − a) × (c − a)` in 2-D.
fn cross2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Whether `p` lies inside triangle `t` (2-D, either winding) farther than `eps` from its edges.
fn strictly_inside(t: &[DVec2; 3], p: DVec2, eps: f64) -> bool {
    let sign = cross2(t[0], t[1], t[2]).signum();
    (0..3).all(|k| {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let length = (b - a).length();
        length > 0.0 && sign * cross2(a, b, p) / length > eps
    })
}

/// Whether the open segments ab and cd cross each other by more than `eps`.
fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2, eps: f64) -> bool {
    let (lab, lcd) = ((b - a).length(), (d - c).length());
    if lab == 0.0 || lcd == 0.0 {
        return false;
    }
    let (d1, d2) = (cross2(a, b, c) / lab, cross2(a, b, d) / lab);
    let (d3, d4) = (cross2(c, d, a) / lcd, cross2(c, d, b) / lcd);
    ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps))
        && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps))
}

/// Two coplanar triangles without a shared corner: do their interiors overlap?
fn coplanar_overlap(a: &Tri, b: &Tri, eps: f64) -> bool {
    let (u, v) = plane_basis(a.n);
    let flat = |p: DVec3| DVec2::new(p.dot(u), p.dot(v));
    let pa = a.p.map(flat);
    let pb = b.p.map(flat);
    for i in 0..3 {
        for j in 0..3 {
            if segments_cross(pa[i], pa[(i + 1) % 3], pb[j], pb[(j + 1) % 3], eps) {
                return true;
            }
        }
    }
    pa.iter().any(|&p| strictly_inside(&pb, p, eps))
        || pb.iter().any(|&p| strictly_inside(&pa, p, eps))
}

/// Whether the segment pq crosses the interior of triangle `t` by more than `eps`.
fn segment_crosses(t: &Tri, p: DVec3, q: DVec3, eps: f64) -> bool {
    let (dp, dq) = ((p - t.p[0]).dot(t.n), (q - t.p[0]).dot(t.n));
    if !((dp > eps && dq < -eps) || (dp < -eps && dq > eps)) {
        return false;
    }
    let x = p + (q - p) * (dp / (dp - dq));
    let (u, v) = plane_basis(t.n);
    let flat = |p: DVec3| DVec2::new(p.dot(u), p.dot(v));
    strictly_inside(&t.p.map(flat), flat(x), eps)
}

/// Triangles `a` and `b` sharing exactly one corner (`a.p[i] == b.p[j]`).
fn corner_pair(a: &Tri, i: usize, b: &Tri, j: usize, eps: f64) -> bool {
    let (a1, a2) = (a.p[(i + 1) % 3], a.p[(i + 2) % 3]);
    let (b1, b2) = (b.p[(j + 1) % 3], b.p[(j + 2) % 3]);
    let coplanar = plane_distances(a, &b.p).iter().all(|d| d.abs() <= eps);
    if !coplanar {
        return segment_crosses(b, a1, a2, eps) || segment_crosses(a, b1, b2, eps);
    }
    // In a common plane: do the two corners at the shared vertex overlap?
    let v = a.p[i];
    let (u, w) = plane_basis(a.n);
    let dir = |p: DVec3| {
        let d = p - v;
        DVec2::new(d.dot(u), d.dot(w)).normalize_or_zero()
    };
    // `a` winds counter-clockwise in (u, w): its corner runs from a1 to a2; `b` runs the
    // same way when its normal agrees, else the other way.
    let (sa, ea) = (dir(a1), dir(a2));
    let (sb, eb) = if b.n.dot(a.n) > 0.0 {
        (dir(b1), dir(b2))
    } else {
        (dir(b2), dir(b1))
    };
    // The margin as an angle at a distance of the shorter edge.
    let reach = [a1, a2, b1, b2]
        .iter()
        .map(|p| (*p - v).length())
        .fold(f64::INFINITY, f64::min);
    let angle = if reach > 0.0 { eps / reach } else { 1.0 };
    let inside = |s: DVec2, e: DVec2, d: DVec2| s.perp_dot(d) > angle && d.perp_dot(e) > angle;
    inside(sa, ea, sb)
        || inside(sa, ea, eb)
        || inside(sb, eb, sa)
        || inside(sb, eb, ea)
        || ((sa - sb).length() <= angle && (ea - eb).length() <= angle)
}

/// Two triangles on the edge uw with the other corners `a` (normal `n` of its triangle) and
/// `b`: folded flat onto each other?
fn folded(u: DVec3, w: DVec3, a: DVec3, b: DVec3, n: DVec3, eps: f64) -> bool {
    if (b - u).dot(n).abs() > eps {
        return false;
    }
    let edge = (w - u).normalize_or_zero();
    // Distances from the edge line, within the plane, signed by side.
    let side = |p: DVec3| edge.cross(p - u).dot(n);
    let (sa, sb) = (side(a), side(b));
    (sa > eps && sb > eps) || (sa < -eps && sb < -eps)
}
