//! Whole-mesh measures and edits: bounds, area, signed volume, volume centroid, rigid
//! transform with scale, and merging.

use glam::{DVec3, Vec3};

use super::TriMesh;
use crate::Pose;

impl TriMesh {
    /// Axis-aligned bounds `(min, max)` of the vertices, mesh frame, metres. An empty mesh gives
    /// `(Vec3::ZERO, Vec3::ZERO)`.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        if self.positions.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// Total surface area, m² (accumulated in f64).
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners_f64(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Signed enclosed volume, m³, f64: positive for a closed mesh wound counter-clockwise
    /// seen from outside. Computed about the bounds' centre so that a mesh far from its
    /// origin does not lose precision.
    pub fn signed_volume(&self) -> f64 {
        let origin = self.reference_point();
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners_f64(t).map(|p| p - origin);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Centroid of the enclosed volume (uniform density), mesh frame, metres.
    ///
    /// Meaningful for a closed mesh. If the mesh encloses no volume (|V| below 1e-18 m³, e.g.
    /// an open sheet) the area-weighted surface centroid is returned instead, and the bounds'
    /// centre for a mesh without area.
    pub fn volume_centroid(&self) -> Vec3 {
        let origin = self.reference_point();
        let mut volume = 0.0;
        let mut moment = DVec3::ZERO;
        let mut area = 0.0;
        let mut area_moment = DVec3::ZERO;
        for t in &self.triangles {
            let [a, b, c] = self.corners_f64(t).map(|p| p - origin);
            // Tetrahedron (origin, a, b, c): volume and centroid (a + b + c) / 4.
            let v = a.dot(b.cross(c)) / 6.0;
            volume += v;
            moment += v * (a + b + c) / 4.0;
            let s = 0.5 * (b - a).cross(c - a).length();
            area += s;
            area_moment += s * (a + b + c) / 3.0;
        }
        let offset = if volume.abs() > 1e-18 {
            moment / volume
        } else if area > 0.0 {
            area_moment / area
        } else {
            DVec3::ZERO
        };
        (origin + offset).as_vec3()
    }

    /// This mesh scaled component-wise by `scale` (first) and then moved by `pose`
    /// (`p' = pose * (scale ⊙ p)`). A scale with an odd number of negative components mirrors
    /// the mesh; the winding is then reversed so that outward stays outward.
    pub fn transformed(&self, pose: &Pose, scale: Vec3) -> TriMesh {
        let mirrored = scale.x * scale.y * scale.z < 0.0;
        TriMesh {
            name: self.name.clone(),
            positions: self
                .positions
                .iter()
                .map(|&p| pose.transform_point(p * scale))
                .collect(),
            triangles: self
                .triangles
                .iter()
                .map(|&[a, b, c]| if mirrored { [a, c, b] } else { [a, b, c] })
                .collect(),
        }
    }

    /// Appends `other`'s vertices and triangles (indices offset by the current vertex count).
    /// No welding: call [`TriMesh::weld`] if the pieces share vertices.
    pub fn merge(&mut self, other: &TriMesh) {
        let offset = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + offset)));
    }

    /// The three corners of a triangle in f64.
    fn corners_f64(&self, t: &[u32; 3]) -> [DVec3; 3] {
        t.map(|i| self.positions[i as usize].as_dvec3())
    }

    /// Centre of the bounds, f64: the origin of volume sums, for precision.
    fn reference_point(&self) -> DVec3 {
        let (lo, hi) = self.aabb();
        (lo.as_dvec3() + hi.as_dvec3()) * 0.5
    }
}
