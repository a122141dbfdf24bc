//! Analytic solids: both distance paths (the BVH field and parry) against exact signed
//! distances. A faceted sphere or cylinder is not the smooth solid: with `K_in ⊂ M ⊂ K_out`
//! (the solid of the inscribed radius inside the mesh inside the solid of the full radius),
//! `sd_out(p) <= sd_M(p) <= sd_in(p)` for every point, so the discretisation error is
//! bounded by `r − r_in` (the chord sag) and asserted as that band, nothing looser.

use glam::Vec3;
use inhand::mesh::TriMesh;
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::parry_ref::ParryWeigher;
use rand::Rng;

use super::{object, random_direction, random_in_box, rng, scene_with_sets};

/// f32 rounding of the queries on objects ~0.1 m across.
const ROUNDING: f32 = 2e-6;

/// Test points: uniform in a box padded around the object, plus points within 3 mm of the
/// surface (from `near`), plus deep ones (from `deep`).
fn points(
    seed: u64,
    lo: Vec3,
    hi: Vec3,
    near: impl Fn(&mut rand::rngs::StdRng) -> Vec3,
) -> Vec<Vec3> {
    let mut r = rng(seed);
    let pad = Vec3::splat(0.03);
    let mut out: Vec<Vec3> = (0..3000)
        .map(|_| random_in_box(&mut r, lo - pad, hi + pad))
        .collect();
    out.extend((0..3000).map(|_| near(&mut r)));
    out
}

/// Checks every point against `[sd_out, sd_in]` on both paths and the two paths against each
/// other; returns the largest band actually used (for the message).
fn check(
    object: &ObjectModel,
    pts: &[Vec3],
    sd_out: impl Fn(Vec3) -> f32,
    sd_in: impl Fn(Vec3) -> f32,
) {
    let scene = scene_with_sets(object, vec![vec![Vec3::ZERO]], ModelParams::default());
    let parry = ParryWeigher::new(scene.clone(), object).unwrap();
    let (mut inside, mut outside) = (0, 0);
    for &p in pts {
        let (lo, hi) = (sd_out(p), sd_in(p));
        let fast = scene.field.signed_distance(p);
        let reference = parry.signed_distance(p);
        for (path, sd) in [("field", fast), ("parry", reference)] {
            assert!(
                sd >= lo - ROUNDING && sd <= hi + ROUNDING,
                "{}: {path} sd({p}) = {sd}, analytic band [{lo}, {hi}]",
                object.name
            );
        }
        assert!(
            (fast - reference).abs() <= ROUNDING,
            "{p}: field {fast} vs parry {reference}"
        );
        if hi < -ROUNDING {
            inside += 1;
        } else if lo > ROUNDING {
            outside += 1;
        }
    }
    // The point sets really cover both sides.
    assert!(
        inside > 500 && outside > 500,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn sphere_within_chord_sag() {
    let r = 0.05;
    let obj = object(TriMesh::sphere(r, 4));
    // Inscribed radius: the nearest face plane to the centre.
    let r_in = obj
        .mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| obj.mesh.positions[v as usize]);
            (b - a).cross(c - a).normalize().dot(a).abs()
        })
        .fold(f32::INFINITY, f32::min);
    let sag = r - r_in;
    // 20·4⁴ faces, edges ~4° of arc: sag r(1 − cos θ) ~ 5e-5 m.
    assert!(sag > 0.0 && sag < 1e-4, "sag {sag}");
    let pts = points(1, Vec3::splat(-r), Vec3::splat(r), |g| {
        let d = random_direction(g);
        if g.random::<bool>() {
            d * (r + g.random_range(-0.003..0.003))
        } else {
            d * g.random_range(0.0..r)
        }
    });
    check(&obj, &pts, |p| p.length() - r, |p| p.length() - r_in);
    println!("sphere r {r}: chord sag {sag:.3e} m");
}

