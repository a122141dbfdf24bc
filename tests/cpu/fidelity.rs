//! Tests of the physics truth's fidelity figures (`src/sim/physics/fidelity.rs`, issue 22):
//! link samples placed a known depth inside the object mesh, an object corner pushed a known
//! depth into a link, a non-solid link measured through its hull, pads that fire far from
//! the mesh or touch it silently, and the figures of a short physics run in `simulate
//! --json`, rechecked from its `--trajectory` file's true joints.

use crate::cpu::common::inhand_json;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{Quat, Vec3};
use inhand::hand::{HandModel, HandOptions};
use inhand::mesh::TriMesh;
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::sim::physics::fidelity::{
    Fidelity, FidelityMeter, FidelityStep, LinkSolid, FALSE_FIRE_DISTANCE, TOUCH_DISTANCE,
};
use inhand::sim::truth::TruthProbe;
use inhand::weigh::WeighScene;
use inhand::Pose;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The bundled hand (its own four fingertip pads) with every joint at 0, palm at the origin.
struct OpenHand {
    hand: HandModel,
    links: Vec<Pose>,
}

fn open_hand() -> &'static OpenHand {
    static HAND: OnceLock<OpenHand> = OnceLock::new();
    HAND.get_or_init(|| {
        let hand = HandModel::load_urdf(
            &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .unwrap();
        let q = vec![0.0; hand.actuated_joints().len()];
        let links = hand.link_poses_world(&Pose::IDENTITY, &q).unwrap();
        OpenHand { hand, links }
    })
}

/// A slab 60 x 60 x 20 cm whose top face is the plane z = `top` (world), centred under
/// `(x, y)`: a point of the hand below `top` is inside at depth `top − z` (the side faces
/// are farther than any part of the hand).
fn slab_under(x: f32, y: f32, top: f32) -> (ObjectModel, Pose) {
    let half = Vec3::new(0.3, 0.3, 0.1);
    let object = ObjectModel::from_mesh(TriMesh::cuboid(half)).unwrap();
    (
        object,
        Pose::from_translation(Vec3::new(x, y, top - half.z)),
    )
}

/// Feeds the meter one step of the open hand against `object_world`.
fn step(
    meter: &mut FidelityMeter,
    probe: &mut TruthProbe,
    object_world: &Pose,
    tactile: &[(String, bool)],
    in_contact: bool,
) {
    let h = open_hand();
    let pairs = probe.pairs(object_world, &h.links).unwrap().to_vec();
    meter
        .step(&FidelityStep {
            object_world,
            link_poses_world: &h.links,
            pairs: &pairs,
            tactile,
            in_contact,
        })
        .unwrap();
}

/// Every pad of the open hand silent, or every one firing.
fn pads(on: bool) -> Vec<(String, bool)> {
    let h = open_hand();
    h.hand
        .sensors
        .iter()
        .map(|s| (s.name.clone(), on))
        .collect()
}

/// The world points of every link sample of `scene`, lowest first.
fn link_samples_world(scene: &WeighScene) -> Vec<Vec3> {
    let h = open_hand();
    let mut points: Vec<Vec3> = scene
        .link_sets()
        .iter()
        .flat_map(|set| {
            let pose = h.links[set.link];
            set.points.iter().map(move |&p| pose.transform_point(p))
        })
        .collect();
    points.sort_by(|a, b| a.z.total_cmp(&b.z));
    points
}

fn meter_for(object: &ObjectModel) -> (FidelityMeter, TruthProbe) {
    let h = open_hand();
    let scene = Arc::new(WeighScene::new(&h.hand, object, ModelParams::default()).unwrap());
    (
        FidelityMeter::new(&h.hand, object, &scene),
        TruthProbe::new(scene),
    )
}

