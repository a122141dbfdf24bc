//! The pair algorithm against brute force: every sample's exact signed distance (analytic
//! for a box, where the mesh is exact), minimum clamped at `d_max`. Covers samples deeper than
//! `d_max` (where a radius-bounded search alone would find nothing and lose the sign), a set
//! buried entirely inside, and culling (a culled pair really is beyond `d_max`).

use glam::{Quat, Vec3};
use inhand::distance::{pair_distance, pair_distance_counted, QueryStats};
use inhand::mesh::TriMesh;
use inhand::model::ModelParams;
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::PairDistance;
use inhand::Pose;

use super::{object, pose, random_in_box, random_rotation, rng, scene_with_sets};

const H: Vec3 = Vec3::new(0.04, 0.03, 0.02);

fn box_sd(p: Vec3) -> f32 {
    let q = p.abs() - H;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

/// Brute force: `min(d_max, min_k sd(T p_k))` and the first sample attaining it.
fn brute(t: &Pose, points: &[Vec3], d_max: f32) -> PairDistance {
    let mut best = PairDistance {
        distance: d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    for (k, &p) in points.iter().enumerate() {
        let sd = box_sd(t.transform_point(p));
        if sd < best.distance {
            best = PairDistance {
                distance: sd,
                sample_index: k as u32,
            };
        }
    }
    best
}

/// A finger-like sample set: the surface samples of a capsule, 10 mm radius, 30 mm long.
fn finger() -> Vec<Vec3> {
    TriMesh::capsule(0.01, 0.03, 16).sample_surface(0.004, 7)
}

#[test]
fn buried_set_gives_its_deepest_sample() {
    let obj = object(TriMesh::cuboid(H));
    let params = ModelParams::default();
    // A line of samples through the box centre, all inside, most deeper than d_max.
    let line: Vec<Vec3> = (0..13)
        .map(|i| Vec3::new(-0.03 + 0.005 * i as f32, 0.0, 0.0))
        .collect();
    let scene = scene_with_sets(&obj, vec![line.clone()], params);
    let parry = ParryWeigher::new(scene.clone(), &obj).unwrap();
    let set = &scene.sets[0];
    for t in [
        Pose::IDENTITY,
        pose(Quat::IDENTITY, Vec3::new(0.004, 0.003, -0.002)),
        pose(Quat::from_rotation_z(0.3), Vec3::new(0.0, 0.002, 0.0)),
    ] {
        let want = brute(&t, &line, params.d_max);
        assert!(
            want.distance < -params.d_max,
            "set not deep enough: {want:?}"
        );
        for (path, got) in [
            ("field", pair_distance(&scene.field, &t, set, params.d_max)),
            ("parry", parry.pair_distance(&t, set, params.d_max)),
        ] {
            assert!(
                (got.distance - want.distance).abs() < 2e-6,
                "{path}: {got:?} vs {want:?}"
            );
            let at = box_sd(t.transform_point(line[got.sample_index as usize]));
            assert!(
                (at - want.distance).abs() < 2e-6,
                "{path}: sample {} gives {at}",
                got.sample_index
            );
        }
    }
}

#[test]
fn random_pairs_match_brute_force_and_culling_is_exact() {
    let obj = object(TriMesh::cuboid(H));
    let params = ModelParams::default();
    let points = finger();
    assert!(points.len() > 20, "{} samples", points.len());
    let scene = scene_with_sets(&obj, vec![points.clone()], params);
    let parry = ParryWeigher::new(scene.clone(), &obj).unwrap();
    let set = &scene.sets[0];
    let mut g = rng(21);
    let (mut culled, mut clear, mut touching, mut deep) = (0, 0, 0, 0);
    for _ in 0..3000 {
        let t = pose(
            random_rotation(&mut g),
            random_in_box(&mut g, -H - 0.04, H + 0.04),
        );
        let want = brute(&t, &points, params.d_max);
        let mut stats = QueryStats::default();
        let fast = pair_distance_counted(&scene.field, &t, set, params.d_max, &mut stats);
        let reference = parry.pair_distance(&t, set, params.d_max);
        for (path, got) in [("field", fast), ("parry", reference)] {
            assert!(
                (got.distance - want.distance).abs() < 2e-6,
                "{path} {t:?}: {got:?} vs {want:?}"
            );
            assert_eq!(
                got.sample_index == PairDistance::NO_SAMPLE,
                want.sample_index == PairDistance::NO_SAMPLE,
                "{path}: {got:?} vs {want:?}"
            );
        }
        if stats.pairs_culled == 1 {
            culled += 1;
            // Exact culling: every sample is beyond d_max.
            assert_eq!(fast.sample_index, PairDistance::NO_SAMPLE);
            assert!(points
                .iter()
                .all(|&p| box_sd(t.transform_point(p)) >= params.d_max));
        } else if want.distance >= params.d_max {
            clear += 1;
        } else if want.distance > -params.d_max {
            touching += 1;
        } else {
            deep += 1;
        }
    }
    println!(
        "box pairs: {culled} culled, {clear} clear, {touching} near, {deep} deeper than d_max"
    );
    assert!(culled > 100 && clear > 100 && touching > 300 && deep > 100);
}

#[test]
fn sphere_pairs_match_unbounded_queries() {
    // On a curved 5120-triangle mesh, brute force is the unbounded query per sample.
    let obj = object(TriMesh::sphere(0.04, 4));
    let params = ModelParams::default();
    let points = finger();
    let scene = scene_with_sets(&obj, vec![points.clone()], params);
    let set = &scene.sets[0];
    let mut g = rng(22);
    for _ in 0..1000 {
        let t = pose(
            random_rotation(&mut g),
            random_in_box(&mut g, Vec3::splat(-0.07), Vec3::splat(0.07)),
        );
        let got = pair_distance(&scene.field, &t, set, params.d_max);
        let want = points
            .iter()
            .map(|&p| scene.field.signed_distance(t.transform_point(p)))
            .fold(params.d_max, f32::min);
        assert!(
            (got.distance - want).abs() <= 1e-7,
            "{t:?}: {got:?} vs {want}"
        );
        if got.sample_index != PairDistance::NO_SAMPLE {
            let at = scene
                .field
                .signed_distance(t.transform_point(points[got.sample_index as usize]));
            assert!((at - got.distance).abs() <= 1e-7, "{at} vs {got:?}");
        }
    }
}
