//! GPU tests: pair distances on sphere, box and cylinder meshes against their exact signed
//! distance, with each mesh's own discretisation error bounded and stated, including probes
//! buried deeper than d_max and probes wholly inside the object.
//!
//! Bounds used: a mesh M with inner solid A ⊂ M ⊂ outer solid B has sd_B <= sd_M <= sd_A
//! everywhere (a larger set has a smaller signed distance), so |sd_M − sd_B| <= the largest
//! gap between sd_A and sd_B:
//! - icosphere inscribed in radius R: A = ball of the nearest face distance r_min, gap R − r_min;
//! - box: the mesh is exact, gap 0;
//! - cylinder as an n-gon prism inscribed in radius R: A = cylinder of radius R cos(π/n),
//!   gap R (1 − cos(π/n)).
//!
//! On top of the gap we allow F32_SLACK for f32 transforms and distances.

use std::sync::Arc;

use glam::{Quat, Vec2, Vec3};
use inhand::distance::DistanceField;
use inhand::mesh::TriMesh;
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::pose::Pose;
use inhand::weigh::gpu::GpuWeigher;
use inhand::weigh::{PairDistance, SampleSet, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::common::gpu;

/// f32 rounding of the transforms and the distance itself, metres.
const F32_SLACK: f32 = 2e-6;

/// A 2 cm cube of 3 × 3 × 3 samples and a single point, both on link 0 at its origin.
fn probe_sets() -> Vec<SampleSet> {
    let mut cube = Vec::new();
    for i in -1..=1 {
        for j in -1..=1 {
            for k in -1..=1 {
                cube.push(Vec3::new(i as f32, j as f32, k as f32) * 0.01);
            }
        }
    }
    vec![
        SampleSet::new("cube", SetKind::Link, 0, cube).unwrap(),
        SampleSet::new("point", SetKind::Link, 0, vec![Vec3::ZERO]).unwrap(),
    ]
}

/// Weighs random poses (plus the identity, which puts the probes at the object's centre)
/// on the GPU and checks every pair against `exact`, within `gap + F32_SLACK`.
fn check_solid(mesh: TriMesh, exact: impl Fn(Vec3) -> f32, gap: f32, seed: u64) {
    let Some(ctx) = gpu() else { return };
    let name = mesh.name.clone();
    let object = ObjectModel::from_mesh(mesh).unwrap();
    let params = ModelParams::default();
    let d_max = params.d_max;
    let field = DistanceField::build(&object, d_max).unwrap();
    let (lo, hi) = (field.aabb_min, field.aabb_max);
    let scene = Arc::new(WeighScene {
        field,
        sets: probe_sets(),
        params,
        link_count: 1,
    });
    let mut rng = StdRng::seed_from_u64(seed);
    let mut particles = vec![Pose::IDENTITY];
    for _ in 0..4000 {
        let rotation = Quat::from_euler(
            glam::EulerRot::XYZ,
            rng.random(),
            rng.random(),
            rng.random(),
        );
        let u = Vec3::new(rng.random(), rng.random(), rng.random());
        // The probe origin, in the object frame, lands anywhere in the box padded by 3 cm.
        let target = lo - Vec3::splat(0.03) + u * (hi - lo + Vec3::splat(0.06));
        particles.push(Pose::new(rotation, -(rotation * target)));
    }
    let links = [Pose::IDENTITY];
    let input = WeighInput {
        particles: &particles,
        link_poses_world: &links,
        active_sensors: &[],
        set_sigmas: &[],
    };
    let mut out = WeighOutput::default();
    let mut weigher = GpuWeigher::new(&ctx.device, &ctx.queue, scene.clone()).unwrap();
    weigher.weigh(&input, true, &mut out).unwrap();
    let tolerance = gap + F32_SLACK;
    let (mut worst, mut deep, mut inside, mut far) = (0.0f32, 0, 0, 0);
    for (i, particle) in particles.iter().enumerate() {
        let to_object = particle.inverse();
        for (j, set) in scene.sets.iter().enumerate() {
            let sds: Vec<f32> = set
                .points
                .iter()
                .map(|&p| exact(to_object.transform_point(p)))
                .collect();
            let min = sds.iter().copied().fold(f32::INFINITY, f32::min);
            let expected = min.min(d_max);
            let got = out.pairs[i * 2 + j];
            let err = (got.distance - expected).abs();
            worst = worst.max(err);
            assert!(
                err <= tolerance,
                "{name}: particle {i} set {}: gpu {} vs exact {expected} (|Δ| {err:.2e} > {tolerance:.2e})",
                set.name,
                got.distance
            );
            if min < -d_max - tolerance {
                deep += 1;
            }
            if sds.iter().all(|&d| d < -tolerance) {
                inside += 1;
                // Wholly inside: the most negative sample is the one reported.
                let k = got.sample_index as usize;
                assert!(k < sds.len(), "{name}: buried pair without a sample index");
                assert!(
                    (sds[k] - min).abs() <= 2.0 * tolerance,
                    "{name}: sample {k} is not the deepest"
                );
            }
            if min > d_max + tolerance {
                far += 1;
                assert_eq!(
                    got,
                    PairDistance {
                        distance: d_max,
                        sample_index: PairDistance::NO_SAMPLE
                    }
                );
            }
        }
    }
    // The identity pose buries both probes at the centre, deeper than d_max.
    assert!(out.pairs[0].distance < -d_max && out.pairs[1].distance < -d_max);
    eprintln!(
        "{name}: worst |gpu - exact| {worst:.2e} m (bound {tolerance:.2e} = gap {gap:.2e} + {F32_SLACK:.0e}); \
         {deep} pairs deeper than d_max, {inside} wholly inside, {far} beyond d_max"
    );
    assert!(
        deep > 100 && inside > 100 && far > 100,
        "{deep} deep, {inside} inside, {far} far"
    );
}

#[test]
fn sphere_matches_exact_distance() {
    let radius = 0.05;
    let mesh = TriMesh::sphere(radius, 4);
    // Nearest face plane to the centre: the inscribed ball.
    let r_min = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            (b - a).cross(c - a).normalize().dot(a).abs()
        })
        .fold(f32::INFINITY, f32::min);
    check_solid(mesh, |p| p.length() - radius, radius - r_min, 21);
}

#[test]
fn box_matches_exact_distance() {
    let half = Vec3::new(0.04, 0.025, 0.06);
    let exact = move |p: Vec3| {
        let q = p.abs() - half;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    };
    check_solid(TriMesh::cuboid(half), exact, 0.0, 22);
}

#[test]
fn cylinder_matches_exact_distance() {
    let (radius, length, segments) = (0.03f32, 0.1f32, 64u32);
    let exact = move |p: Vec3| {
        let d = Vec2::new(
            Vec2::new(p.x, p.y).length() - radius,
            p.z.abs() - 0.5 * length,
        );
        d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
    };
    let gap = radius * (1.0 - (std::f32::consts::PI / segments as f32).cos());
    check_solid(TriMesh::cylinder(radius, length, segments), exact, gap, 23);
}
