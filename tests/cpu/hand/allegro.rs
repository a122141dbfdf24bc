//! The Allegro hand: structure, closed welded visual meshes, fingertip poses against poses
//! composed by hand from the URDF numbers, default sensors, determinism, collision boxes.

use std::path::Path;

use glam::{Affine3A, Vec3};
use inhand::hand::{GeometrySource, HandModel, HandOptions, JointKind};

use super::{assert_close, error_text, ALLEGRO};

/// A URDF `<origin>` as an affine map, composed independently of `Pose`: `T · Rz · Ry · Rx`.
fn origin(xyz: [f32; 3], rpy: [f32; 3]) -> Affine3A {
    Affine3A::from_translation(Vec3::from(xyz))
        * Affine3A::from_rotation_z(rpy[2])
        * Affine3A::from_rotation_y(rpy[1])
        * Affine3A::from_rotation_x(rpy[0])
}

/// Allegro fingertip pose composed by hand from the URDF's origins and axes: finger
/// `f` (0 index, 1 middle, 2 ring, 3 thumb) at joint values `q` (4 values).
// The numbers are copied verbatim from the URDF, beyond f32 precision.
#[allow(clippy::excessive_precision)]
fn allegro_tip(f: usize, q: &[f32]) -> Affine3A {
    let z = |d: f32| origin([0.0, 0.0, d], [0.0; 3]);
    if f == 3 {
        origin(
            [-0.0182, 0.019333, -0.045987],
            [0.0, -1.65806278845, -1.5707963259],
        ) * Affine3A::from_axis_angle(Vec3::NEG_X, q[0])
            * origin([-0.027, 0.005, 0.0399], [0.0; 3])
            * Affine3A::from_rotation_z(q[1])
            * z(0.0177)
            * Affine3A::from_rotation_y(q[2])
            * z(0.0514)
            * Affine3A::from_rotation_y(q[3])
            * z(0.0543)
    } else {
        let base = [
            origin([0.0, 0.0435, -0.001542], [-0.08726646255, 0.0, 0.0]),
            origin([0.0, 0.0, 0.0007], [0.0; 3]),
            origin([0.0, -0.0435, -0.001542], [0.08726646255, 0.0, 0.0]),
        ][f];
        base * Affine3A::from_rotation_z(q[0])
            * z(0.0164)
            * Affine3A::from_rotation_y(q[1])
            * z(0.054)
            * Affine3A::from_rotation_y(q[2])
            * z(0.0384)
            * Affine3A::from_rotation_y(q[3])
            * z(0.0387)
    }
}

const ALLEGRO_TIPS: [&str; 4] = [
    "link_3.0_tip",
    "link_7.0_tip",
    "link_11.0_tip",
    "link_15.0_tip",
];

fn allegro() -> HandModel {
    HandModel::load_urdf(Path::new(ALLEGRO), &HandOptions::default()).unwrap()
}

#[test]
fn allegro_structure_and_closed_visual_meshes() {
    let hand = allegro();
    assert_eq!(hand.name, "allegro_right");
    assert_eq!(hand.links[0].name, "base_link");
    assert_eq!(hand.links.len(), 23);
    assert_eq!(hand.joints.len(), 22);
    let expected: Vec<String> = (0..16).map(|i| format!("joint_{i}.0")).collect();
    assert_eq!(hand.joint_names(), expected);
    for &j in hand.actuated_joints() {
        assert_eq!(hand.joints[j].kind, JointKind::Revolute);
    }
    // Topological order: every joint's parent link comes before its child.
    for joint in &hand.joints {
        assert!(joint.parent < joint.child, "{}", joint.name);
        assert_eq!(
            hand.links[joint.child].parent_joint,
            Some(hand.joint_index(&joint.name).unwrap())
        );
    }
    let mut with_geometry = 0;
    for link in &hand.links {
        if let Some(g) = &link.geometry {
            with_geometry += 1;
            assert!(
                g.closed,
                "link {} visual mesh not closed after welding",
                link.name
            );
            assert!(!g.samples.is_empty(), "{}", link.name);
            for s in &g.samples {
                assert!(s.distance(g.centre) <= g.radius + 1e-6);
            }
        }
    }
    // Every link but the virtual palm and wrist frames.
    assert_eq!(with_geometry, 21);
    assert!(hand.links[hand.link_index("palm").unwrap()]
        .geometry
        .is_none());
}

