//! Topology and orientation checks: open, non-manifold and inconsistently wound edges,
//! zero-area triangles, the signed volume and (through `intersect`) self-intersections.

use std::collections::HashMap;

use super::{MeshReport, TriMesh};

/// How a single undirected edge is used by the triangles of a mesh.
#[derive(Default, Clone, Copy)]
struct EdgeUse {
    /// Traversals from the smaller to the larger vertex index.
    forward: u32,
    /// Traversals from the larger to the smaller vertex index.
    backward: u32,
}

/// Relative area threshold: a triangle counts as zero-area when twice its area is below this
/// fraction of its longest edge squared (height below ~1e-7 of its length: a sliver f32
/// cannot resolve).
pub(super) const ZERO_AREA_RELATIVE: f32 = f32::EPSILON;

impl TriMesh {
    /// [`TriMesh::validate_topology`], and the first pair of self-intersecting triangles
    /// ([`TriMesh::find_self_intersection`]) when the topology is closed and consistent (an
    /// open or inconsistent mesh is refused for that already; the search needs its corners
    /// shared, i.e. a welded mesh).
    pub fn validate(&self) -> MeshReport {
        let mut report = self.validate_topology();
        if report.closed() && report.inconsistent_edges == 0 {
            report.self_intersection = self.find_self_intersection();
        }
        report
    }

    /// Counts open (used once), non-manifold (used three or more times) and inconsistent (two
    /// uses in the same direction) edges, zero-area triangles, and the signed volume (f64);
    /// does not look for self-intersections (`self_intersection` is `None`).
    ///
    /// Triangles with a repeated vertex index are counted as zero-area and take no part in the
    /// edge counts (they have no proper edges). Run [`TriMesh::weld`] first on meshes stored
    /// with duplicated vertices (texture seams, STL), or every edge will look open.
    pub fn validate_topology(&self) -> MeshReport {
        let mut open = 0;
        let mut non_manifold = 0;
        let mut inconsistent = 0;
        for usage in edge_uses(self).values() {
            match usage.forward + usage.backward {
                1 => open += 1,
                2 => inconsistent += usize::from(usage.forward != 1),
                _ => non_manifold += 1,
            }
        }
        MeshReport {
            triangles: self.triangles.len(),
            vertices: self.positions.len(),
            open_edges: open,
            non_manifold_edges: non_manifold,
            inconsistent_edges: inconsistent,
            zero_area_triangles: (0..self.triangles.len())
                .filter(|&t| self.is_zero_area(t))
                .count(),
            signed_volume: self.signed_volume(),
            self_intersection: None,
        }
    }

    /// The open edges (used by exactly one triangle) as vertex index pairs in the direction
    /// their triangle traverses them, sorted, for error messages and debugging.
    pub fn open_edges(&self) -> Vec<[u32; 2]> {
        let mut edges: Vec<[u32; 2]> = edge_uses(self)
            .into_iter()
            .filter(|(_, u)| u.forward + u.backward == 1)
            .map(|((lo, hi), u)| if u.forward == 1 { [lo, hi] } else { [hi, lo] })
            .collect();
        edges.sort_unstable();
        edges
    }

    /// Whether triangle `t` has a repeated index or (near) zero area (see
    /// [`ZERO_AREA_RELATIVE`]).
    pub(super) fn is_zero_area(&self, t: usize) -> bool {
        let [a, b, c] = self.triangles[t];
        if a == b || b == c || c == a {
            return true;
        }
        let [pa, pb, pc] = [a, b, c].map(|i| self.positions[i as usize]);
        let longest_sq = (pb - pa)
            .length_squared()
            .max((pc - pb).length_squared())
            .max((pa - pc).length_squared());
        let twice_area = (pb - pa).cross(pc - pa).length();
        twice_area.is_nan() || twice_area <= ZERO_AREA_RELATIVE * longest_sq
    }
}

/// Uses of every undirected edge (key: smaller index, larger index) of the proper triangles.
fn edge_uses(mesh: &TriMesh) -> HashMap<(u32, u32), EdgeUse> {
    let mut uses: HashMap<(u32, u32), EdgeUse> = HashMap::with_capacity(mesh.triangles.len() * 2);
    for &[a, b, c] in &mesh.triangles {
        if a == b || b == c || c == a {
            continue;
        }
        for (from, to) in [(a, b), (b, c), (c, a)] {
            let entry = uses.entry((from.min(to), from.max(to))).or_default();
            if from < to {
                entry.forward += 1;
            } else {
                entry.backward += 1;
            }
        }
    }
    uses
}

