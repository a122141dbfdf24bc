//! Closest point on a triangle and the Voronoi feature it lies on (Ericson, *Real-Time
//! Collision Detection*, 5.1.5, `ClosestPtPointTriangle`), and the signed distance that the
//! feature's pseudo-normal gives. This is the CPU port of `shaders/common/triangle.wgsl`
//! (same tests, same order, same branch conditions).

use glam::{Vec3, Vec3A, Vec4};

use super::layout::TriangleRecord;

/// The feature of a triangle that holds the closest point to a query point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// Vertex a.
    VertexA,
    /// Vertex b.
    VertexB,
    /// Vertex c.
    VertexC,
    /// The open edge ab.
    EdgeAb,
    /// The open edge bc.
    EdgeBc,
    /// The open edge ca.
    EdgeCa,
    /// The interior of the face.
    Face,
}

/// The closest point on triangle `(a, b, c)` to `p`, and its feature.
///
/// Ericson's region tests in his order: vertex a, vertex b, edge ab, vertex c, edge ca,
/// edge bc, face. Boundary cases go to the first region whose test passes.
#[inline]
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Feature) {
    let (q, feature) = closest_point_a(p.into(), a.into(), b.into(), c.into());
    (q.into(), feature)
}

/// [`closest_point_on_triangle`] on SIMD vectors: the same operations in the same order
/// lane by lane (glam's `dot` adds x, y, z in order in both), so the same bits.
#[inline(always)]
pub(crate) fn closest_point_a(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::VertexA);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::VertexB);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::EdgeAb);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::VertexC);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::EdgeCa);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::EdgeBc);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

/// Reads the `xyz` of a padded record field.
#[inline]
pub(crate) fn xyz(v: &[f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// Reads a padded record field (w = 0) as a SIMD vector in one load.
#[inline(always)]
pub(crate) fn load_a(v: &[f32; 4]) -> Vec3A {
    Vec3A::from_vec4(Vec4::from_array(*v))
}

impl TriangleRecord {
    /// The closest point on this triangle to `p` and its feature.
    #[inline]
    pub fn closest_point(&self, p: Vec3) -> (Vec3, Feature) {
        closest_point_on_triangle(p, xyz(&self.a), xyz(&self.b), xyz(&self.c))
    }

    /// The outward pseudo-normal of one of this triangle's features.
    #[inline]
    pub fn feature_normal(&self, feature: Feature) -> Vec3 {
        xyz(match feature {
            Feature::VertexA => &self.normal_a,
            Feature::VertexB => &self.normal_b,
            Feature::VertexC => &self.normal_c,
            Feature::EdgeAb => &self.normal_ab,
            Feature::EdgeBc => &self.normal_bc,
            Feature::EdgeCa => &self.normal_ca,
            Feature::Face => &self.normal_face,
        })
    }

    /// Signed distance from `p` to the surface if this triangle holds the closest point:
    /// `|p − q|`, negative when `p − q` points against the feature's pseudo-normal
    /// (a point on the surface counts as outside).
    #[inline]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        let (q, feature) = self.closest_point(p);
        sign_by_feature(self, p, q, feature)
    }
}

/// `|p − q|` with the sign of `dot(p − q, n_feature)` (>= 0: outside).
#[inline]
pub(crate) fn sign_by_feature(tri: &TriangleRecord, p: Vec3, q: Vec3, feature: Feature) -> f32 {
    sign_by_feature_a(tri, p.into(), q.into(), feature)
}

/// [`sign_by_feature`] on SIMD vectors (the same bits).
#[inline]
pub(crate) fn sign_by_feature_a(tri: &TriangleRecord, p: Vec3A, q: Vec3A, feature: Feature) -> f32 {
    let pq = p - q;
    let d = pq.length();
    if pq.dot(tri.feature_normal(feature).into()) >= 0.0 {
        d
    } else {
        -d
    }
}
