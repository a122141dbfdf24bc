//! Angle-weighted pseudo-normals (Bærentzen & Aanæs 2005): the normals whose sign test decides
//! inside/outside for a closest point on a face, an edge or a vertex.

use std::collections::HashMap;

use glam::Vec3;

use super::{PseudoNormals, TriMesh};

/// Below this squared length the sum of an edge's face normals is noise (faces folded back onto
/// each other, dihedral angle within ~0.1° of 360°): use the face normal instead.
const EDGE_SUM_MIN_SQ: f32 = 1e-6;

impl TriMesh {
    /// Unit face normals, edge pseudo-normals (normalised sum of the unit normals of the faces
    /// sharing the edge; on an open edge the one face's normal) and angle-weighted vertex
    /// pseudo-normals. Expects a welded mesh: edges are matched by vertex index.
    ///
    /// Zero-area triangles (see [`TriMesh::validate`]) get a zero face normal and contribute
    /// nothing (zero normal, zero angle). Where the contributions cancel or are all zero (a
    /// knife edge, a vertex only on degenerate triangles) the feature falls back to its own
    /// triangle's face normal (edge) or zero (vertex), never NaN.
    pub fn pseudo_normals(&self) -> PseudoNormals {
        let face: Vec<Vec3> = (0..self.triangles.len())
            .map(|t| {
                if self.is_zero_area(t) {
                    return Vec3::ZERO;
                }
                let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize]);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();

        let mut vertex_sum = vec![Vec3::ZERO; self.positions.len()];
        let mut edge_sum: HashMap<(u32, u32), Vec3> = HashMap::new();
        for (t, tri) in self.triangles.iter().enumerate() {
            let n = face[t];
            if n == Vec3::ZERO {
                continue;
            }
            for k in 0..3 {
                let (i, j, l) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                let p = self.positions[i as usize];
                let (u, w) = (
                    self.positions[j as usize] - p,
                    self.positions[l as usize] - p,
                );
                // atan2 stays accurate for the small and near-straight angles where acos is not.
                let angle = u.cross(w).length().atan2(u.dot(w));
                if angle.is_finite() {
                    vertex_sum[i as usize] += angle * n;
                }
                *edge_sum.entry((i.min(j), i.max(j))).or_default() += n;
            }
        }

        let edge = self
            .triangles
            .iter()
            .enumerate()
            .map(|(t, tri)| {
                std::array::from_fn(|k| {
                    let (i, j) = (tri[k], tri[(k + 1) % 3]);
                    let sum = edge_sum
                        .get(&(i.min(j), i.max(j)))
                        .copied()
                        .unwrap_or(Vec3::ZERO);
                    if sum.length_squared() > EDGE_SUM_MIN_SQ {
                        sum.normalize()
                    } else {
                        face[t]
                    }
                })
            })
            .collect();
        let vertex = vertex_sum
            .into_iter()
            .map(Vec3::normalize_or_zero)
            .collect();
        PseudoNormals { face, edge, vertex }
    }
}
