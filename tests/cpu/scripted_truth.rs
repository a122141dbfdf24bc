//! Tests of the scripted (IK) truth against the tracker's premise that contacts move with the
//! object: the contact-slip meter (`max_contact_slip_mm`) and what it says of the truth.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::mesh::TriMesh;
use inhand::object::ObjectModel;
use inhand::sim::grasp::TOUCH_DISTANCE;
use inhand::sim::measure::ContactSlipMeter;
use inhand::sim::report::SimReport;
use inhand::sim::run::{run_all, SimBackend, SimSetup};
use inhand::sim::{MotionSpec, Scenario, SimConfig};
use inhand::Pose;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bundled_hand() -> Arc<HandModel> {
    Arc::new(
        HandModel::load_urdf(
            &root().join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .expect("bundled hand loads"),
    )
}

fn bundled_object(name: &str) -> Arc<ObjectModel> {
    Arc::new(
        ObjectModel::load(&root().join("assets/objects").join(name), Vec3::ONE)
            .expect("object loads"),
    )
}

/// A 48-sided prism 3 cm in radius and 19 cm long (the bottle's body): sliding it along its
/// axis keeps a contact on its side touching.
fn prism() -> Arc<ObjectModel> {
    Arc::new(ObjectModel::from_mesh(TriMesh::cylinder(0.03, 0.19, 48)).unwrap())
}

fn config(scenario: Scenario, seconds: f32, motion: MotionSpec) -> SimConfig {
    SimConfig {
        scenario,
        seconds,
        particles: 20,
        motion,
        ..SimConfig::default()
    }
}

/// The truth's first step of a power grasp of `object`: palm, joints and object.
fn grasped(setup: &SimSetup) -> (Pose, Vec<f32>, Pose) {
    let first = setup.truth.steps().next().unwrap().unwrap();
    (first.palm_world, first.q, first.object_world)
}

#[test]
fn a_contact_moved_along_the_object_by_a_known_distance_slips_that_distance() {
    let setup = SimSetup::new(
        bundled_hand(),
        prism(),
        config(Scenario::PowerGrasp, 1.0, MotionSpec::default()),
    )
    .unwrap();
    let (palm, q, object) = grasped(&setup);
    let mut meter = ContactSlipMeter::new(setup.hand.clone(), setup.scene.clone(), TOUCH_DISTANCE);
    assert_eq!(meter.observe(&palm, &q, &object).unwrap(), 0.0);
    // The hand holds still while the prism slides 3 mm along its own axis: every contact on
    // its side keeps touching, and its link point has moved 3 mm over the prism.
    let axis_world = object.rotation * Vec3::Z;
    for (k, moved_mm) in [1.0f32, 2.0, 3.0].into_iter().enumerate() {
        let slid = Pose::from_translation(-moved_mm * 1e-3 * axis_world) * object;
        let slip = meter.observe(&palm, &q, &slid).unwrap();
        assert!(
            (slip - moved_mm * 1e-3).abs() < 2e-5,
            "step {k}: moved {moved_mm} mm, slip {} mm",
            slip * 1e3
        );
    }
    // Slid back where it was: the contacts that lasted are back where they first touched.
    assert!(meter.observe(&palm, &q, &object).unwrap() < 2e-5);
}

#[test]
fn contacts_that_move_with_the_object_do_not_slip_and_a_new_contact_starts_from_zero() {
    let setup = SimSetup::new(
        bundled_hand(),
        prism(),
        config(Scenario::PowerGrasp, 1.0, MotionSpec::default()),
    )
    .unwrap();
    let (palm, q, object) = grasped(&setup);
    let mut meter = ContactSlipMeter::new(setup.hand.clone(), setup.scene.clone(), TOUCH_DISTANCE);
    meter.observe(&palm, &q, &object).unwrap();
    // Hand and object carried together (a rigid grasp moved by the arm): nothing slips.
    let carry = Pose::new(
        glam::Quat::from_axis_angle(Vec3::new(0.3, -0.5, 0.8).normalize(), 0.7),
        Vec3::new(0.1, -0.2, 0.05),
    );
    let slip = meter
        .observe(&(carry * palm), &q, &(carry * object))
        .unwrap();
    assert!(slip < 2e-5, "{slip}");
    // Taken a metre away the contacts end; put back 3 mm along its axis they begin again
    // there, so the slip starts from zero (not 3 mm: the earlier contacts are over).
    let axis_world = object.rotation * Vec3::Z;
    let away = Pose::from_translation(Vec3::new(1.0, 0.0, 0.0)) * object;
    assert_eq!(meter.observe(&palm, &q, &away).unwrap(), 0.0);
    let back = Pose::from_translation(3e-3 * axis_world) * object;
    assert!(meter.observe(&palm, &q, &back).unwrap() < 2e-5);
    let slid = Pose::from_translation(1e-3 * axis_world) * back;
    let slip = meter.observe(&palm, &q, &slid).unwrap();
    assert!((slip - 1e-3).abs() < 2e-5, "{slip}");
}

/// The report of every run of `setup` (CPU) and its JSON.
fn report(setup: &SimSetup) -> (SimReport, serde_json::Value) {
    let results = run_all(setup, &SimBackend::Cpu, |_, _| {}).unwrap();
    let report = SimReport::new(setup, "cpu".into(), &results);
    let json = serde_json::to_value(&report).unwrap();
    (report, json)
}

/// The meter run over the truth's steps, independently of the run loop.
fn metered(setup: &SimSetup) -> f32 {
    let mut meter = ContactSlipMeter::new(setup.hand.clone(), setup.scene.clone(), TOUCH_DISTANCE);
    setup
        .truth
        .collect()
        .unwrap()
        .iter()
        .map(|s| meter.observe(&s.palm_world, &s.q, &s.object_world).unwrap())
        .fold(0.0, f32::max)
}

#[test]
fn a_precision_grasp_the_ik_follows_keeps_its_contacts_within_a_millimetre() {
    // The box pinched by three fingertips under a 4° tilt and a 3 mm slide: one contact per
    // digit, inside the joint ranges, which the IK follows exactly. Reported at the top level
    // and per run, and the same as the meter run over the truth here.
    let motion = MotionSpec {
        tilt_deg: 4.0,
        slide_mm: 3.0,
        lift_mm: 0.0,
        ..MotionSpec::default()
    };
    let setup = SimSetup::new(
        bundled_hand(),
        bundled_object("box.obj"),
        config(Scenario::PrecisionGrasp, 30.0, motion),
    )
    .unwrap();
    let (report, json) = report(&setup);
    let slip_mm = report.max_contact_slip_mm;
    assert!(slip_mm <= 1.0, "slip {slip_mm} mm");
    assert!((metered(&setup) * 1e3 - slip_mm).abs() < 1e-3);
    assert_eq!(
        json["max_contact_slip_mm"].as_f64().unwrap() as f32,
        slip_mm
    );
    assert_eq!(
        json["per_run"][0]["max_contact_slip_mm"].as_f64().unwrap() as f32,
        slip_mm
    );
}

#[test]
fn the_default_power_grasp_slips_its_wrapped_contacts_by_millimetres() {
    // What the issue measured (8.9 mm over the 30 s period): the bundled hand's wraps cannot
    // follow the ±10° tilt and 5 mm slide with fixed contacts (a proximal phalanx has two
    // joints for three conditions), so its contacts slide. The first 8 s (the tilt's peak)
    // already show it; a meter that saw no slip, or a figure the report did not carry, fails.
    let setup = SimSetup::new(
        bundled_hand(),
        bundled_object("bottle.obj"),
        config(Scenario::PowerGrasp, 8.0, MotionSpec::default()),
    )
    .unwrap();
    let (report, _) = report(&setup);
    assert!(
        report.max_contact_slip_mm > 3.0,
        "slip {} mm",
        report.max_contact_slip_mm
    );
    assert!((metered(&setup) * 1e3 - report.max_contact_slip_mm).abs() < 1e-3);
    // The IK's own figure (its contact points' distance from where it keeps them) agrees.
    assert!(
        (report.max_ik_residual_mm - report.max_contact_slip_mm).abs() < 0.2,
        "IK residual {} mm, slip {} mm",
        report.max_ik_residual_mm,
        report.max_contact_slip_mm
    );
}
