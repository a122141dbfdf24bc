//! The TF buffer: chains of several frames with static and dynamic parts, in both
//! directions, exact at sample stamps, slerp between them, and errors naming the frames.

use glam::{DQuat, DVec3};
use inhand::io::tf::{LookupGap, TfBuffer, Transform64};

fn t(axis: DVec3, angle: f64, x: f64, y: f64, z: f64) -> Transform64 {
    Transform64 {
        rotation: DQuat::from_axis_angle(axis.normalize(), angle),
        translation: DVec3::new(x, y, z),
    }
}

fn close(a: &Transform64, b: &Transform64) -> bool {
    a.translation.distance(b.translation) < 1e-12 && a.rotation.dot(b.rotation).abs() > 1.0 - 1e-12
}

/// world -> base (static) -> arm (dynamic at 0 and 1 s) -> palm (static); world -> camera.
fn buffer() -> (TfBuffer, [Transform64; 5]) {
    let base = t(DVec3::Z, 0.3, 0.5, -0.2, 0.8);
    let arm0 = t(DVec3::X, 0.2, 0.0, 0.1, 0.0);
    let arm1 = t(DVec3::X, 0.6, 0.0, 0.3, 0.1);
    let palm = t(DVec3::Y, -0.5, 0.05, 0.0, 0.02);
    let camera = t(DVec3::new(1.0, 1.0, 0.0), 1.0, 1.0, 2.0, 3.0);
    let mut tf = TfBuffer::new();
    tf.insert("world", "base", 0, base, true, "test").unwrap();
    // Inserted out of order: finish() sorts.
    tf.insert("base", "arm", 1_000_000_000, arm1, false, "test")
        .unwrap();
    tf.insert("base", "arm", 0, arm0, false, "test").unwrap();
    tf.insert("arm", "palm", 0, palm, true, "test").unwrap();
    tf.insert("world", "camera", 0, camera, true, "test")
        .unwrap();
    tf.finish();
    (tf, [base, arm0, arm1, palm, camera])
}

#[test]
fn a_chain_of_static_and_dynamic_frames_composes_and_interpolates() {
    let (tf, [base, arm0, arm1, palm, camera]) = buffer();
    let chain = tf.chain("world", "palm").unwrap();
    assert_eq!(chain.description(), "world -> base -> arm -> palm");
    assert!(close(
        &tf.lookup(&chain, 0).unwrap(),
        &base.mul(&arm0).mul(&palm)
    ));
    assert!(close(
        &tf.lookup(&chain, 1_000_000_000).unwrap(),
        &base.mul(&arm1).mul(&palm)
    ));
    // A quarter of the way: slerp and lerp of the dynamic edge only.
    let arm = Transform64 {
        rotation: arm0.rotation.slerp(arm1.rotation, 0.25),
        translation: arm0.translation.lerp(arm1.translation, 0.25),
    };
    let quarter = tf.lookup(&chain, 250_000_000).unwrap();
    assert!(close(&quarter, &base.mul(&arm).mul(&palm)));
    let wrong = base.mul(&arm0).mul(&palm);
    assert!(!close(&quarter, &wrong), "interpolation must move the palm");
    // Through the common ancestor, and backwards.
    let from_camera = tf.chain("camera", "palm").unwrap();
    assert_eq!(
        from_camera.description(),
        "camera -> world -> base -> arm -> palm"
    );
    assert!(close(
        &tf.lookup(&from_camera, 0).unwrap(),
        &camera.inverse().mul(&base).mul(&arm0).mul(&palm)
    ));
    let back = tf.chain("palm", "world").unwrap();
    assert!(close(
        &tf.lookup(&back, 0).unwrap(),
        &base.mul(&arm0).mul(&palm).inverse()
    ));
    assert_eq!(tf.coverage(&chain), Some((0, 1_000_000_000)));
}

#[test]
fn a_lookup_at_a_sample_stamp_is_that_sample_exactly() {
    let mut tf = TfBuffer::new();
    let a = Transform64::from_pose(&inhand::Pose::new(
        glam::Quat::from_rotation_z(0.123),
        glam::Vec3::new(0.1, 0.2, 0.3),
    ));
    tf.insert("world", "palm", 50_000_001, a, false, "test")
        .unwrap();
    tf.insert(
        "world",
        "palm",
        100_000_001,
        t(DVec3::Z, 1.0, 0.0, 0.0, 0.0),
        false,
        "test",
    )
    .unwrap();
    tf.finish();
    let chain = tf.chain("world", "palm").unwrap();
    assert_eq!(tf.lookup(&chain, 50_000_001).unwrap(), a);
    assert_eq!(
        tf.lookup(&chain, 50_000_000),
        Err(LookupGap::Before {
            frame: "palm".into(),
            first: 50_000_001
        })
    );
    assert!(matches!(
        tf.lookup(&chain, 100_000_002),
        Err(LookupGap::After { .. })
    ));
}

#[test]
fn tf_errors_name_the_frames() {
    let (tf, _) = buffer();
    let unknown = tf.chain("world", "hand_base").unwrap_err().to_string();
    assert!(
        unknown.contains("'hand_base' is not on /tf") && unknown.contains("arm, base, camera"),
        "{unknown}"
    );
    let mut split = TfBuffer::new();
    let id = t(DVec3::Z, 0.0, 0.0, 0.0, 0.0);
    split.insert("world", "base", 0, id, true, "test").unwrap();
    split.insert("odom", "palm", 0, id, true, "test").unwrap();
    split.finish();
    let e = split.chain("world", "palm").unwrap_err().to_string();
    assert!(
        e.contains("no chain connects them") && e.contains("tree of 'odom'"),
        "{e}"
    );
    let mut two = TfBuffer::new();
    two.insert("a", "c", 0, id, false, "bag /tf message 3")
        .unwrap();
    let e = two
        .insert("b", "c", 1, id, false, "bag /tf message 4")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("message 4") && e.contains("already has the parent 'a'"),
        "{e}"
    );
    let e = two
        .insert("a", "c", 2, id, true, "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("both on /tf_static and on /tf"), "{e}");
    let bad = Transform64 {
        rotation: DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0),
        translation: DVec3::ZERO,
    };
    let e = two
        .insert("a", "d", 0, bad, false, "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("norm 2"), "{e}");
}
