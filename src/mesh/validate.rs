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
