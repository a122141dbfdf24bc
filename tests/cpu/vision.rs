//! Facts and camera frames (issue 27): a standing fact's term enters the reported
//! log-likelihood exactly; a good frame pulls the estimate to it; an outlier frame is
//! rejected and changes nothing; a late frame is applied where the cloud was at its stamp.

use glam::Vec3;

use inhand::filter::fact::{Fact, FactContext, PoseObservation, Rejection};
use inhand::filter::Spread;
use inhand::Pose;

use super::filter::filter_rig::*;

/// A fact of constant value: it shifts every log-weight alike.
struct Constant(f32);

impl Fact for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn log_likelihood(&self, _: &Pose, _: &FactContext<'_>) -> f32 {
        self.0
    }
}

/// The held-still grasp's measurement at step `k` (fingers closing over 4 steps).
fn held_measurement(k: usize) -> inhand::filter::Measurement {
    let rig = rig();
    let (palm, object, open, closed) = grasp_setup(rig);
    let q = lerp_q(&open, &closed, (k as f32 / 4.0).min(1.0));
    measure(rig, k as f64 * 0.05, &q, &palm, &object)
}

fn tracker_off(truth: &Pose) -> inhand::filter::Tracker {
    let spread = Spread::isotropic(0.006, 6f32.to_radians());
    cpu_tracker(config_around(offset_guess(truth), spread, 200, 7))
}

#[test]
fn a_standing_fact_enters_the_log_likelihood_exactly() {
    let (_, truth, _, _) = grasp_setup(rig());
    let (mut plain, mut with_fact) = (tracker_off(&truth), tracker_off(&truth));
    with_fact.add_fact(Box::new(Constant(-3.0)));
    for k in 0..6 {
        let m = held_measurement(k);
        let (a, b) = (plain.step(&m).unwrap(), with_fact.step(&m).unwrap());
        assert!(
            (a.log_likelihood - 3.0 - b.log_likelihood).abs() < 1e-3,
            "step {k}"
        );
        assert!((a.best_log_likelihood - 3.0 - b.best_log_likelihood).abs() < 1e-3);
        assert_eq!(a.pose, b.pose, "a constant term changes no weight");
        assert_eq!(b.vision_rejected, None);
    }
}

/// A frame of `pose`, σ 3 mm / 4°.
fn frame(stamp: f64, pose: Pose) -> PoseObservation {
    PoseObservation::isotropic(stamp, pose, 0.003, 4f32.to_radians(), "world")
}

#[test]
fn a_good_frame_pulls_the_estimate_and_an_outlier_is_rejected_without_effect() {
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let (mut plain, mut seen, mut outlier) = (
        tracker_off(&truth),
        tracker_off(&truth),
        tracker_off(&truth),
    );
    // 30 mm into the palm: the links contradict it whatever the cloud.
    let far = Pose::from_translation(Vec3::new(0.0, 0.0, -0.03)) * truth;
    let (mut plain_err, mut seen_err, mut applied) = (0.0f32, 0.0f32, 0);
    for k in 0..8 {
        let m = held_measurement(k);
        seen.observe_pose(frame(m.t, truth)).unwrap();
        outlier.observe_pose(frame(m.t, far)).unwrap();
        let (a, b, c) = (
            plain.step(&m).unwrap(),
            seen.step(&m).unwrap(),
            outlier.step(&m).unwrap(),
        );
        assert!(b.vision_rejected.is_some());
        applied += usize::from(b.vision_rejected == Some(false));
        assert_eq!(
            c.vision_rejected,
            Some(true),
            "step {k}: the outlier is rejected"
        );
        assert!(matches!(
            outlier.last_frames()[0].rejection,
            Some(Rejection::Link(..)) | Some(Rejection::Gate(_))
        ));
        assert_eq!(a.pose, c.pose, "a rejected frame changes nothing");
        let err = |e: &Pose| {
            (e.transform_point(rig.object.centroid) - truth.transform_point(rig.object.centroid))
                .length()
        };
        if k == 3 {
            // Before the fingers close on it: the frames alone locate the bottle.
            (plain_err, seen_err) = (err(&a.mean), err(&b.mean));
        }
    }
    // An overconfident cloud may gate a true frame out now and then, not most of them.
    assert!(applied >= 5, "{applied} of 8 true frames applied");
    assert!(
        seen_err < 0.5 * plain_err && seen_err < 0.003,
        "frames: {seen_err} m, none: {plain_err} m"
    );
}