#[test]
fn link_samples_a_known_depth_inside_the_object_give_that_depth_and_p99_counts_contact_steps() {
    let h = open_hand();
    let (object, _) = slab_under(0.0, 0.0, 0.0);
    let scene = WeighScene::new(&h.hand, &object, ModelParams::default()).unwrap();
    let lowest = link_samples_world(&scene)[0];
    let (mut meter, mut probe) = meter_for(&object);
    // 3 mm deep in a step with contact, 5 mm in one without, then far away.
    let (_, three) = slab_under(lowest.x, lowest.y, lowest.z + 0.003);
    let (_, five) = slab_under(lowest.x, lowest.y, lowest.z + 0.005);
    let far = Pose::from_translation(Vec3::new(0.0, 0.0, -1.0));
    step(&mut meter, &mut probe, &three, &pads(false), true);
    let after_one = meter.finish();
    assert!(
        (after_one.max_mesh_penetration_mm - 3.0).abs() < 0.01,
        "{after_one:?}"
    );
    assert!(
        (after_one.p99_mesh_penetration_mm - 3.0).abs() < 0.01,
        "{after_one:?}"
    );
    step(&mut meter, &mut probe, &five, &pads(false), false);
    step(&mut meter, &mut probe, &far, &pads(false), true);
    let f = meter.finish();
    assert!((f.max_mesh_penetration_mm - 5.0).abs() < 0.01, "{f:?}");
    // Over the two contact steps (3 mm, 0): the nearest-rank 99th percentile is 3 mm; the
    // 5 mm step had no contact.
    assert!((f.p99_mesh_penetration_mm - 3.0).abs() < 0.01, "{f:?}");
    // The slab's corners are 30 cm away: no object vertex in a link.
    assert_eq!(f.max_object_in_link_mm, 0.0);
    assert_eq!(f.links_measured_by_hull, 0);
}

/// The cube of edge `edge` turned corner-down, its lowest corner at `corner` (world).
fn corner_down_cube(edge: f32, corner: Vec3) -> (ObjectModel, Pose) {
    let object = ObjectModel::from_mesh(TriMesh::cuboid(Vec3::splat(0.5 * edge))).unwrap();
    let turn = Quat::from_rotation_arc(Vec3::ONE.normalize(), -Vec3::Z);
    let lowest = turn * Vec3::splat(0.5 * edge);
    (object, Pose::new(turn, corner - lowest))
}

#[test]
fn an_object_corner_pushed_into_the_palm_gives_its_depth() {
    let h = open_hand();
    let palm = h.hand.links.iter().position(|l| l.name == "palm").unwrap();
    let mesh = &h.hand.links[palm].geometry.as_ref().unwrap().mesh;
    // The palm is a rounded box: its top face is flat at the highest vertex, around its centre.
    let top = mesh.positions.iter().map(|p| p.z).fold(f32::MIN, f32::max);
    let top_world = h.links[palm].transform_point(Vec3::new(0.0, 0.0, top));
    for depth in [0.002f32, 0.0005] {
        let (cube, pose) = corner_down_cube(0.02, top_world - Vec3::Z * depth);
        let (mut meter, mut probe) = meter_for(&cube);
        step(&mut meter, &mut probe, &pose, &pads(false), true);
        let f = meter.finish();
        assert!(
            (f.max_object_in_link_mm - depth * 1e3).abs() < 0.01,
            "depth {depth}: {f:?}"
        );
    }
    // Lifted 1 mm clear of the palm: nothing inside.
    let (cube, pose) = corner_down_cube(0.02, top_world + Vec3::Z * 0.001);
    let (mut meter, mut probe) = meter_for(&cube);
    step(&mut meter, &mut probe, &pose, &pads(false), true);
    assert_eq!(meter.finish().max_object_in_link_mm, 0.0);
}

#[test]
fn a_link_mesh_that_is_no_solid_is_measured_through_its_convex_hull() {
    let half = Vec3::new(0.02, 0.01, 0.005);
    let closed = TriMesh::cuboid(half);
    let mut open = closed.clone();
    open.triangles.pop();
    let solid = LinkSolid::new(&closed).unwrap();
    let hull = LinkSolid::new(&open).unwrap();
    assert!(!solid.hull);
    assert!(hull.hull);
    let p = Vec3::new(0.001, 0.0, half.z - 0.0015);
    for s in [&solid, &hull] {
        assert!(
            (s.depth(p, 0.0) - 0.0015).abs() < 1e-6,
            "{}",
            s.depth(p, 0.0)
        );
        assert_eq!(s.depth(Vec3::new(0.0, 0.0, half.z + 0.001), 0.0), 0.0);
    }
}

