//! Closed, outward surfaces built for the bundled assets: surfaces of revolution from an
//! `(r, z)` profile, tapered capsules (phalanges) and boxes with rounded edges (palm, box).
//!
//! All arithmetic is `f64` and only the final positions are rounded to `f32`, so the
//! generated files do not depend on the precision of intermediate `f32` trigonometry.
//! Every constructor yields a closed, edge-manifold mesh wound counter-clockwise seen from
//! outside (positive signed volume); `tests/cpu/assets.rs` checks that with
//! [`TriMesh::validate`].

use std::collections::BTreeMap;

use glam::Vec3;

use crate::mesh::TriMesh;

/// One point of a revolution profile: distance from the axis `r` and height `z`, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ProfilePoint {
    /// Distance from the axis, metres (0 only at the two ends: the poles).
    pub(crate) r: f64,
    /// Height along the axis, metres.
    pub(crate) z: f64,
}

/// Revolves a profile about the z axis into a closed surface.
///
/// The profile runs from a pole on the axis (`r == 0`) to another pole, with `r > 0` in
/// between; the material lies on the left of the direction of travel in the `(r, z)` half
/// plane, so the outward normal is the travel direction turned clockwise (e.g. up the
/// outer wall of a solid: normal pointing away from the axis). A profile may fold back
/// (a cup's inner wall) as long as it does not cross itself.
pub(crate) fn revolve_z(name: &str, profile: &[ProfilePoint], segments: u32) -> TriMesh {
    assert!(
        profile.len() >= 3,
        "a revolution profile needs two poles and a ring"
    );
    assert!(
        segments >= 3,
        "a surface of revolution needs at least 3 segments"
    );
    let rings = &profile[1..profile.len() - 1];
    let seg = segments as usize;
    let mut positions = Vec::with_capacity(rings.len() * seg + 2);
    let first = profile[0];
    let last = profile[profile.len() - 1];
    positions.push(vec3(0.0, 0.0, first.z));
    for point in rings {
        for s in 0..seg {
            let phi = std::f64::consts::TAU * s as f64 / seg as f64;
            positions.push(vec3(point.r * phi.cos(), point.r * phi.sin(), point.z));
        }
    }
    let top = positions.len() as u32;
    positions.push(vec3(0.0, 0.0, last.z));

    let ring_vertex = |ring: usize, s: usize| (1 + ring * seg + s % seg) as u32;
    let mut triangles = Vec::with_capacity(2 * seg * rings.len());
    for s in 0..seg {
        triangles.push([0, ring_vertex(0, s + 1), ring_vertex(0, s)]);
    }
    for ring in 0..rings.len() - 1 {
        for s in 0..seg {
            let a = ring_vertex(ring, s);
            let b = ring_vertex(ring, s + 1);
            let c = ring_vertex(ring + 1, s + 1);
            let d = ring_vertex(ring + 1, s);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    let last_ring = rings.len() - 1;
    for s in 0..seg {
        triangles.push([
            ring_vertex(last_ring, s),
            ring_vertex(last_ring, s + 1),
            top,
        ]);
    }
    TriMesh {
        name: name.to_string(),
        positions,
        triangles,
    }
}

/// Points on a circular arc of the profile plane: centre `(r, z)`, radius, from angle `a0` to
/// `a1` (radians, measured from the +r axis towards +z), `steps` segments, both ends included.
pub(crate) fn arc(
    centre: (f64, f64),
    radius: f64,
    a0: f64,
    a1: f64,
    steps: u32,
) -> Vec<ProfilePoint> {
    (0..=steps)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f64 / steps as f64;
            ProfilePoint {
                r: centre.0 + radius * a.cos(),
                z: centre.1 + radius * a.sin(),
            }
        })
        .collect()
}

/// Points on a straight profile segment from `a` to `b` in `steps` segments, both ends included.
pub(crate) fn line(a: (f64, f64), b: (f64, f64), steps: u32) -> Vec<ProfilePoint> {
    (0..=steps)
        .map(|k| {
            let t = k as f64 / steps as f64;
            ProfilePoint {
                r: a.0 + (b.0 - a.0) * t,
                z: a.1 + (b.1 - a.1) * t,
            }
        })
        .collect()
}

/// Joins profile pieces, dropping a point equal to the previous one (pieces share ends).
pub(crate) fn join(pieces: &[Vec<ProfilePoint>]) -> Vec<ProfilePoint> {
    let mut out: Vec<ProfilePoint> = Vec::new();
    for point in pieces.iter().flatten() {
        let same = out
            .last()
            .is_some_and(|p| (p.r - point.r).abs() < 1e-12 && (p.z - point.z).abs() < 1e-12);
        if !same {
            out.push(*point);
        }
    }
    out
}

