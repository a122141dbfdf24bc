//! Forward kinematics: a planar arm against its closed form, named joints, world poses,
//! joint-vector errors, mimic and prismatic joints.

use std::collections::HashMap;

use glam::{Quat, Vec3};
use inhand::hand::{JointKind, JOINT_LIMIT_TOLERANCE};
use inhand::Pose;

use super::{assert_close, error_text, load_text, robot, PLANAR_ARM};

#[test]
fn planar_arm_matches_closed_form() {
    let (_, hand) = load_text("planar", &robot(PLANAR_ARM));
    let hand = hand.unwrap();
    assert_eq!(hand.joint_names(), ["shoulder", "elbow"]);
    assert_eq!(hand.links[0].name, "base");
    let tip = hand.link_index("tip").unwrap();
    let fore = hand.link_index("fore").unwrap();
    for (q1, q2) in [
        (0.0f32, 0.0f32),
        (0.5, -0.3),
        (1.2, 1.0),
        (-2.0, 2.5),
        (3.0, -3.0),
    ] {
        let poses = hand.forward_kinematics(&[q1, q2]).unwrap();
        let expected = Vec3::new(
            0.3 * q1.cos() + 0.2 * (q1 + q2).cos(),
            0.3 * q1.sin() + 0.2 * (q1 + q2).sin(),
            0.0,
        );
        assert_close(poses[tip].translation, expected, 1e-6, "tip");
        assert_close(
            poses[fore].translation,
            Vec3::new(0.3 * q1.cos(), 0.3 * q1.sin(), 0.0),
            1e-6,
            "elbow",
        );
        let angle = poses[tip]
            .rotation
            .angle_between(Quat::from_rotation_z(q1 + q2));
        assert!(
            angle < 1e-5,
            "tip rotation off by {angle} rad at {q1}, {q2}"
        );
        assert_eq!(poses[0], Pose::IDENTITY);
    }
}

#[test]
fn world_poses_and_named_joints_agree_with_ordered_fk() {
    let (_, hand) = load_text("named", &robot(PLANAR_ARM));
    let hand = hand.unwrap();
    let q = [0.4, -0.9];
    let fk = hand.forward_kinematics(&q).unwrap();
    let named: HashMap<String, f32> = [("elbow".to_owned(), -0.9), ("shoulder".to_owned(), 0.4)]
        .into_iter()
        .collect();
    let fk_named = hand.forward_kinematics_named(&named).unwrap();
    assert_eq!(fk, fk_named);

    let palm = Pose::from_xyz_rpy([1.0, -2.0, 0.5], [0.3, 0.2, -1.0]);
    let world = hand.link_poses_world(&palm, &q).unwrap();
    for (w, p) in world.iter().zip(&fk) {
        let expected = palm * *p;
        assert_close(w.translation, expected.translation, 1e-6, "world");
        assert!(w.rotation.angle_between(expected.rotation) < 1e-5);
    }
    let bad_palm = Pose::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
    assert!(error_text(hand.link_poses_world(&bad_palm, &q)).contains("palm_world"));

    let mut missing = named.clone();
    missing.remove("elbow");
    let msg = error_text(hand.forward_kinematics_named(&missing));
    assert!(msg.contains("missing") && msg.contains("elbow"), "{msg}");
    let mut unknown = named.clone();
    unknown.insert("knee".to_owned(), 0.0);
    let msg = error_text(hand.forward_kinematics_named(&unknown));
    assert!(
        msg.contains("'knee'") && msg.contains("not a joint"),
        "{msg}"
    );
    let mut fixed = named;
    fixed.insert("wrist".to_owned(), 0.0);
    assert!(error_text(hand.forward_kinematics_named(&fixed)).contains("fixed"));
}