#[test]
fn pads_firing_far_from_the_mesh_and_touching_it_silently_are_counted() {
    let h = open_hand();
    let (object, _) = slab_under(0.0, 0.0, 0.0);
    let (mut meter, mut probe) = meter_for(&object);
    // Far away, the first pad fires: one false fire of one fire.
    let far = Pose::from_translation(Vec3::new(0.0, 0.0, -1.0));
    let mut one = pads(false);
    one[0].1 = true;
    step(&mut meter, &mut probe, &far, &one, false);
    let f = meter.finish();
    assert_eq!((f.tactile_fire_steps, f.tactile_touch_steps), (1, 0));
    assert_eq!(f.tactile_false_fire_fraction, 1.0);
    assert_eq!(f.tactile_missed_touch_fraction, 0.0);
    // The slab's top at the lowest pad point: the pads whose lowest point is within the
    // touch distance touch it (geometry, not the meter's distances, says which).
    let lowest: Vec<f32> = h
        .hand
        .sensors
        .iter()
        .map(|s| {
            let pose = h.links[s.link];
            s.points
                .iter()
                .map(|&p| pose.transform_point(p).z)
                .fold(f32::MAX, f32::min)
        })
        .collect();
    let plane = lowest.iter().copied().fold(f32::MAX, f32::min);
    let touching = lowest
        .iter()
        .filter(|&&z| z - plane <= 0.5 * TOUCH_DISTANCE)
        .count();
    let far_pads = lowest
        .iter()
        .filter(|&&z| z - plane > 2.0 * FALSE_FIRE_DISTANCE)
        .count();
    assert!(
        lowest.iter().all(|&z| {
            let d = z - plane;
            d <= 0.5 * TOUCH_DISTANCE
                || (d > 2.0 * TOUCH_DISTANCE && d <= 0.5 * FALSE_FIRE_DISTANCE)
                || d > 2.0 * FALSE_FIRE_DISTANCE
        }),
        "no pad near a threshold: {lowest:?}"
    );
    assert!(touching >= 1);
    let (_, touch) = slab_under(0.0, 0.0, plane);
    step(&mut meter, &mut probe, &touch, &pads(false), true);
    let f = meter.finish();
    assert_eq!(f.tactile_touch_steps, touching, "{f:?}");
    assert_eq!(f.tactile_missed_touch_fraction, 1.0, "{f:?}");
    // The same placement with every pad firing: the touching ones fire rightly, the far ones
    // falsely; no touch is missed there.
    step(&mut meter, &mut probe, &touch, &pads(true), true);
    let f: Fidelity = meter.finish();
    let pads_n = h.hand.sensors.len();
    assert_eq!(f.tactile_fire_steps, 1 + pads_n);
    assert_eq!(f.tactile_touch_steps, 2 * touching);
    assert!(
        (f.tactile_missed_touch_fraction - 0.5).abs() < 1e-6,
        "{f:?}"
    );
    let false_fires = 1 + far_pads;
    assert!(
        (f.tactile_false_fire_fraction - false_fires as f32 / (1 + pads_n) as f32).abs() < 1e-6,
        "{f:?}"
    );
}

