// Closest point on a triangle and the feature it lies on (Ericson, Real-Time Collision
// Detection 5.1.5), with the feature's pseudo-normal for the sign. CPU port:
// src/distance/triangle.rs.

const REGION_FACE: u32 = 0u;
const REGION_A: u32 = 1u;
const REGION_B: u32 = 2u;
const REGION_C: u32 = 3u;
const REGION_AB: u32 = 4u;
const REGION_BC: u32 = 5u;
const REGION_CA: u32 = 6u;

struct ClosestOnTriangle {
    point: vec3<f32>,
    region: u32,
}

// Ericson's region tests in his order, written as one if/else chain with a single exit.
fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> ClosestOnTriangle {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    let vc = d1 * d4 - d3 * d2;
    let vb = d5 * d2 - d1 * d6;
    let va = d3 * d6 - d5 * d4;
    var out: ClosestOnTriangle;
    if (d1 <= 0.0 && d2 <= 0.0) {
        out = ClosestOnTriangle(a, REGION_A);
    } else if (d3 >= 0.0 && d4 <= d3) {
        out = ClosestOnTriangle(b, REGION_B);
    } else if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        out = ClosestOnTriangle(a + (d1 / (d1 - d3)) * ab, REGION_AB);
    } else if (d6 >= 0.0 && d5 <= d6) {
        out = ClosestOnTriangle(c, REGION_C);
    } else if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        out = ClosestOnTriangle(a + (d2 / (d2 - d6)) * ac, REGION_CA);
    } else if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        out = ClosestOnTriangle(b + w * (c - b), REGION_BC);
    } else {
        let denom = 1.0 / (va + vb + vc);
        out = ClosestOnTriangle(a + ab * (vb * denom) + ac * (vc * denom), REGION_FACE);
    }
    return out;
}

// The pseudo-normal of a triangle's feature.
fn region_normal(t: TriangleRecord, region: u32) -> vec3<f32> {
    switch region {
        case 1u: { return t.normal_a.xyz; }
        case 2u: { return t.normal_b.xyz; }
        case 3u: { return t.normal_c.xyz; }
        case 4u: { return t.normal_ab.xyz; }
        case 5u: { return t.normal_bc.xyz; }
        case 6u: { return t.normal_ca.xyz; }
        default: { return t.normal_face.xyz; }
    }
}
