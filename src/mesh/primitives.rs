//! Closed, outward primitive solids centred on the origin: box, cylinder and capsule (axis z,
//! the URDF convention) and the icosphere.
//!
//! Sizes are taken as given: the caller (URDF loader, asset generator) validates them. A zero
//! size gives a degenerate mesh and a negative one an inverted mesh, both of which
//! [`TriMesh::validate`] reports as not solid.

use std::collections::HashMap;
use std::f32::consts::PI;

use glam::Vec3;

use super::TriMesh;

/// Fewest segments around a round primitive.
const MIN_SEGMENTS: u32 = 3;
/// Most icosphere subdivisions (20 · 4⁸ = 1.3 M triangles).
const MAX_SUBDIVISIONS: u32 = 8;

impl TriMesh {
    /// Box with the given half extents (metres), 8 vertices, 12 triangles.
    pub fn cuboid(half_extents: Vec3) -> TriMesh {
        let h = half_extents;
        let positions = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { -h.x } else { h.x },
                    if i & 2 == 0 { -h.y } else { h.y },
                    if i & 4 == 0 { -h.z } else { h.z },
                )
            })
            .collect();
        // Vertex i has bit 0 = +x, bit 1 = +y, bit 2 = +z; each quad counter-clockwise outside.
        let quads = [
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
        ];
        let triangles = quads
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
            .collect();
        TriMesh {
            name: format!("box {}x{}x{}", 2.0 * h.x, 2.0 * h.y, 2.0 * h.z),
            positions,
            triangles,
        }
    }

    /// Cylinder of `radius` and `length` (metres) along z, centred on the origin, as a prism
    /// on a regular polygon of `segments` sides (at least 3) inscribed in the circle.
    pub fn cylinder(radius: f32, length: f32, segments: u32) -> TriMesh {
        let n = segments.max(MIN_SEGMENTS);
        let half = 0.5 * length;
        let mut positions = Vec::with_capacity(2 * n as usize + 2);
        for z in [-half, half] {
            positions.extend((0..n).map(|k| ring_point(radius, k, n, z)));
        }
        let (bottom_centre, top_centre) = (2 * n, 2 * n + 1);
        positions.push(Vec3::new(0.0, 0.0, -half));
        positions.push(Vec3::new(0.0, 0.0, half));
        let mut triangles = Vec::with_capacity(4 * n as usize);
        for k in 0..n {
            let next = (k + 1) % n;
            let (b0, b1, t0, t1) = (k, next, n + k, n + next);
            triangles.push([b0, b1, t1]);
            triangles.push([b0, t1, t0]);
            triangles.push([bottom_centre, b1, b0]);
            triangles.push([top_centre, t0, t1]);
        }
        TriMesh {
            name: format!("cylinder r={radius} l={length}"),
            positions,
            triangles,
        }
    }

    /// Capsule along z, centred on the origin: a cylinder of `radius` whose straight part is
    /// `length` metres long (between the centres of the hemispherical caps; total extent
    /// `length + 2 radius`). `segments` (at least 3) around the axis; each cap has
    /// `max(segments / 4, 1)` latitude bands. With `length == 0` it is a sphere.
    pub fn capsule(radius: f32, length: f32, segments: u32) -> TriMesh {
        let n = segments.max(MIN_SEGMENTS);
        let bands = (n / 4).max(1);
        let half = 0.5 * length.max(0.0);
        // Rings from the top cap's first latitude down to the bottom cap's last one.
        let mut rings: Vec<(f32, f32)> = Vec::new(); // (ring radius, z)
        for i in 1..=bands {
            let polar = 0.5 * PI * i as f32 / bands as f32;
            rings.push((radius * polar.sin(), half + radius * polar.cos()));
        }
        for i in (if half > 0.0 { 0 } else { 1 })..bands {
            let polar = 0.5 * PI * (bands - i) as f32 / bands as f32;
            rings.push((radius * polar.sin(), -half - radius * polar.cos()));
        }
        let mut positions = vec![Vec3::new(0.0, 0.0, half + radius)];
        for &(ring_radius, z) in &rings {
            positions.extend((0..n).map(|k| ring_point(ring_radius, k, n, z)));
        }
        let south = positions.len() as u32;
        positions.push(Vec3::new(0.0, 0.0, -half - radius));
        let ring = |r: usize, k: u32| 1 + r as u32 * n + k % n;
        let mut triangles = Vec::new();
        for k in 0..n {
            triangles.push([0, ring(0, k), ring(0, k + 1)]);
            let last = rings.len() - 1;
            triangles.push([south, ring(last, k + 1), ring(last, k)]);
            for r in 0..last {
                let (a, b, c, d) = (
                    ring(r, k),
                    ring(r + 1, k),
                    ring(r + 1, k + 1),
                    ring(r, k + 1),
                );
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        TriMesh {
            name: format!("capsule r={radius} l={length}"),
            positions,
            triangles,
        }
    }

    /// Icosphere of `radius` metres: an icosahedron subdivided `subdivisions` times (at most
    /// 8), vertices on the sphere; 20 · 4^subdivisions triangles.
    pub fn sphere(radius: f32, subdivisions: u32) -> TriMesh {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut positions: Vec<Vec3> = [
            [-1.0, t, 0.0],
            [1.0, t, 0.0],
            [-1.0, -t, 0.0],
            [1.0, -t, 0.0],
            [0.0, -1.0, t],
            [0.0, 1.0, t],
            [0.0, -1.0, -t],
            [0.0, 1.0, -t],
            [t, 0.0, -1.0],
            [t, 0.0, 1.0],
            [-t, 0.0, -1.0],
            [-t, 0.0, 1.0],
        ]
        .iter()
        .map(|&p| Vec3::from_array(p).normalize())
        .collect();
        let mut triangles: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions.min(MAX_SUBDIVISIONS) {
            let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
            let mut midpoint = |i: u32, j: u32, positions: &mut Vec<Vec3>| {
                *midpoints.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    let m = (positions[i as usize] + positions[j as usize]).normalize();
                    positions.push(m);
                    positions.len() as u32 - 1
                })
            };
            let mut finer = Vec::with_capacity(triangles.len() * 4);
            for &[a, b, c] in &triangles {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            triangles = finer;
        }
        for p in &mut positions {
            *p *= radius;
        }
        TriMesh {
            name: format!("sphere r={radius}"),
            positions,
            triangles,
        }
    }
}

/// Point `k` of `n` on a circle of `radius` around the z axis at height `z`.
fn ring_point(radius: f32, k: u32, n: u32, z: f32) -> Vec3 {
    let angle = 2.0 * PI * k as f32 / n as f32;
    Vec3::new(radius * angle.cos(), radius * angle.sin(), z)
}
