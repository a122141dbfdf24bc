//! Triangulation of one planar polygon (an OBJ face of more than three vertices) by ear
//! clipping in the polygon's own plane.
//!
//! A fan from the first vertex is only right for convex polygons: a concave one (a star-shaped
//! cap) becomes overlapping triangles that a closed mesh can hide. Here the polygon is
//! projected onto its plane (the Newell normal), refused unless it is planar within
//! [`FACE_PLANARITY_RELATIVE`] of its size and simple (no two edges meet except neighbours
//! at their shared vertex), and then clipped ear by ear: a convex corner whose triangle holds
//! no other vertex is cut off. Each triangle keeps the polygon's winding. Starting at the
//! second vertex, a convex polygon gives exactly the fan `(0, i, i + 1)`.

use glam::{DVec2, DVec3, Vec3};

/// A face is planar when no vertex is farther from its best plane than this fraction of its
/// diameter (0.1 %, about a 0.1° fold of a square): otherwise the file does not say which
/// surface it means, and each triangulation would give another.
pub const FACE_PLANARITY_RELATIVE: f64 = 1e-3;

/// Appends the triangles of the polygon `corners` (indices into `positions`, in order) to
/// `out`. A polygon of zero area (all vertices on one line) gives a fan of zero-area
/// triangles, which the mesh checks tolerate; a non-planar or self-crossing polygon is an
/// error whose text says why.
pub(super) fn triangulate(
    positions: &[Vec3],
    corners: &[u32],
    out: &mut Vec<[u32; 3]>,
) -> Result<(), String> {
    let n = corners.len();
    debug_assert!(n >= 3);
    let points: Vec<DVec3> = corners
        .iter()
        .map(|&i| positions[i as usize].as_dvec3())
        .collect();
    let centre = points.iter().copied().sum::<DVec3>() / n as f64;
    let mut normal = DVec3::ZERO;
    for k in 0..n {
        let (a, b) = (points[k] - centre, points[(k + 1) % n] - centre);
        normal += a.cross(b);
    }
    let diameter = points
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0, f64::max)
        * 2.0;
    // Twice the area is |normal|: relative to the diameter², below f32 resolution is a line
    // (or a polygon whose lobes cancel, like a bow-tie: not simple).
    if normal.length() <= 1e-12 * diameter * diameter || diameter == 0.0 {
        if !collinear(&points, diameter) {
            return Err(format!(
                "face of {n} vertices is not a simple polygon: its edges cross (its signed \
                 area is zero)"
            ));
        }
        fan(corners, out);
        return Ok(());
    }
    let unit = normal.normalize();
    let deviation = points
        .iter()
        .map(|p| (*p - centre).dot(unit).abs())
        .fold(0.0, f64::max);
    if deviation > FACE_PLANARITY_RELATIVE * diameter {
        return Err(format!(
            "face of {n} vertices is not planar: a vertex lies {deviation:.3e} m from its plane, \
             more than {FACE_PLANARITY_RELATIVE} of its {diameter:.3e} m size; triangulate it \
             in the exporter"
        ));
    }
    // Orthonormal (u, v) with u × v = unit: the polygon winds counter-clockwise in it.
    let u = unit.any_orthonormal_vector();
    let v = unit.cross(u);
    let flat: Vec<DVec2> = points
        .iter()
        .map(|p| DVec2::new((*p - centre).dot(u), (*p - centre).dot(v)))
        .collect();
    if let Some((a, b)) = crossing_edges(&flat) {
        return Err(format!(
            "face of {n} vertices is not a simple polygon: its edges {} and {} meet (1-based \
             positions in the face)",
            a + 1,
            b + 1
        ));
    }
    clip_ears(&flat, corners, out)
}

/// Whether every point lies within 1e-6 of `diameter` of the line through the two points
/// farthest apart among the first and the others.
fn collinear(points: &[DVec3], diameter: f64) -> bool {
    let a = points[0];
    let b = points
        .iter()
        .copied()
        .max_by(|p, q| {
            (*p - a)
                .length_squared()
                .total_cmp(&(*q - a).length_squared())
        })
        .unwrap_or(a);
    let direction = (b - a).normalize_or_zero();
    points
        .iter()
        .all(|p| (*p - a).reject_from_normalized(direction).length() <= 1e-6 * diameter)
}