/// The thinnest closed piece of a mesh (see [`TriMesh::thinnest_component`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Thickness {
    /// Mean thickness `2·V/A` of the piece, metres.
    pub thickness_m: f64,
    /// Its enclosed volume, m³.
    pub volume_m3: f64,
    /// Its surface area, m².
    pub area_m2: f64,
    /// Its triangle count.
    pub triangles: usize,
    /// One of its vertices (welded index), to find it by.
    pub vertex: u32,
}

/// The edge whose two triangles are closest to folded flat onto each other (see
/// [`TriMesh::sharpest_edge`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SharpEdge {
    /// The edge's two vertices (welded indices).
    pub edge: [u32; 2],
    /// The angle between one triangle and the other folded back: π minus the angle between
    /// their normals, radians (0: the two lie on each other).
    pub angle_rad: f64,
}

impl TriMesh {
    /// The edge-connected piece with the smallest mean thickness `2·V/A` (enclosed volume
    /// over half its area: exact for a thin slab, whose two sides each have half the area,
    /// the mean height of a thin wedge or sliver, and at least a third of the smallest
    /// extent of any thicker solid), or `None` for a mesh without triangles. Meaningful for
    /// closed pieces; `V` is taken positive.
    pub fn thinnest_component(&self) -> Option<Thickness> {
        let mut parent: Vec<u32> = (0..self.positions.len() as u32).collect();
        fn root(parent: &mut [u32], mut v: u32) -> u32 {
            while parent[v as usize] != v {
                parent[v as usize] = parent[parent[v as usize] as usize];
                v = parent[v as usize];
            }
            v
        }
        for &[a, b, c] in &self.triangles {
            for (x, y) in [(a, b), (b, c)] {
                let (rx, ry) = (root(&mut parent, x), root(&mut parent, y));
                parent[rx.max(ry) as usize] = rx.min(ry);
            }
        }
        // Per piece: a reference corner (volume sums about it, for precision), V, A, count.
        let mut pieces: HashMap<u32, (glam::DVec3, f64, f64, usize)> = HashMap::new();
        for tri in &self.triangles {
            let piece = root(&mut parent, tri[0]);
            let [a, b, c] = tri.map(|i| self.positions[i as usize].as_dvec3());
            let entry = pieces.entry(piece).or_insert((a, 0.0, 0.0, 0));
            let o = entry.0;
            entry.1 += (a - o).dot((b - o).cross(c - o)) / 6.0;
            entry.2 += 0.5 * (b - a).cross(c - a).length();
            entry.3 += 1;
        }
        pieces
            .into_iter()
            .map(|(vertex, (_, volume, area, triangles))| Thickness {
                thickness_m: if area > 0.0 {
                    2.0 * volume.abs() / area
                } else {
                    0.0
                },
                volume_m3: volume.abs(),
                area_m2: area,
                triangles,
                vertex,
            })
            .min_by(|x, y| {
                (x.thickness_m, x.vertex)
                    .partial_cmp(&(y.thickness_m, y.vertex))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
    }

    /// The edge (shared by exactly two proper, non zero-area triangles) whose triangles come
    /// closest to lying on each other: the knife edge of a thin solid, or the slit of a thin
    /// gap. `None` when no edge has two such triangles. Computed in f64.
    pub fn sharpest_edge(&self) -> Option<SharpEdge> {
        let mut first: HashMap<(u32, u32), (usize, u32)> = HashMap::new();
        let mut best: Option<SharpEdge> = None;
        for (t, &[a, b, c]) in self.triangles.iter().enumerate() {
            if self.is_zero_area(t) {
                continue;
            }
            for (from, to) in [(a, b), (b, c), (c, a)] {
                let key = (from.min(to), from.max(to));
                let Some(&(other, count)) = first.get(&key) else {
                    first.insert(key, (t, 1));
                    continue;
                };
                first.insert(key, (other, count + 1));
                if count != 1 {
                    continue;
                }
                let (n1, n2) = (self.normal_f64(other), self.normal_f64(t));
                let angle = n1.cross(n2).length().atan2(-n1.dot(n2));
                if best.is_none_or(|e| angle < e.angle_rad) {
                    best = Some(SharpEdge {
                        edge: [key.0, key.1],
                        angle_rad: angle,
                    });
                }
            }
        }
        best
    }

    /// Unit normal of triangle `t`, f64.
    fn normal_f64(&self, t: usize) -> glam::DVec3 {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize].as_dvec3());
        (b - a).cross(c - a).normalize_or_zero()
    }
}
