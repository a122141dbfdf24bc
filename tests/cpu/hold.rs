//! Tests of the physics `hold` scenario (src/sim/physics/hold.rs): the push turns and slides
//! the held bottle in the hand while it stays there, the figures it reports are the record's
//! own, its timeline and the holding grip, and `simulate --scenario hold --json` carries the
//! truth's hold figures and the tracker's over the push. Short acquisition phases (CI's
//! budget); the push keeps its own length.

use crate::cpu::common::inhand_json;
use std::path::Path;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::sim::physics::hold::{
    HoldDisturbance, HoldFacts, HoldOutcome, HOLDING_GRIP_FRACTION, PUSH_S, RELAX_RAMP_S, RELAX_S,
    RELEASE_S,
};
use inhand::sim::physics::plan::{Plan, Timeline};
use inhand::sim::physics::record::{simulate, RecordedStep};
use inhand::sim::physics::world::SimWorld;
use inhand::sim::physics::{vision_guess, Phases, PhysicsScene};
use inhand::sim::run::SimSetup;
use inhand::sim::{Scenario, SimConfig, TactileMode};
use inhand::weigh::WeighScene;
use inhand::Pose;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Acquire's phases, short: the push starts 4 s into the run.
fn short_phases() -> Phases {
    Phases {
        settle_s: 0.2,
        approach_s: 1.0,
        close_s: 1.0,
        hold_s: 0.5,
        lift_s: 0.8,
        ..Phases::default()
    }
}

/// `hold` with the short phases and the given vision error (mm; degrees: the same number),
/// as long as its phases need.
fn short_hold(error: f32) -> SimConfig {
    let mut config = SimConfig {
        scenario: Scenario::Hold,
        particles: 20,
        ..SimConfig::default()
    };
    config.physics.vision_error_mm = error;
    config.physics.vision_error_deg = error;
    config.physics.phases = short_phases();
    config.seconds = config.physics_seconds();
    config
}

/// The angle between two rotations, degrees.
fn angle_deg(a: &Pose, b: &Pose) -> f32 {
    (a.rotation.conjugate() * b.rotation)
        .normalize()
        .to_axis_angle()
        .1
        .to_degrees()
}

/// The object in the palm frame at a recorded step.
fn in_palm(s: &RecordedStep) -> Pose {
    s.palm_world.inverse() * s.object_world
}

#[test]
fn the_hold_timeline_pushes_after_the_relaxing_and_the_arm_stays_still() {
    let p = short_phases();
    let t = Timeline::new(Scenario::Hold, &p);
    let acquire = Timeline::new(Scenario::Acquire, &p);
    // Acquire's phases, then the relaxing, the push and its fade-out, a last hold.
    assert_eq!(t.lifted, acquire.lifted);
    assert!((t.event - (t.lifted + p.hold_s)).abs() < 1e-6);
    let end = t.event + RELAX_S + PUSH_S + RELEASE_S + p.hold_s;
    assert!((t.end - end).abs() < 1e-5, "{} vs {end}", t.end);
    let config = short_hold(0.0);
    assert!((config.physics_seconds() - end).abs() < 1e-5);
    let short = SimConfig {
        seconds: end - 1.0,
        ..config.clone()
    };
    let err = short.validate().expect_err("too short for the push");
    assert!(err.to_string().contains("--seconds"), "{err}");
    assert!(config.validate().is_ok());
    // The holding grip: the grasp's until the relaxing, a fifth of it once relaxed.
    let d = HoldDisturbance::new(t.event, 0.5, Vec3::X);
    assert_eq!(d.grip_cap(t.event - 0.1), 0.5);
    assert!((d.grip_cap(t.event + RELAX_RAMP_S) - HOLDING_GRIP_FRACTION * 0.5).abs() < 1e-6);
    assert!(d.grip_cap(t.event + 0.5 * RELAX_RAMP_S) < 0.5);
    assert_eq!(d.outcome().start_s, t.event + RELAX_S);
}

#[test]
fn the_hold_figures_average_over_the_push_steps() {
    let outcome = HoldOutcome {
        start_s: 1.0,
        turn_deg: 7.0,
        slide_m: 0.004,
        peak_torque_nm: 0.2,
        untouched_steps: 3,
        steps: 12,
        ..HoldOutcome::default()
    };
    // Measurements at 20 Hz for 6 s: the push covers [1.0, 1.0 + PUSH_S + RELEASE_S).
    let times = (0..120).map(|k| k as f32 * 0.05);
    let facts = HoldFacts::new(&outcome, times);
    let end = ((1.0 + PUSH_S + RELEASE_S) / 0.05).ceil() as usize;
    assert_eq!(facts.steps, (20, end));
    assert_eq!(facts.hold_slide_mm, 4.0);
    assert!((facts.hold_peak_torque_ncm - 20.0).abs() < 1e-4);
    assert_eq!(facts.hold_untouched_fraction, 0.25);
}