#[test]
fn joint_vector_errors_name_the_joint_and_order() {
    let (_, hand) = load_text("qerr", &robot(PLANAR_ARM));
    let hand = hand.unwrap();
    let msg = error_text(hand.forward_kinematics(&[0.1]));
    assert!(
        msg.contains("expected 2") && msg.contains("got 1") && msg.contains("shoulder, elbow"),
        "{msg}"
    );
    let msg = error_text(hand.forward_kinematics(&[0.1, f32::NAN]));
    assert!(msg.contains("'elbow'") && msg.contains("NaN"), "{msg}");
    let msg = error_text(hand.forward_kinematics(&[f32::INFINITY, 0.0]));
    assert!(
        msg.contains("'shoulder'") && msg.contains("finite"),
        "{msg}"
    );
    let msg = error_text(hand.forward_kinematics(&[3.5, 0.0]));
    assert!(
        msg.contains("'shoulder'") && msg.contains("3.5") && msg.contains("[-3, 3]"),
        "{msg}"
    );
    // Within the tolerance: accepted and used as given.
    let q = [3.0 + 0.5 * JOINT_LIMIT_TOLERANCE, 0.0];
    assert!(hand.forward_kinematics(&q).is_ok());
    assert!(hand
        .forward_kinematics(&[3.0 + 2.0 * JOINT_LIMIT_TOLERANCE, 0.0])
        .is_err());
    assert_eq!(hand.clamp_to_limits(&[5.0, -4.0]), vec![3.0, -3.0]);
    assert_eq!(hand.joint_limits(), vec![(-3.0, 3.0), (-3.0, 3.0)]);
}

#[test]
fn mimic_joints_follow_their_leader() {
    let urdf = robot(
        r#"
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="lead" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/>
  </joint>
  <joint name="follow" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1"/>
    <mimic joint="lead" multiplier="2" offset="0.1"/>
  </joint>"#,
    );
    let (_, hand) = load_text("mimic", &urdf);
    let hand = hand.unwrap();
    assert_eq!(hand.joint_names(), ["lead"]);
    let follow = hand.joint_index("follow").unwrap();
    let m = hand.joints[follow].mimic.unwrap();
    assert_eq!(m.joint, hand.joint_index("lead").unwrap());
    assert_eq!((m.multiplier, m.offset), (2.0, 0.1));
    // 2 · 0.8 + 0.1 = 1.7 is beyond follow's own limit 1: not checked (documented).
    let q = 0.8f32;
    let full = hand.joint_positions_full(&[q]).unwrap();
    assert!((full[follow] - 1.7).abs() < 1e-6);
    let poses = hand.forward_kinematics(&[q]).unwrap();
    let b = &poses[hand.link_index("b").unwrap()];
    let total = q + 2.0 * q + 0.1;
    assert!(b.rotation.angle_between(Quat::from_rotation_z(total)) < 1e-5);
    assert_close(
        b.translation,
        Vec3::new(0.1 * q.cos(), 0.1 * q.sin(), 0.0),
        1e-6,
        "b",
    );

    let cycle = urdf.replace(
        r#"<limit lower="-1" upper="1"/>
  </joint>"#,
        r#"<limit lower="-1" upper="1"/><mimic joint="follow"/>
  </joint>"#,
    );
    let msg = error_text(load_text("mimic_cycle", &cycle).1);
    assert!(
        msg.contains("cycle") && msg.contains("lead -> follow -> lead"),
        "{msg}"
    );

    let bad = urdf.replace("joint=\"lead\"", "joint=\"ghost\"");
    let (path, hand) = load_text("mimic_bad", &bad);
    let msg = error_text(hand);
    assert!(
        msg.contains(&path.display().to_string()) && msg.contains("'ghost'"),
        "{msg}"
    );
}

#[test]
fn prismatic_joint_translates_along_its_normalised_axis() {
    let urdf = robot(
        r#"
  <link name="base"/><link name="slider"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="slider"/>
    <origin xyz="0.01 0 0" rpy="0 0 1.5707963"/>
    <axis xyz="0 2 0"/><limit lower="0" upper="0.05"/>
  </joint>"#,
    );
    let (_, hand) = load_text("prismatic", &urdf);
    let hand = hand.unwrap();
    let j = &hand.joints[0];
    assert_eq!(j.kind, JointKind::Prismatic);
    assert_close(j.axis, Vec3::Y, 1e-7, "axis");
    // Local +y after yaw 90° is world -x.
    let poses = hand.forward_kinematics(&[0.04]).unwrap();
    assert_close(
        poses[1].translation,
        Vec3::new(0.01 - 0.04, 0.0, 0.0),
        1e-6,
        "slider",
    );
    let msg = error_text(hand.forward_kinematics(&[0.06]));
    assert!(msg.contains("'slide'") && msg.contains(" m "), "{msg}");
}