#[test]
fn allegro_fingertips_match_hand_composed_poses() {
    let hand = allegro();
    let lower: Vec<f32> = hand.joint_limits().iter().map(|l| l.0).collect();
    let upper: Vec<f32> = hand.joint_limits().iter().map(|l| l.1).collect();
    // q = 0 is outside the thumb's first joint range [0.263, 1.396]: refused, then clamped.
    let msg = error_text(hand.forward_kinematics(&[0.0; 16]));
    assert!(msg.contains("joint_12.0") && msg.contains("0.263"), "{msg}");
    let zero = hand.clamp_to_limits(&[0.0; 16]);
    assert_eq!(zero[12], 0.263);
    assert_eq!(zero.iter().filter(|&&v| v != 0.0).count(), 1);
    let mid: Vec<f32> = lower
        .iter()
        .zip(&upper)
        .map(|(a, b)| 0.3 * a + 0.7 * b)
        .collect();
    for q in [&zero, &lower, &upper, &mid] {
        let poses = hand.forward_kinematics(q).unwrap();
        for (f, name) in ALLEGRO_TIPS.iter().enumerate() {
            let expected = allegro_tip(f, &q[4 * f..4 * f + 4]);
            let got = poses[hand.link_index(name).unwrap()];
            let (_, rotation, translation) = expected.to_scale_rotation_translation();
            assert_close(got.translation, translation, 1e-5, name);
            assert!(
                got.rotation.angle_between(rotation) < 1e-4,
                "{name} rotation at {q:?}"
            );
        }
    }
    // One number worked out on paper: the index tip at q = 0 is 0.1475 m along the first
    // joint's z axis, tilted by roll -5°: (0, 0.0435 + 0.1475 sin 5°, -0.001542 + 0.1475 cos 5°).
    let poses = hand.forward_kinematics(&zero).unwrap();
    let (s, c) = 0.08726646f32.sin_cos();
    assert_close(
        poses[hand.link_index("link_3.0_tip").unwrap()].translation,
        Vec3::new(0.0, 0.0435 + 0.1475 * s, -0.001542 + 0.1475 * c),
        1e-6,
        "index tip by hand",
    );
}

#[test]
fn allegro_default_sensors_are_the_four_fingertip_pads() {
    let hand = allegro();
    let names: Vec<&str> = hand.sensors.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ALLEGRO_TIPS);
    for sensor in &hand.sensors {
        let link = &hand.links[sensor.link];
        assert_eq!(link.name, sensor.name);
        let g = link.geometry.as_ref().unwrap();
        assert!(!sensor.points.is_empty());
        // A pad, not the whole tip: a strict subset of the link's samples.
        assert!(sensor.points.len() < g.samples.len(), "{}", sensor.name);
        assert!(sensor.points.iter().all(|p| g.samples.contains(p)));
    }
    // Every digit's distal joint flexes about +y, curling the tip towards +x of its link
    // frame: the pads lie on the +x side (the mesh's centre has x = 0).
    for sensor in &hand.sensors {
        let g = hand.links[sensor.link].geometry.as_ref().unwrap();
        let mean = sensor.points.iter().sum::<Vec3>() / sensor.points.len() as f32;
        assert!(
            mean.x > g.centre.x + 0.002,
            "{}: pad mean {mean}, centre {}",
            sensor.name,
            g.centre
        );
    }
    assert_eq!(hand.sensor_index("link_7.0_tip"), Some(1));
    assert_eq!(hand.sensor_index("nope"), None);
}

#[test]
fn loading_is_deterministic_and_seeded() {
    let a = allegro();
    let b = allegro();
    let c = HandModel::load_urdf(
        Path::new(ALLEGRO),
        &HandOptions {
            seed: 7,
            ..HandOptions::default()
        },
    )
    .unwrap();
    let tip = a.link_index("link_3.0_tip").unwrap();
    let samples = |h: &HandModel| h.links[tip].geometry.as_ref().unwrap().samples.clone();
    assert_eq!(samples(&a), samples(&b));
    assert_ne!(samples(&a), samples(&c));
    assert_eq!(a.sensors[0].points, b.sensors[0].points);
}

#[test]
fn collision_geometry_uses_the_boxes() {
    let options = HandOptions {
        geometry: GeometrySource::Collision,
        ..HandOptions::default()
    };
    let hand = HandModel::load_urdf(Path::new(ALLEGRO), &options).unwrap();
    // link_1.0's collision is one box 0.0196 x 0.0275 x 0.054 centred at z = 0.027.
    let g = hand.links[hand.link_index("link_1.0").unwrap()]
        .geometry
        .as_ref()
        .unwrap();
    let (lo, hi) = g.mesh.aabb();
    assert_close(lo, Vec3::new(-0.0098, -0.01375, 0.0), 1e-6, "box min");
    assert_close(hi, Vec3::new(0.0098, 0.01375, 0.054), 1e-6, "box max");
    assert!(g.closed);
    assert_eq!(g.mesh.triangles.len(), 12);
}
