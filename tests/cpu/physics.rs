//! Tests of the physics truth (src/sim/physics): the object at rest on the table, the stable
//! hull support, the hand's contacts fresh while the table's recycle, a closed power grasp
//! lifting the bundled bottle, determinism and the record cache, refused settings, truth
//! sharing, and a tracked run on its own truth. Simulated durations are short (CI's budget).

use crate::cpu::common::inhand_json;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{Quat, Vec3};
use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::sim::physics::cache::record_key;
use inhand::sim::physics::hull::StableHull;
use inhand::sim::physics::plan::Plan;
use inhand::sim::physics::record::{simulate, PhysicsRecord};
use inhand::sim::physics::world::SimWorld;
use inhand::sim::physics::{
    physics_trajectory, vision_guess, Phases, PhysicsConfig, PhysicsScene, TruthCache,
};
use inhand::sim::run::{run_once, run_tracker_config, SimBackend, SimSetup};
use inhand::sim::{Scenario, SimConfig, TactileMode};
use inhand::weigh::WeighScene;
use inhand::Pose;
use parry3d::shape::{ConvexPolyhedron, PolygonalFeature, PolygonalFeatureMap};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The bundled hand (skin sensors) and bottle, their weighing scene and the physics scene of
/// `acquire`, built once for every test of this file.
struct Bundled {
    hand: HandModel,
    object: ObjectModel,
    scene: Arc<WeighScene>,
    physics: PhysicsScene,
}