#[test]
fn the_push_turns_and_slides_the_held_bottle_which_stays_in_the_hand() {
    let hand = HandModel::load_urdf(
        &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let hand = SimSetup::with_tactile(hand, TactileMode::Skin).unwrap();
    let object = ObjectModel::load(&root().join("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let config = short_hold(15.0);
    let scene = std::sync::Arc::new(WeighScene::new(&hand, &object, config.tracker.model).unwrap());
    let physics = PhysicsScene::new(&hand, &object, &scene, &config).unwrap();
    let guess = vision_guess(&physics.start, object.centroid, &config.physics, 1);
    let plan = Plan::new(
        Scenario::Hold,
        &config.physics.phases,
        &hand,
        &physics.grasps,
        &guess,
        config.physics.grip_torque_nm,
    )
    .unwrap();
    // The run's own friction and mass, as the truth draws them for the seed.
    let (drawn, mass_factor) = config.physics.drawn(1);
    let mut world = SimWorld::new(
        &hand,
        &physics.body,
        &physics.start,
        &plan.palm_pre,
        &plan.q_open,
        &drawn,
        mass_factor,
    )
    .unwrap();
    let record = simulate(
        &hand,
        &mut world,
        &plan,
        Scenario::Hold,
        &drawn,
        config.steps(),
        config.dt(),
    )
    .unwrap();
    let outcome = record.hold.expect("hold records its push");
    let steps = &record.steps;
    let at = |t: f32| steps.iter().position(|s| s.t >= t).unwrap();
    let (start, end) = (at(outcome.start_s), at(outcome.start_s + PUSH_S));
    // The recorded steps show the turn and the slide relative to the palm that the push's
    // own measure reports (the measure runs on every physics step, the record at 20 Hz).
    let origin = in_palm(&steps[start]);
    let centroid = |p: &Pose| p.transform_point(object.centroid);
    let turned = steps[start..end]
        .iter()
        .map(|s| angle_deg(&origin, &in_palm(s)))
        .fold(0.0, f32::max);
    let slid = steps[start..end]
        .iter()
        .map(|s| centroid(&in_palm(s)).distance(centroid(&origin)) * 1e3)
        .fold(0.0, f32::max);
    assert!(turned >= 5.0 && slid >= 3.0, "{turned}°, {slid} mm");
    assert!(
        (outcome.turn_deg - turned).abs() < 1.0,
        "{outcome:?} vs {turned}°"
    );
    // Before the push the relaxed grasp held the bottle still in the hand.
    let relaxed = in_palm(&steps[at(outcome.start_s - 0.5)]);
    assert!(angle_deg(&relaxed, &origin) < 1.0);
    // Lifted the whole time, touched by the fingers at every step of the push and after it,
    // and at rest in the hand at the end, where the push left it (turned still).
    assert!(steps[start..].iter().all(|s| s.table_force == 0.0));
    assert!(steps[start..].iter().all(|s| !s.contacts.is_empty()));
    assert_eq!(outcome.untouched_steps, 0);
    let last = steps.last().unwrap();
    assert!(last.speed < 0.01, "{} m/s at the end", last.speed);
    assert!(angle_deg(&origin, &in_palm(last)) >= 3.0);
    // The push stayed within its caps: ten weights of force.
    let weight = physics.body.mass.mass() * 9.81;
    assert!(outcome.peak_force_n > 0.0 && outcome.peak_force_n <= 10.0 * weight + 1e-3);
    // The arm held still from the end of the lift (no carry in hold).
    let lifted = &steps[at(plan.timeline.lifted)];
    assert!(
        last.palm_world
            .translation
            .distance(lifted.palm_world.translation)
            < 1e-4
    );
}

#[test]
fn simulate_hold_reports_the_push_and_the_tracker_over_it() {
    let dir = std::env::temp_dir().join(format!("inhand-hold-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let physics = dir.join("physics.json");
    let config = short_hold(15.0);
    std::fs::write(
        &physics,
        serde_json::json!({ "phases": config.physics.phases }).to_string(),
    )
    .unwrap();
    let seconds = format!("{}", config.seconds);
    let json = inhand_json([
        "simulate",
        "--scenario",
        "hold",
        "--seconds",
        &seconds,
        "--particles",
        "20",
        "--json",
        "--physics-config",
        physics.to_str().unwrap(),
    ]);
    let p = &json["physics"];
    let truth = &p["per_run"][0]["truth"];
    // (This run's short acquisition leaves the bottle wedged: 3.2° and 1.8 mm at the push's
    // caps; the default phases turn it >= 5° and slide it >= 3 mm, see docs/physics.md.)
    assert!(truth["hold_turn_deg"].as_f64().unwrap() > 1.0, "{truth}");
    assert!(truth["hold_slide_mm"].as_f64().unwrap() > 0.5, "{truth}");
    assert_eq!(truth["hold_untouched_fraction"], 0.0, "{truth}");
    assert!(truth["hold_peak_torque_ncm"].as_f64().unwrap() > 0.0);
    assert_eq!(p["min_hold_turn_deg"], truth["hold_turn_deg"]);
    assert_eq!(p["min_hold_slide_mm"], truth["hold_slide_mm"]);
    let tracker = &p["per_run"][0]["tracker"]["hold"];
    for key in ["tracker_mm", "static_mm", "palm_mm"] {
        assert!(tracker[key].as_f64().unwrap() > 0.0, "{key}: {tracker}");
        assert_eq!(p["hold"][key], tracker[key], "the mean of one run");
    }
    std::fs::remove_dir_all(&dir).ok();
}