/// The deepest link sample inside the object mesh of one trajectory line, recomputed from
/// the line's palm pose, true joints and true object pose, metres.
fn depth_of_line(
    hand: &HandModel,
    probe: &mut TruthProbe,
    scene: &WeighScene,
    line: &serde_json::Value,
) -> f32 {
    let pose = |v: &serde_json::Value| {
        let f = |a: &serde_json::Value, i: usize| a[i].as_f64().unwrap() as f32;
        Pose::new(
            Quat::from_xyzw(f(&v["q"], 0), f(&v["q"], 1), f(&v["q"], 2), f(&v["q"], 3)),
            Vec3::new(f(&v["p"], 0), f(&v["p"], 1), f(&v["p"], 2)),
        )
    };
    let q: Vec<f32> = line["q_true"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    assert_eq!(q.len(), hand.actuated_joints().len());
    let links = hand.link_poses_world(&pose(&line["palm"]), &q).unwrap();
    let pairs = probe.pairs(&pose(&line["truth"]), &links).unwrap();
    let link_sets = scene.link_sets().len();
    pairs[..link_sets]
        .iter()
        .map(|p| -p.distance)
        .fold(0.0, f32::max)
}

#[test]
fn a_physics_run_reports_the_fidelity_figures_and_its_trajectory_rechecks_them() {
    let dir = std::env::temp_dir().join(format!("inhand-fidelity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let physics = dir.join("physics.json");
    let trajectory = dir.join("trajectory.jsonl");
    // acquire with short phases (4.1 s): the fingers close on the bottle and lift it.
    let phases = serde_json::json!({ "phases": {
        "settle_s": 0.2, "approach_s": 1.0, "close_s": 1.0, "hold_s": 0.5, "lift_s": 0.8 } });
    std::fs::write(&physics, phases.to_string()).unwrap();
    let json = inhand_json([
        "simulate",
        "--scenario",
        "acquire",
        "--seconds",
        "4.1",
        "--particles",
        "10",
        "--runs",
        "2",
        "--json",
        "--physics-config",
        physics.to_str().unwrap(),
        "--trajectory",
        trajectory.to_str().unwrap(),
    ]);
    let p = &json["physics"];
    let runs = p["per_run"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let num = |v: &serde_json::Value, key: &str| {
        v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing in {v}"))
    };
    for run in runs {
        let t = &run["truth"];
        let (p99, max) = (
            num(t, "p99_mesh_penetration_mm"),
            num(t, "max_mesh_penetration_mm"),
        );
        assert!((0.0..=max).contains(&p99), "{t}");
        assert!(num(t, "max_object_in_link_mm") >= 0.0);
        for key in [
            "tactile_false_fire_fraction",
            "tactile_missed_touch_fraction",
        ] {
            assert!((0.0..=1.0).contains(&num(t, key)), "{t}");
        }
        // The grasp closed: pads fired and touched.
        assert!(num(t, "tactile_fire_steps") > 0.0, "{t}");
        assert!(num(t, "tactile_touch_steps") > 0.0, "{t}");
        assert_eq!(t["links_measured_by_hull"], 0);
        // The collider figures stay beside them.
        assert!(t["p99_hand_penetration_mm"].is_number());
    }
    let worst = |key: &str| {
        runs.iter()
            .map(|r| num(&r["truth"], key))
            .fold(0.0, f64::max)
    };
    for (report, run_key) in [
        ("max_p99_mesh_penetration_mm", "p99_mesh_penetration_mm"),
        ("max_mesh_penetration_mm", "max_mesh_penetration_mm"),
        ("max_object_in_link_mm", "max_object_in_link_mm"),
        (
            "max_tactile_false_fire_fraction",
            "tactile_false_fire_fraction",
        ),
        (
            "max_tactile_missed_touch_fraction",
            "tactile_missed_touch_fraction",
        ),
    ] {
        assert_eq!(num(p, report), worst(run_key), "{report}");
    }
    assert!(p["max_hand_penetration_mm"].is_number());
    // The first run's trajectory: the true joints place the links, and the deepest link
    // sample over its lines is run 0's max_mesh_penetration_mm.
    let hand = HandModel::load_urdf(
        &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let object = ObjectModel::load(&root().join("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let mut probe = TruthProbe::new(scene.clone());
    let text = std::fs::read_to_string(&trajectory).unwrap();
    let deepest = text
        .lines()
        .map(|l| depth_of_line(&hand, &mut probe, &scene, &serde_json::from_str(l).unwrap()))
        .fold(0.0, f32::max);
    let reported = num(&runs[0]["truth"], "max_mesh_penetration_mm") as f32;
    assert!(
        (deepest * 1e3 - reported).abs() < 1e-3,
        "{deepest} m from the file, {reported} mm reported"
    );
    std::fs::remove_dir_all(&dir).ok();
}
