//! Surface sampling guarantees, primitives against analytic volumes, transforms and merging.

use std::path::Path;

use glam::{Quat, Vec3};
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::Pose;

use super::ALLEGRO_VISUAL;

/// An independent dense reference of the surface: a barycentric grid on every triangle with
/// sub-edges no longer than `step`, so every surface point is within `step` of a node.
fn dense_reference(mesh: &TriMesh, step: f32) -> Vec<Vec3> {
    let mut points = Vec::new();
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let n = (longest / step).ceil().max(1.0) as usize;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                points.push(a + u * (b - a) + v * (c - a));
            }
        }
    }
    points
}

/// Largest distance from a point of `reference` to its nearest sample (brute force).
fn max_gap(reference: &[Vec3], samples: &[Vec3]) -> f32 {
    reference
        .iter()
        .map(|r| {
            samples
                .iter()
                .map(|s| s.distance_squared(*r))
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
        .sqrt()
}

/// Smallest distance between two samples (brute force).
fn min_separation(samples: &[Vec3]) -> f32 {
    let mut best = f32::INFINITY;
    for (i, a) in samples.iter().enumerate() {
        for b in &samples[i + 1..] {
            best = best.min(a.distance(*b));
        }
    }
    best
}

/// Whether `p` lies on some triangle of `mesh` (within `tolerance` metres of its plane and
/// inside its edges).
fn on_surface(mesh: &TriMesh, p: Vec3, tolerance: f32) -> bool {
    mesh.triangles.iter().any(|tri| {
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        if n.length() == 0.0 || n.normalize().dot(p - a).abs() > tolerance {
            return false;
        }
        [(a, b), (b, c), (c, a)].iter().all(|&(x, y)| {
            (y - x).cross(p - x).dot(n) >= -tolerance * n.length() * (y - x).length()
        })
    })
}

#[test]
fn sampling_is_deterministic_spaced_and_covering() {
    let tip = TriMesh::load(
        Path::new(&format!("{ALLEGRO_VISUAL}/link_tip.obj")),
        Vec3::ONE,
    )
    .unwrap()
    .weld(DEFAULT_WELD_TOLERANCE);
    let cuboid = TriMesh::cuboid(Vec3::new(0.03, 0.01, 0.02));
    // A long sliver beside a box: random points almost never land on it, its corners are
    // 10 cm apart, so only the fill grid can cover it.
    let mut sliver = TriMesh::cuboid(Vec3::splat(0.01));
    sliver.positions.extend([
        Vec3::new(0.2, 0.0, 0.0),
        Vec3::new(0.3, 0.0, 0.0),
        Vec3::new(0.25, 1e-5, 0.0),
    ]);
    sliver.triangles.push([8, 9, 10]);
    for (mesh, spacing) in [
        (&tip, 0.005),
        (&cuboid, 0.004),
        (&tip, 0.003),
        (&sliver, 0.005),
    ] {
        let samples = mesh.sample_surface(spacing, 7);
        assert_eq!(samples, mesh.sample_surface(spacing, 7), "same seed");
        assert_ne!(samples, mesh.sample_surface(spacing, 8), "different seed");
        assert!(min_separation(&samples) >= 0.875 * spacing * (1.0 - 1e-5));
        // The guarantee holds at every point of a dense grid on the surface.
        let gap = max_gap(&dense_reference(mesh, spacing / 8.0), &samples);
        assert!(
            gap <= spacing * (1.0 + 1e-5),
            "gap {gap} > spacing {spacing}"
        );
        assert!(samples.iter().all(|&s| on_surface(mesh, s, 1e-6)));
    }
    // A fingertip at 5 mm needs tens of samples, not thousands.
    let count = tip.sample_surface(0.005, 1).len();
    assert!((20..=150).contains(&count), "{count}");
    // Invalid spacings are refused, not looped on.
    for spacing in [0.0, -1.0, f32::NAN, 1e-7] {
        assert!(tip.try_sample_surface(spacing, 1).is_err(), "{spacing}");
        assert!(tip.sample_surface(spacing, 1).is_empty());
    }
}

#[test]
fn primitives_are_solid_with_analytic_volume() {
    use std::f64::consts::PI;
    let (r, l) = (0.02f64, 0.05f64);
    let cases: Vec<(TriMesh, f64, f64)> = vec![
        // (mesh, analytic volume, relative tolerance: the polygonal approximation's deficit)
        (
            TriMesh::cuboid(Vec3::new(0.01, 0.02, 0.03)),
            0.02 * 0.04 * 0.06,
            1e-6,
        ),
        (
            TriMesh::cylinder(r as f32, l as f32, 64),
            PI * r * r * l,
            2e-3,
        ),
        (
            TriMesh::sphere(r as f32, 4),
            4.0 / 3.0 * PI * r.powi(3),
            3e-3,
        ),
        (
            TriMesh::capsule(r as f32, l as f32, 64),
            PI * r * r * l + 4.0 / 3.0 * PI * r.powi(3),
            5e-3,
        ),
        (
            TriMesh::capsule(r as f32, 0.0, 64),
            4.0 / 3.0 * PI * r.powi(3),
            5e-3,
        ),
    ];
    for (mesh, analytic, tolerance) in cases {
        let report = mesh.validate();
        assert!(report.is_solid(), "{}: {report:?}", mesh.name);
        assert_eq!(report.zero_area_triangles, 0, "{}", mesh.name);
        let relative = (report.signed_volume - analytic) / analytic;
        assert!(
            relative <= 1e-6 && relative > -tolerance,
            "{}: {relative}",
            mesh.name
        );
        assert!(mesh.volume_centroid().length() < 1e-6, "{}", mesh.name);
    }
    // The prism's volume is exactly the inscribed polygon's.
    let prism = TriMesh::cylinder(r as f32, l as f32, 6)
        .validate()
        .signed_volume;
    assert!((prism / (1.5 * 3f64.sqrt() * r * r * l) - 1.0).abs() < 1e-5);
    let (lo, hi) = TriMesh::capsule(0.01, 0.04, 16).aabb();
    assert!(
        lo.distance(Vec3::new(-0.01, -0.01, -0.03)) < 1e-6 && hi.z == 0.03,
        "{lo} {hi}"
    );
}

#[test]
fn transformed_and_merged_meshes() {
    let cube = TriMesh::cuboid(Vec3::splat(0.01));
    let pose = Pose::new(Quat::from_rotation_z(0.7), Vec3::new(0.1, 0.2, 0.3));
    let moved = cube.transformed(&pose, Vec3::new(2.0, 1.0, 1.0));
    assert!(moved.volume_centroid().distance(Vec3::new(0.1, 0.2, 0.3)) < 1e-6);
    assert!((moved.validate().signed_volume / 16e-6 - 1.0).abs() < 1e-5);
    // Scale applies before the rotation: the long axis is x rotated by 0.7 rad.
    let far = moved
        .positions
        .iter()
        .map(|p| (*p - pose.translation).length())
        .fold(0.0, f32::max);
    assert!((far - Vec3::new(0.02, 0.01, 0.01).length()).abs() < 1e-6);
    let mirrored = cube.transformed(&Pose::default(), Vec3::new(-1.0, 1.0, 1.0));
    assert!(mirrored.validate().is_solid());

    let mut both = cube.clone();
    both.merge(&cube.transformed(&Pose::from_translation(Vec3::X), Vec3::ONE));
    let report = both.validate();
    assert!(report.is_solid());
    assert_eq!((report.vertices, report.triangles), (16, 24));
    assert!((report.signed_volume / 16e-6 - 1.0).abs() < 1e-5);
    assert!(both.volume_centroid().distance(Vec3::new(0.5, 0.0, 0.0)) < 1e-6);
}