/// A tapered capsule along +x: a sphere of radius `r_start` centred at the origin joined by a
/// cone to a sphere of radius `r_end` centred at `(length, 0, 0)`. Phalanges: the link frame
/// sits at the joint (sphere centre), so the rounded end turns in place when the joint moves.
pub(crate) fn capsule_x(
    name: &str,
    r_start: f64,
    r_end: f64,
    length: f64,
    segments: u32,
) -> TriMesh {
    let cap_steps = (segments / 4).max(2);
    let body_steps = ((length / 0.005).ceil() as u32).max(1);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let profile = join(&[
        arc((0.0, 0.0), r_start, -half_pi, 0.0, cap_steps),
        line((r_start, 0.0), (r_end, length), body_steps),
        arc((0.0, length), r_end, 0.0, half_pi, cap_steps),
    ]);
    let mut mesh = revolve_z(name, &fix_poles(profile), segments);
    // (x, y, z) -> (z, x, y) is a rotation (cyclic permutation), so winding stays outward.
    for p in &mut mesh.positions {
        *p = Vec3::new(p.z, p.x, p.y);
    }
    mesh
}

/// Forces the first and last profile points exactly onto the axis (arcs end at
/// `cos(±π/2) ≈ 6e-17`, which must be a pole, not a tiny ring).
pub(crate) fn fix_poles(mut profile: Vec<ProfilePoint>) -> Vec<ProfilePoint> {
    if let Some(first) = profile.first_mut() {
        first.r = 0.0;
    }
    if let Some(last) = profile.last_mut() {
        last.r = 0.0;
    }
    profile
}

/// A box with half extents `half` (metres) whose edges and corners are rounded with
/// `radius`, centred at the origin. `spacing` is the target grid step on the flat faces and
/// `round_steps` the segments per quarter round.
///
/// Built on a cube grid: each grid point `q` of the outer box surface maps to
/// `c + radius * normalize(q - c)` with `c` = `q` clamped into the inner box
/// (`half - radius`); the rounding band nodes are spaced by equal angle, so flat faces stay
/// flat and edges become quarter cylinders.
pub(crate) fn rounded_box(
    name: &str,
    half: [f64; 3],
    radius: f64,
    spacing: f64,
    round_steps: u32,
) -> TriMesh {
    assert!(
        half.iter().all(|&h| radius > 0.0 && h >= radius),
        "rounding radius must be positive and fit in the box"
    );
    let inner = half.map(|h| h - radius);
    let nodes: Vec<Vec<f64>> = (0..3)
        .map(|axis| axis_nodes(inner[axis], radius, spacing, round_steps))
        .collect();
    let mut index_of: BTreeMap<[usize; 3], u32> = BTreeMap::new();
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut vertex = |key: [usize; 3]| -> u32 {
        *index_of.entry(key).or_insert_with(|| {
            let q = [nodes[0][key[0]], nodes[1][key[1]], nodes[2][key[2]]];
            let c = [0, 1, 2].map(|a| q[a].clamp(-inner[a], inner[a]));
            let d = [0, 1, 2].map(|a| q[a] - c[a]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let p = [0, 1, 2].map(|a| c[a] + radius * d[a] / len);
            positions.push(vec3(p[0], p[1], p[2]));
            (positions.len() - 1) as u32
        })
    };
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, nodes[axis].len() - 1] {
            let outward_positive = side != 0;
            for i in 0..nodes[u].len() - 1 {
                for j in 0..nodes[v].len() - 1 {
                    let key = |du: usize, dv: usize| {
                        let mut k = [0usize; 3];
                        k[axis] = side;
                        k[u] = i + du;
                        k[v] = j + dv;
                        k
                    };
                    let a = vertex(key(0, 0));
                    let b = vertex(key(1, 0));
                    let c = vertex(key(1, 1));
                    let d = vertex(key(0, 1));
                    // e_u x e_v = e_axis: (a, b, c) faces +axis.
                    if outward_positive {
                        triangles.push([a, b, c]);
                        triangles.push([a, c, d]);
                    } else {
                        triangles.push([a, c, b]);
                        triangles.push([a, d, c]);
                    }
                }
            }
        }
    }
    TriMesh {
        name: name.to_string(),
        positions,
        triangles,
    }
}

/// Grid nodes along one axis of [`rounded_box`]: equal-angle nodes in the two rounding bands,
/// uniform nodes of about `spacing` on the flat part.
fn axis_nodes(inner: f64, radius: f64, spacing: f64, round_steps: u32) -> Vec<f64> {
    let quarter = std::f64::consts::FRAC_PI_4;
    let band: Vec<f64> = (1..=round_steps)
        .map(|k| inner + radius * (quarter * k as f64 / round_steps as f64).tan())
        .collect();
    let flat_steps = ((2.0 * inner / spacing).round() as u32).max(1);
    let mut nodes: Vec<f64> = band.iter().rev().map(|x| -x).collect();
    for k in 0..=flat_steps {
        nodes.push(-inner + 2.0 * inner * k as f64 / flat_steps as f64);
    }
    if inner == 0.0 {
        nodes.dedup();
    }
    nodes.extend(band);
    nodes
}

fn vec3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x as f32, y as f32, z as f32)
}