fn box_sd(p: Vec3, h: Vec3) -> f32 {
    let q = p.abs() - h;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

#[test]
fn box_is_exact() {
    let h = Vec3::new(0.04, 0.03, 0.02);
    let obj = object(TriMesh::cuboid(h));
    let pts = points(2, -h, h, |g| {
        // Near faces, edges and corners: snap some coordinates to the surface, offset ±3 mm.
        let mut p = random_in_box(g, -h, h);
        for axis in 0..3 {
            if g.random::<f32>() < 0.5 {
                let s = if g.random::<bool>() { 1.0 } else { -1.0 };
                p[axis] = s * (h[axis] + g.random_range(-0.003..0.003));
            }
        }
        p
    });
    check(&obj, &pts, |p| box_sd(p, h), |p| box_sd(p, h));
}

fn cylinder_sd(p: Vec3, r: f32, half_length: f32) -> f32 {
    let d = glam::Vec2::new(p.truncate().length() - r, p.z.abs() - half_length);
    d.max(glam::Vec2::ZERO).length() + d.max_element().min(0.0)
}

#[test]
fn cylinder_within_polygon_sag() {
    let (r, length, segments) = (0.03, 0.08, 48);
    let obj = object(TriMesh::cylinder(r, length, segments));
    let r_in = r * (std::f32::consts::PI / segments as f32).cos();
    let half = 0.5 * length;
    let ext = Vec3::new(r, r, half);
    let pts = points(3, -ext, ext, |g| {
        let phi = g.random_range(0.0..std::f32::consts::TAU);
        let rho = r + g.random_range(-0.003..0.003);
        let z = if g.random::<f32>() < 0.3 {
            (if g.random::<bool>() { half } else { -half }) + g.random_range(-0.003..0.003)
        } else {
            g.random_range(-half..half)
        };
        Vec3::new(rho * phi.cos(), rho * phi.sin(), z)
    });
    check(
        &obj,
        &pts,
        |p| cylinder_sd(p, r, half),
        |p| cylinder_sd(p, r_in, half),
    );
    println!("cylinder r {r}, {segments} sides: sag {:.3e} m", r - r_in);
}

#[test]
fn bounded_search_and_grid_bounds() {
    let h = Vec3::new(0.04, 0.03, 0.02);
    let obj = object(TriMesh::cuboid(h));
    let field = inhand::distance::DistanceField::build(&obj, 0.012).unwrap();
    let mut g = rng(4);
    let (mut found, mut missed) = (0, 0);
    for _ in 0..5000 {
        // Points well beyond the grid box too (the grid pads by d_max + 2 cells).
        let p = random_in_box(&mut g, -h - 0.1, h + 0.1);
        let exact = box_sd(p, h);
        // Around the true distance, so about half the searches find it.
        let radius = exact.abs() * g.random_range(0.5..1.5f32);
        match field.closest(p, radius) {
            Some((sd, tri)) => {
                assert!(
                    exact.abs() < radius + ROUNDING,
                    "{p}: found {sd} beyond radius {radius}"
                );
                assert!((sd - exact).abs() <= ROUNDING, "{p}: {sd} vs {exact}");
                assert!((tri as usize) < field.triangles.len());
                found += 1;
            }
            None => {
                assert!(
                    exact.abs() >= radius - ROUNDING,
                    "{p}: missed {exact} within {radius}"
                );
                missed += 1;
            }
        }
        let (lo, hi) = field.bounds(p);
        assert!(
            lo <= exact + ROUNDING && exact <= hi + ROUNDING,
            "{p}: {exact} not in [{lo}, {hi}]"
        );
        // Inside the grid the bounds are tight: within a cell diagonal.
        if hi.is_finite() {
            assert!(
                hi - lo <= 3f32.sqrt() * field.grid.cell + 3e-6,
                "[{lo}, {hi}]"
            );
        }
    }
    assert!(
        found > 500 && missed > 500,
        "{found} found, {missed} missed"
    );
}