/// The fan `(0, i, i + 1)`.
fn fan(corners: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..corners.len() - 1 {
        out.push([corners[0], corners[i], corners[i + 1]]);
    }
}

/// `(b − a) × (c − a)`: positive when a, b, c turn counter-clockwise.
fn cross(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// The first two non-adjacent edges (edge k runs from vertex k to k + 1) that touch or cross,
/// or two vertices at the same place.
fn crossing_edges(p: &[DVec2]) -> Option<(usize, usize)> {
    let n = p.len();
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (c, d) = (p[j], p[(j + 1) % n]);
            if adjacent {
                // Neighbours share one vertex; they overlap only when folded back on it.
                let (shared, other_a, other_b) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let folded = cross(shared, other_a, other_b) == 0.0
                    && (other_a - shared).dot(other_b - shared) > 0.0;
                if folded || other_a == other_b {
                    return Some((i, j));
                }
            } else if segments_meet(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Whether the closed segments ab and cd share a point.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: DVec2, q: DVec2, r: DVec2| {
        // r on segment pq, given collinear.
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    (d1 == 0.0 && on(a, b, c))
        || (d2 == 0.0 && on(a, b, d))
        || (d3 == 0.0 && on(c, d, a))
        || (d4 == 0.0 && on(c, d, b))
}

/// Whether `p` lies inside or on the counter-clockwise triangle abc.
fn in_triangle(a: DVec2, b: DVec2, c: DVec2, p: DVec2) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

/// Ear clipping of a simple counter-clockwise polygon.
fn clip_ears(p: &[DVec2], corners: &[u32], out: &mut Vec<[u32; 3]>) -> Result<(), String> {
    let n = p.len();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut remaining = n;
    let mut current = 1 % n;
    // Corners tried since the last clip: a full lap without an ear ends the loop.
    let mut tried = 0;
    while remaining > 3 {
        let (a, c) = (prev[current], next[current]);
        let convex = cross(p[a], p[current], p[c]) > 0.0;
        let is_ear = convex && {
            let mut k = next[c];
            let mut empty = true;
            while k != a {
                // Only a reflex (or flat) vertex can lie inside a convex corner's triangle.
                let reflex = cross(p[prev[k]], p[k], p[next[k]]) <= 0.0;
                if reflex && in_triangle(p[a], p[current], p[c], p[k]) {
                    empty = false;
                    break;
                }
                k = next[k];
            }
            empty
        };
        if is_ear {
            out.push([corners[a], corners[current], corners[c]]);
            next[a] = c;
            prev[c] = a;
            remaining -= 1;
            tried = 0;
            current = c;
        } else {
            tried += 1;
            if tried > remaining {
                // Only collinear runs are left (no convex corner): they enclose no area.
                break;
            }
            current = next[current];
        }
    }
    // The last triangle, or the zero-area rest of a polygon whose ears are all clipped, from
    // its first remaining corner (so a convex polygon ends the fan with (0, n − 2, n − 1)).
    let mut start = current;
    let mut k = next[current];
    while k != current {
        start = start.min(k);
        k = next[k];
    }
    if remaining > 3 {
        let mut twice_area = 0.0;
        let mut k = start;
        loop {
            twice_area += p[k].perp_dot(p[next[k]]);
            k = next[k];
            if k == start {
                break;
            }
        }
        let size = p.iter().map(|q| q.length()).fold(0.0, f64::max);
        if twice_area.abs() > 1e-12 * size * size {
            return Err(format!(
                "face of {n} vertices: no ear left to clip among {remaining} vertices \
                 (rounding in a nearly degenerate polygon); triangulate it in the exporter"
            ));
        }
    }
    let mut k = next[start];
    while next[k] != start {
        out.push([corners[start], corners[k], corners[next[k]]]);
        k = next[k];
    }
    Ok(())
}