#[test]
fn an_invalid_frame_is_refused_and_a_too_late_one_rejected() {
    let (_, truth, _, _) = grasp_setup(rig());
    let mut tracker = tracker_off(&truth);
    let mut bad = frame(0.0, truth);
    bad.covariance[0][0] = -1.0;
    assert!(tracker.observe_pose(bad).is_err());
    for k in 0..20 {
        tracker.step(&held_measurement(k)).unwrap();
    }
    // 20 steps of 50 ms: a frame of t = 0 is older than the 0.5 s history.
    tracker.observe_pose(frame(0.0, truth)).unwrap();
    let e = tracker.step(&held_measurement(20)).unwrap();
    assert_eq!(e.vision_rejected, Some(true));
    assert!(matches!(
        tracker.last_frames()[0].rejection,
        Some(Rejection::TooLate(late)) if (late - 1.0).abs() < 1e-9
    ));
}

#[test]
fn a_late_frame_is_applied_where_the_cloud_was_at_its_stamp() {
    let rig = rig();
    let (palm, object, open, closed) = grasp_setup(rig);
    let spread = Spread::isotropic(0.003, 3f32.to_radians());
    let make = || cpu_tracker(config_around(object, spread, 200, 3));
    // The hand carries the bottle along x, 5 mm per 50 ms step, once the fingers closed.
    let at = |k: usize| {
        let shift = Pose::from_translation(Vec3::new(0.005 * k.saturating_sub(8) as f32, 0.0, 0.0));
        (shift * palm, shift * object)
    };
    let step_m = |k: usize| {
        let (p, o) = at(k);
        let q = lerp_q(&open, &closed, (k as f32 / 4.0).min(1.0));
        measure(rig, k as f64 * 0.05, &q, &p, &o)
    };
    let (mut late, mut misdated, mut plain) = (make(), make(), make());
    let (mut seen, mut unseen, mut applied) = (0.0, 0.0, 0);
    late.set_fact_history(0.4).unwrap();
    misdated.set_fact_history(0.4).unwrap();
    for k in 0..20 {
        if k >= 14 {
            // The picture of 6 steps (300 ms, 30 mm) ago, given now; σ 4 mm.
            let then = at(k - 6).1;
            let f = |stamp| PoseObservation::isotropic(stamp, then, 0.004, 4f32.to_radians(), "w");
            late.observe_pose(f((k - 6) as f64 * 0.05)).unwrap();
            misdated.observe_pose(f(k as f64 * 0.05)).unwrap();
        }
        let m = step_m(k);
        let (a, b) = (late.step(&m).unwrap(), misdated.step(&m).unwrap());
        let none = plain.step(&m).unwrap();
        if k >= 14 {
            assert!(a.vision_rejected.is_some());
            applied += usize::from(a.vision_rejected == Some(false));
            assert_eq!(b.vision_rejected, Some(true), "step {k}: 20 mm off now");
            assert_eq!(b.pose, none.pose, "a rejected frame changes nothing");
            let c = rig.object.centroid;
            let err = |e: &Pose| (e.transform_point(c) - at(k).1.transform_point(c)).length();
            seen += err(&a.mean);
            unseen += err(&none.mean);
        }
    }
    assert!(
        applied >= 4,
        "{applied} of 6 late frames applied at their stamp"
    );
    assert!(
        seen < unseen,
        "late frames: {seen} m summed, none: {unseen} m"
    );
}