fn bundled() -> &'static Bundled {
    static BUNDLED: OnceLock<Bundled> = OnceLock::new();
    BUNDLED.get_or_init(|| {
        let hand = HandModel::load_urdf(
            &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .unwrap();
        let hand = SimSetup::with_tactile(hand, TactileMode::Skin).unwrap();
        let object =
            ObjectModel::load(&root().join("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
        let config = short_acquire(0.0);
        let scene = Arc::new(WeighScene::new(&hand, &object, config.tracker.model).unwrap());
        let physics = PhysicsScene::new(&hand, &object, &scene, &config).unwrap();
        Bundled {
            hand,
            object,
            scene,
            physics,
        }
    })
}

/// `acquire` with short phases (4.1 s in all) and the given vision error (mm; degrees: the
/// same number).
fn short_acquire(error: f32) -> SimConfig {
    let mut config = SimConfig {
        scenario: Scenario::Acquire,
        seconds: 4.1,
        particles: 20,
        ..SimConfig::default()
    };
    config.physics.vision_error_mm = error;
    config.physics.vision_error_deg = error;
    config.physics.phases = Phases {
        settle_s: 0.2,
        approach_s: 1.0,
        close_s: 1.0,
        hold_s: 0.5,
        lift_s: 0.8,
        ..Phases::default()
    };
    config
}

/// The angle between two rotations, degrees.
fn angle_deg(a: Quat, b: Quat) -> f32 {
    (a.conjugate() * b)
        .normalize()
        .to_axis_angle()
        .1
        .to_degrees()
}

#[test]
fn object_alone_on_the_table_stays_within_half_a_millimetre_and_degree_for_5_s() {
    let b = bundled();
    let config = SimConfig::default().physics;
    // The hand waits a metre above, its joints open.
    let away = Pose::from_translation(Vec3::new(0.0, 0.0, 1.0));
    let q = b.physics.grasps[0].layout.q_open.clone();
    let mut world = SimWorld::new(
        &b.hand,
        &b.physics.body,
        &b.physics.start,
        &away,
        &q,
        &config,
        1.0,
    )
    .unwrap();
    let start = world.object_world();
    let steps = (5.0 * config.physics_rate_hz) as usize;
    let (mut worst_mm, mut worst_deg) = (0.0f32, 0.0f32);
    for _ in 0..steps {
        // The arm holds the palm where it is (a free palm would fall with its fingers).
        world.hand.drive_palm(&mut world.world, &away, world.dt);
        world.step();
        let now = world.object_world();
        worst_mm = worst_mm.max(now.translation.distance(start.translation) * 1e3);
        worst_deg = worst_deg.max(angle_deg(start.rotation, now.rotation));
    }
    assert!(
        worst_mm < 0.5 && worst_deg < 0.5,
        "{worst_mm} mm, {worst_deg}°"
    );
    assert!(world.on_table() && !world.touched());
}

#[test]
fn the_hands_contacts_are_fresh_every_step_while_the_tables_are_recycled() {
    use rapier3d::prelude::ActiveHooks;
    let b = bundled();
    let away = Pose::from_translation(Vec3::new(0.0, 0.0, 1.0));
    let q = b.physics.grasps[0].layout.q_open.clone();
    let world_with = |config: &PhysicsConfig| {
        SimWorld::new(
            &b.hand,
            &b.physics.body,
            &b.physics.start,
            &away,
            &q,
            config,
            1.0,
        )
        .unwrap()
    };
    let config = PhysicsConfig::default();
    let world = world_with(&config);
    let params = &world.world.integration_parameters;
    // Recycling stays on for the world (the table's pair), the hand opts out by its hook
    // (rapier 0.36 never recycles a pair with an active hook).
    assert!(params.contact_recycling);
    assert!(!world.hand.colliders().is_empty());
    let hooked = |w: &SimWorld| {
        w.hand
            .colliders()
            .iter()
            .filter(|(h, _)| {
                w.world.colliders[*h]
                    .active_hooks()
                    .contains(ActiveHooks::MODIFY_SOLVER_CONTACTS)
            })
            .count()
    };
    assert_eq!(hooked(&world), world.hand.colliders().len());
    let hooked_others = world
        .world
        .colliders
        .iter()
        .filter(|(h, c)| {
            !world.hand.colliders().iter().any(|(l, _)| l == h) && !c.active_hooks().is_empty()
        })
        .count();
    assert_eq!(
        hooked_others, 0,
        "the object's and the table's colliders keep recycling"
    );
    // The hand's contacts and the table's have their own stiffness.
    assert_eq!(
        params.contact_softness.natural_frequency,
        config.contact_frequency_hz
    );
    assert_eq!(
        params.static_contact_softness.natural_frequency,
        config.table_contact_frequency_hz
    );
    let recycled = PhysicsConfig {
        hand_contact_recycling: true,
        ..PhysicsConfig::default()
    };
    assert_eq!(hooked(&world_with(&recycled)), 0);
}

/// The area of the quadrilateral (or smaller polygon) of a feature, m².
fn feature_area(f: &PolygonalFeature) -> f32 {
    let v = &f.vertices[..f.num_vertices];
    (1..v.len().saturating_sub(1))
        .map(|k| 0.5 * (v[k] - v[0]).cross(v[k + 1] - v[0]).length())
        .sum()
}

#[test]
fn a_stable_hull_rests_on_its_whole_face_where_parry_keeps_a_sliver() {
    // A 64-gon prism, radius 3 cm: its bottom face has 64 vertices.
    let mut points = Vec::new();
    for i in 0..64 {
        let a = i as f32 / 64.0 * std::f32::consts::TAU;
        for z in [-0.05f32, 0.05] {
            points.push(Vec3::new(0.03 * a.cos(), 0.03 * a.sin(), z));
        }
    }
    let face_area = 0.5 * 64.0 * 0.03f32.powi(2) * (std::f32::consts::TAU / 64.0).sin();
    let down = Vec3::new(0.0, 0.0, -1.0);
    let mut feature = PolygonalFeature::default();
    StableHull::from_points(&points)
        .unwrap()
        .local_support_feature(down, &mut feature);
    assert_eq!(feature.num_vertices, 4);
    let stable = feature_area(&feature);
    // parry's own polyhedron: the first four vertices of the face, a sliver of the rim.
    let mut sliver = PolygonalFeature::default();
    ConvexPolyhedron::from_convex_hull(&points)
        .unwrap()
        .local_support_feature(down, &mut sliver);
    let parry = feature_area(&sliver);
    assert!(stable > 0.6 * face_area, "{stable} of {face_area}");
    assert!(parry < 0.05 * face_area, "{parry} of {face_area}");
}

/// The record of run `seed` of `config`, simulated afresh (no cache).
fn record_of(config: &SimConfig, seed: u64) -> (Plan, PhysicsRecord) {
    let b = bundled();
    let guess = vision_guess(&b.physics.start, b.object.centroid, &config.physics, seed);
    let plan = Plan::new(
        config.scenario,
        &config.physics.phases,
        &b.hand,
        &b.physics.grasps,
        &guess,
        config.physics.grip_torque_nm,
    )
    .unwrap();
    // The run's own friction and mass, as the truth draws them for the seed.
    let (drawn, mass_factor) = config.physics.drawn(seed);
    let mut world = SimWorld::new(
        &b.hand,
        &b.physics.body,
        &b.physics.start,
        &plan.palm_pre,
        &plan.q_open,
        &drawn,
        mass_factor,
    )
    .unwrap();
    let record = simulate(
        &b.hand,
        &mut world,
        &plan,
        config.scenario,
        &drawn,
        config.steps(),
        config.dt(),
    )
    .unwrap();
    (plan, record)
}

#[test]
fn a_closed_power_grasp_lifts_the_bundled_bottle_without_dropping_it() {
    let config = short_acquire(0.0);
    let (plan, record) = record_of(&config, 1);
    let first = &record.steps[0];
    let last = record.steps.last().unwrap();
    let rise = last.object_world.translation.z - first.object_world.translation.z;
    // Lifted with the arm (10 cm), off the table, still pressed by the fingers, at rest in the
    // palm at the end.
    assert!(
        (rise - config.physics.phases.lift_m).abs() < 0.01,
        "rise {rise}"
    );
    assert_eq!(last.table_force, 0.0);
    assert!(last.contacts.len() >= 3, "{:?}", last.contacts);
    let in_palm = |s: &inhand::sim::physics::record::RecordedStep| {
        (s.palm_world.inverse() * s.object_world).translation
    };
    let end = record.steps.len() - 1;
    let lifted = record
        .steps
        .iter()
        .position(|s| s.t >= plan.timeline.lifted)
        .unwrap();
    assert!(
        in_palm(&record.steps[lifted]).distance(in_palm(&record.steps[end])) < 0.002,
        "the bottle moved in the hand after the lift"
    );
    // The simulated joints are the ones forward kinematics turns into the link poses.
    let kinematic = record
        .steps
        .iter()
        .map(|s| s.kinematic_error)
        .fold(0.0, f32::max);
    assert!(kinematic < 5e-4, "{kinematic}");
}

#[test]
fn the_truth_is_deterministic_and_simulated_once_per_configuration() {
    let b = bundled();
    let config = SimConfig {
        seconds: 1.0,
        ..short_acquire(15.0)
    };
    let (_, a) = record_of(&config, 7);
    let (_, again) = record_of(&config, 7);
    let (_, other) = record_of(&config, 8);
    assert_eq!(a.steps, again.steps);
    assert_ne!(a.steps, other.steps, "another seed, another vision error");
    // Different seeds, conditions of the simulation: different keys; the tracker's are not in it.
    let key = |c: &SimConfig, seed| record_key(&b.hand, &b.object, c, seed);
    assert_ne!(key(&config, 7), key(&config, 8));
    let noisy = SimConfig {
        joint_noise_deg: 1.0,
        particles: 500,
        ..config.clone()
    };
    assert_eq!(key(&config, 7), key(&noisy, 7));
    let slippery = SimConfig {
        physics: inhand::sim::physics::PhysicsConfig {
            friction: 0.3,
            ..config.physics.clone()
        },
        ..config.clone()
    };
    assert_ne!(key(&config, 7), key(&slippery, 7));
    // The cache simulates a key once.
    let cache = TruthCache::default();
    let mut calls = 0;
    for _ in 0..2 {
        let record = cache
            .get_or_simulate("k", || {
                calls += 1;
                Ok(a.clone())
            })
            .unwrap();
        assert_eq!(record.steps, a.steps);
    }
    assert_eq!(calls, 1);
    assert!(cache.contains("k") && !cache.contains("other"));
    // A trajectory from the global cache equals one built from a fresh simulation.
    let t = physics_trajectory(
        &b.hand,
        &b.object,
        &b.scene,
        &b.physics,
        &config,
        7,
        TruthCache::global(),
    )
    .unwrap();
    let facts = t.physics.as_ref().unwrap();
    assert_eq!(t.steps.len(), a.steps.len());
    assert_eq!(t.steps[5].object_world, a.steps[5].object_world);
    assert!(t.vision_guess.is_some() && facts.object_parts >= 1);
}

#[test]
fn each_run_draws_its_friction_and_mass_within_the_stated_spread_the_same_for_its_seed() {
    let config = PhysicsConfig::default();
    let draws: Vec<(f32, f32)> = (0..40)
        .map(|seed| {
            let (drawn, mass) = config.drawn(seed);
            (drawn.friction, mass)
        })
        .collect();
    let friction = config.friction;
    for &(f, m) in &draws {
        assert!(
            (f / friction - 1.0).abs() <= config.friction_spread + 1e-6,
            "{f}"
        );
        assert!((m - 1.0).abs() <= config.mass_spread + 1e-6, "{m}");
    }
    // Spread over the range, not one value; and the same seed draws the same.
    let (lo, hi) = draws
        .iter()
        .fold((f32::INFINITY, 0.0f32), |(lo, hi), &(f, _)| {
            (lo.min(f), hi.max(f))
        });
    assert!(hi - lo > config.friction_spread * friction, "{lo}..{hi}");
    let (lo, hi) = draws
        .iter()
        .fold((f32::INFINITY, 0.0f32), |(lo, hi), &(_, m)| {
            (lo.min(m), hi.max(m))
        });
    assert!(hi - lo > config.mass_spread, "{lo}..{hi}");
    assert_eq!(config.drawn(7), config.drawn(7));
    let fixed = PhysicsConfig {
        friction_spread: 0.0,
        mass_spread: 0.0,
        ..PhysicsConfig::default()
    };
    assert_eq!(fixed.drawn(3), (fixed.clone(), 1.0));
}

#[test]
fn physics_settings_are_refused_by_flag() {
    let check = |config: SimConfig, flag: &str| {
        let msg = config.validate().expect_err(flag).to_string();
        assert!(msg.contains(flag), "{flag}: {msg}");
    };
    let base = SimConfig {
        scenario: Scenario::Acquire,
        ..SimConfig::default()
    };
    check(
        SimConfig {
            init_error_mm: 5.0,
            ..base.clone()
        },
        "--init-error-mm",
    );
    check(
        SimConfig {
            scenario: Scenario::PickPlacePhysics,
            seconds: 5.0,
            ..base.clone()
        },
        "--seconds",
    );
    let mut bad = base.clone();
    bad.physics.vision_error_deg = 120.0;
    check(bad, "--vision-error-deg");
    let mut bad = base.clone();
    bad.physics.friction = f32::NAN;
    check(bad, "--friction");
    let mut bad = base.clone();
    bad.physics.object_mass_kg = Some(-1.0);
    check(bad, "--object-mass-kg");
    // The record's events are step indices: dropped or moved measurements are refused,
    // misfiring tactile sensors are not.
    let mut bad = base.clone();
    bad.faults.dropout_fraction = 0.1;
    check(bad, "--dropouts");
    let mut bad = base.clone();
    bad.faults.timing_jitter = 0.2;
    check(bad, "--timing-jitter");
    let mut flips = base.clone();
    flips.faults.tactile_flip_probability = 0.05;
    assert!(flips.validate().is_ok());
    assert!(base.validate().is_ok());
}

#[test]
fn physics_truths_are_shared_only_with_the_same_settings_and_seed() {
    let base = SimConfig {
        scenario: Scenario::Acquire,
        ..SimConfig::default()
    };
    let same = SimConfig {
        joint_noise_deg: 1.0,
        particles: 50,
        ..base.clone()
    };
    assert_eq!(base.truth_key(), same.truth_key());
    let reseeded = SimConfig {
        seed: 2,
        ..base.clone()
    };
    assert_ne!(
        base.truth_key(),
        reseeded.truth_key(),
        "each run's truth is seeded"
    );
    let mut slippery = base.clone();
    slippery.physics.friction = 0.3;
    assert_ne!(base.truth_key(), slippery.truth_key());
    // A scripted scenario's truth does not depend on the physics settings.
    let scripted = SimConfig::default();
    let mut scripted_slippery = scripted.clone();
    scripted_slippery.physics.friction = 0.3;
    assert_eq!(scripted.truth_key(), scripted_slippery.truth_key());
}

#[test]
fn simulate_acquire_prints_the_usual_keys_the_physics_facts_and_palm_poses() {
    let dir = std::env::temp_dir().join(format!("inhand-physics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let physics = dir.join("physics.json");
    let trajectory = dir.join("trajectory.jsonl");
    let config = short_acquire(15.0);
    std::fs::write(
        &physics,
        serde_json::json!({ "phases": config.physics.phases }).to_string(),
    )
    .unwrap();
    let json = inhand_json([
        "simulate",
        "--scenario",
        "acquire",
        "--seconds",
        "4.1",
        "--particles",
        "20",
        "--json",
        "--physics-config",
        physics.to_str().unwrap(),
        "--trajectory",
        trajectory.to_str().unwrap(),
    ]);
    for key in [
        "add_s_mm",
        "baseline_static_add_s_mm",
        "baseline_palm_add_s_mm",
        "detection_latency_steps",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    let p = &json["physics"];
    assert!(p["object_mass_kg"].as_f64().unwrap() > 0.1, "{p}");
    assert!(p["lift_off"]["tracker_mm"].is_number(), "{p}");
    assert_eq!(p["runs_without_lift_off"], 0, "{p}");
    let truth = &p["per_run"][0]["truth"];
    // The default vision error (15 mm, 10°) and the object lifted off once the lift began.
    assert_eq!(truth["vision_error_mm"], 15.0);
    assert_eq!(truth["vision_error_deg"], 10.0);
    let lift = 0.2 + 1.0 + 1.0 + 0.5;
    assert!(truth["lift_off_s"].as_f64().unwrap() >= lift, "{truth}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trajectory)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 83);
    // The palm rises 10 cm with the lift; its first pose is the pre-grasp pose.
    let z = |l: &serde_json::Value| l["palm"]["p"][2].as_f64().unwrap();
    assert!((z(&lines[82]) - z(&lines[0]) - 0.1).abs() < 0.002);
    // Bad physics flags are refused by name.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(["simulate", "--scenario", "drop", "--vision-error-deg", "91"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--vision-error-deg"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn each_physics_run_streams_its_own_truth_and_attaches_the_palm_baseline_at_closure() {
    let b = bundled();
    let config = SimConfig {
        runs: 2,
        ..short_acquire(15.0)
    };
    let setup = SimSetup::new(
        Arc::new(b.hand.clone()),
        Arc::new(b.object.clone()),
        config.clone(),
    )
    .unwrap();
    assert_eq!(setup.run_truths.len(), 2);
    let (g0, g1) = (
        setup.truth_of(0).vision_guess.unwrap(),
        setup.truth_of(1).vision_guess.unwrap(),
    );
    assert_ne!(g0, g1, "each run's vision error points its own way");
    // Another tracker on the same truths is fine; more runs than truths are not.
    assert!(setup
        .sharing_truth(SimConfig {
            joint_noise_deg: 0.5,
            ..config.clone()
        })
        .is_ok());
    let err = setup
        .sharing_truth(SimConfig {
            runs: 3,
            ..config.clone()
        })
        .err()
        .expect("3 runs on 2 truths");
    assert!(err.to_string().contains("--runs"), "{err}");
    let result = run_once(&setup, 1, &SimBackend::Cpu, &mut || {}).unwrap();
    let plan = setup.truth_of(1);
    assert_eq!(result.steps.len(), plan.len);
    assert!(result.figures.phases.is_some());
    let attach = plan.attach_step;
    assert!(attach > 0 && attach < plan.len);
    // Before the closure the palm baseline is the guess held in the world; after the lift
    // it has moved with the palm (10 cm up).
    for s in &result.steps[..attach] {
        assert_eq!(s.baseline_palm, s.baseline_static);
    }
    let last = result.steps.last().unwrap();
    assert!(
        (last.palm.translation.z - result.steps[attach].palm.translation.z - 0.1).abs() < 0.002
    );
    let (held, carried) = (last.baseline_static.add_mm, last.baseline_palm.add_mm);
    assert!(held > carried + 50.0, "static {held} mm, palm {carried} mm");
    // The run started from vision's guess of run 1.
    let (_, guess) = run_tracker_config(&setup, 1).unwrap();
    assert_eq!(guess, g1);
}
