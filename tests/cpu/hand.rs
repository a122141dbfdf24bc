//! Tests: hand. URDF parsing, tree checks, forward kinematics (closed-form arm, Allegro
//! composed by hand from its URDF numbers), mimic and prismatic joints, mesh resolution,
//! primitives, tactile sensors, and bad input with errors naming the file and the cause.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec3};
use inhand::hand::{
    load_sensor_file, GeometrySource, HandModel, HandOptions, JointKind, TactileSensor,
    JOINT_LIMIT_TOLERANCE,
};
use inhand::{Error, Pose};

const ALLEGRO: &str = "../shared/data/hands/allegro_hand/allegro_hand_right.urdf";

/// A fresh, empty folder for one test.
fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inhand_hand_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `dir/name` (creating folders) and returns the path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, text).unwrap();
    path
}

/// A closed, outward cube OBJ with corners 0 and `edge` (metres).
fn cube_obj(edge: f32) -> String {
    let mut s = String::new();
    for (x, y, z) in [
        (0, 0, 0),
        (1, 0, 0),
        (1, 1, 0),
        (0, 1, 0),
        (0, 0, 1),
        (1, 0, 1),
        (1, 1, 1),
        (0, 1, 1),
    ] {
        s += &format!(
            "v {} {} {}\n",
            x as f32 * edge,
            y as f32 * edge,
            z as f32 * edge
        );
    }
    s += "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n";
    s += "f 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";
    s
}

/// Loads URDF text written to a temp folder.
fn load_text(tag: &str, urdf: &str) -> (PathBuf, inhand::Result<HandModel>) {
    let dir = temp_dir(tag);
    let path = write(&dir, "hand.urdf", urdf);
    let hand = HandModel::load_urdf(&path, &HandOptions::default());
    (path, hand)
}

fn robot(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<robot name=\"test\">\n{body}\n</robot>\n")
}

/// The error text; panics (failing the test) if `result` is Ok.
fn error_text<T: std::fmt::Debug>(result: inhand::Result<T>) -> String {
    result.expect_err("expected an error").to_string()
}

fn assert_close(a: Vec3, b: Vec3, tol: f32, what: &str) {
    assert!((a - b).length() < tol, "{what}: {a} vs {b}");
}

// ---------------------------------------------------------------- planar arm

const PLANAR_ARM: &str = r#"
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="fore"/><child link="tip"/>
    <origin xyz="0.2 0 0"/>
  </joint>
"#;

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

// ---------------------------------------------------------------- Allegro

/// A URDF `<origin>` as an affine map, composed independently of `Pose`: `T · Rz · Ry · Rx`.
fn origin(xyz: [f32; 3], rpy: [f32; 3]) -> Affine3A {
    Affine3A::from_translation(Vec3::from(xyz))
        * Affine3A::from_rotation_z(rpy[2])
        * Affine3A::from_rotation_y(rpy[1])
        * Affine3A::from_rotation_x(rpy[0])
}

/// Allegro fingertip pose composed by hand from the URDF's origins and axes: finger
/// `f` (0 index, 1 middle, 2 ring, 3 thumb) at joint values `q` (4 values).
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
    // The fingers flex about +y, curling towards +x of their link frames: the pads of the
    // three fingers lie on the +x side of their tips.
    for sensor in &hand.sensors {
        let g = hand.links[sensor.link].geometry.as_ref().unwrap();
        let mean = sensor.points.iter().sum::<Vec3>() / sensor.points.len() as f32;
        eprintln!("DBG {} {} of {} mean {mean} centre {}", sensor.name, sensor.points.len(), g.samples.len(), g.centre);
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

// ---------------------------------------------------------------- small URDFs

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

#[test]
fn package_paths_and_file_urls_resolve() {
    let dir = temp_dir("package");
    write(&dir, "pkgs/my_hand/meshes/cube.obj", &cube_obj(0.01));
    let link = |filename: &str| {
        robot(&format!(
            r#"<link name="base"><visual><geometry><mesh filename="{filename}"/></geometry></visual></link>"#
        ))
    };
    let urdf = write(
        &dir,
        "elsewhere/hand.urdf",
        &link("package://my_hand/meshes/cube.obj"),
    );
    // Without the package path: refused, listing the candidates tried.
    let err = HandModel::load_urdf(&urdf, &HandOptions::default()).unwrap_err();
    assert!(matches!(err, Error::MissingFile { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("hand.urdf:") && msg.contains("package_paths"),
        "{msg}"
    );
    let options = HandOptions {
        package_paths: vec![dir.join("pkgs")],
        ..HandOptions::default()
    };
    let hand = HandModel::load_urdf(&urdf, &options).unwrap();
    assert_eq!(
        hand.links[0]
            .geometry
            .as_ref()
            .unwrap()
            .mesh
            .positions
            .len(),
        8
    );

    // A URDF inside its own package folder finds it through its ancestors.
    let inner = write(
        &dir,
        "pkgs/my_hand/urdf/hand.urdf",
        &link("package://my_hand/meshes/cube.obj"),
    );
    assert!(HandModel::load_urdf(&inner, &HandOptions::default()).is_ok());

    // file:// with an absolute path, and a plain relative path.
    let absolute = dir
        .join("pkgs/my_hand/meshes/cube.obj")
        .canonicalize()
        .unwrap();
    let url = write(
        &dir,
        "url.urdf",
        &link(&format!("file://{}", absolute.display())),
    );
    assert!(HandModel::load_urdf(&url, &HandOptions::default()).is_ok());
    let relative = write(&dir, "rel.urdf", &link("pkgs/my_hand/meshes/cube.obj"));
    assert!(HandModel::load_urdf(&relative, &HandOptions::default()).is_ok());
}

#[test]
fn primitives_origins_scale_and_merged_visuals() {
    let dir = temp_dir("primitives");
    write(&dir, "cube.obj", &cube_obj(0.01));
    let urdf = write(
        &dir,
        "hand.urdf",
        &robot(
            r#"
  <link name="base">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.02 0.04 0.06"/></geometry></visual>
  </link>
  <link name="can"><visual><geometry><cylinder radius="0.01" length="0.05"/></geometry></visual></link>
  <link name="ball"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <link name="two">
    <visual><geometry><mesh filename="cube.obj" scale="2 2 2"/></geometry></visual>
    <visual><origin xyz="0 0 0.1" rpy="0 0 1.5707963"/><geometry><mesh filename="cube.obj"/></geometry></visual>
  </link>
  <joint name="j1" type="fixed"><parent link="base"/><child link="can"/></joint>
  <joint name="j2" type="continuous"><parent link="base"/><child link="ball"/></joint>
  <joint name="j3" type="fixed"><parent link="base"/><child link="two"/></joint>"#,
        ),
    );
    let hand = HandModel::load_urdf(&urdf, &HandOptions::default()).unwrap();
    let geometry = |name: &str| {
        hand.links[hand.link_index(name).unwrap()]
            .geometry
            .clone()
            .unwrap()
    };
    let aabb = |name: &str| geometry(name).mesh.aabb();

    let (lo, hi) = aabb("base");
    assert_close(lo, Vec3::new(0.09, -0.02, -0.03), 1e-6, "box min");
    assert_close(hi, Vec3::new(0.11, 0.02, 0.03), 1e-6, "box max");

    let can = geometry("can");
    let (lo, hi) = can.mesh.aabb();
    assert!((lo.z + 0.025).abs() < 1e-6 && (hi.z - 0.025).abs() < 1e-6);
    let r = can
        .mesh
        .positions
        .iter()
        .map(|p| p.truncate().length())
        .fold(0.0f32, f32::max);
    assert!((r - 0.01).abs() < 1e-6, "cylinder radius {r}");

    // The sphere comes from <collision>: the link has no visual (fallback).
    let ball = geometry("ball");
    for p in &ball.mesh.positions {
        assert!((p.length() - 0.02).abs() < 1e-6);
    }
    assert!((ball.radius - 0.02).abs() < 1e-4);
    assert_eq!(
        hand.joint_limits(),
        vec![(f32::NEG_INFINITY, f32::INFINITY)]
    );

    // Cube scaled to 0.02 at the origin, merged with a 0.01 cube turned 90° about z at
    // z = 0.1 (it spans x in [-0.01, 0]).
    let (lo, hi) = aabb("two");
    assert_close(lo, Vec3::new(-0.01, 0.0, 0.0), 1e-6, "merged min");
    assert_close(hi, Vec3::new(0.02, 0.02, 0.11), 1e-6, "merged max");
    let two = geometry("two");
    assert_eq!(two.mesh.triangles.len(), 24);
    for name in ["base", "can", "ball", "two"] {
        assert!(geometry(name).closed, "{name}");
    }
}

// ---------------------------------------------------------------- bad input

/// Loads `body` and returns the error text, checking it names the file and `line`.
fn urdf_error(tag: &str, body: &str, line: usize) -> String {
    let (path, hand) = load_text(tag, &robot(body));
    let msg = error_text(hand);
    let at = format!("{}:{line}:", path.display());
    assert!(msg.starts_with(&at), "expected '{at}' in: {msg}");
    msg
}

#[test]
fn unknown_parent_link_is_refused() {
    let msg = urdf_error(
        "noparent",
        r#"<link name="a"/>
<joint name="j" type="fixed"><parent link="nope"/><child link="a"/></joint>"#,
        4,
    );
    assert!(
        msg.contains("joint 'j'") && msg.contains("parent link 'nope' does not exist"),
        "{msg}"
    );
}

#[test]
fn cycles_two_parents_and_several_roots_are_refused() {
    let msg = urdf_error(
        "cycle",
        r#"<link name="root"/><link name="a"/><link name="b"/>
<joint name="ra" type="fixed"><parent link="root"/><child link="a"/></joint>
<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#,
        6,
    );
    assert!(msg.contains("two parents") && msg.contains("'a'"), "{msg}");
    let msg = urdf_error(
        "cycle2",
        r#"<link name="root"/><link name="a"/><link name="b"/>
<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#,
        3,
    );
    assert!(
        msg.contains("cycle") && msg.contains("a -> b -> a"),
        "{msg}"
    );
    let msg = urdf_error("roots", r#"<link name="a"/><link name="b"/>"#, 3);
    assert!(
        msg.contains("several root links") && msg.contains("a, b"),
        "{msg}"
    );
}

#[test]
fn malformed_joints_are_refused_with_their_line() {
    let msg = urdf_error(
        "nolimit",
        r#"<link name="a"/><link name="b"/>
<joint name="hinge" type="revolute"><parent link="a"/><child link="b"/></joint>"#,
        4,
    );
    assert!(msg.contains("'hinge'") && msg.contains("<limit"), "{msg}");
    let msg = urdf_error(
        "floating",
        r#"<link name="a"/><link name="b"/>
<joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>"#,
        4,
    );
    assert!(
        msg.contains("'free'") && msg.contains("not supported"),
        "{msg}"
    );
    let msg = urdf_error(
        "number",
        r#"<link name="a"/><link name="b"/>
<joint name="j" type="fixed"><parent link="a"/><child link="b"/>
  <origin xyz="0 zero 0"/></joint>"#,
        5,
    );
    assert!(
        msg.contains("'xyz'") && msg.contains("0 zero 0") && msg.contains("joint 'j'"),
        "{msg}"
    );
    let msg = urdf_error(
        "axis",
        r#"<link name="a"/><link name="b"/>
<joint name="j" type="continuous"><parent link="a"/><child link="b"/>
  <axis xyz="0 0 0"/></joint>"#,
        5,
    );
    assert!(msg.contains("zero length"), "{msg}");
    let (path, hand) = load_text("xml", "<robot name=\"x\"><link name=\"a\">\n</robot>");
    let msg = error_text(hand);
    assert!(
        msg.contains(&path.display().to_string()) && msg.contains("XML"),
        "{msg}"
    );
}

#[test]
fn missing_mesh_file_is_named() {
    let (path, hand) = load_text(
        "nomesh",
        &robot(
            r#"<link name="a"><visual><geometry><mesh filename="meshes/gone.obj"/></geometry></visual></link>"#,
        ),
    );
    let err = hand.unwrap_err();
    let Error::MissingFile {
        path: missing,
        referenced_by,
        ..
    } = &err
    else {
        panic!("expected MissingFile, got {err:?}");
    };
    assert!(missing.ends_with("meshes/gone.obj"), "{missing:?}");
    assert!(referenced_by.contains(&format!("{}:3", path.display())));
    assert!(referenced_by.contains("link 'a'"));
}

#[test]
fn bad_options_are_refused() {
    let options = HandOptions {
        sample_spacing: 0.0,
        ..HandOptions::default()
    };
    let msg = error_text(HandModel::load_urdf(Path::new(ALLEGRO), &options));
    assert!(msg.contains("sample_spacing"), "{msg}");
}

// ---------------------------------------------------------------- sensor files

#[test]
fn sensor_files_and_custom_sensors() {
    let (_, hand) = load_text("sensors", &robot(PLANAR_ARM));
    let hand = hand.unwrap();
    let dir = temp_dir("sensor_file");
    let file = write(
        &dir,
        "sensors.txt",
        "# name link x y z\npad tip 0.01 0 0\n\npad tip 0.02 0 0  # second point\nelbow_pad fore 0 0.01 0\n",
    );
    let sensors = load_sensor_file(&file, &hand).unwrap();
    assert_eq!(sensors.len(), 2);
    assert_eq!(sensors[0].name, "pad");
    assert_eq!(sensors[0].link, hand.link_index("tip").unwrap());
    assert_eq!(
        sensors[0].points,
        vec![Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.02, 0.0, 0.0)]
    );
    let hand = hand.with_sensors(sensors).unwrap();
    assert_eq!(hand.sensor_index("elbow_pad"), Some(1));

    for (text, line, cause) in [
        ("pad tip 0 0\n", 1, "expected 5 fields"),
        ("pad tip 0 0 0\npad toe 0 0 0\n", 2, "'toe'"),
        ("pad tip 0 0 0\npad fore 0 0 0\n", 2, "earlier lines"),
        ("\n\npad tip 0 nan 0\n", 3, "\"nan\""),
        ("# nothing\n", 0, "no sensor lines"),
    ] {
        let file = write(&dir, "bad.txt", text);
        let msg = error_text(load_sensor_file(&file, &hand));
        let at = if line > 0 {
            format!("{}:{line}", file.display())
        } else {
            file.display().to_string()
        };
        assert!(msg.contains(&at) && msg.contains(cause), "{text:?}: {msg}");
    }

    let off_hand = TactileSensor::from_points("x", 99, vec![Vec3::ZERO]).unwrap();
    let msg = error_text(hand.clone().with_sensors(vec![off_hand]));
    assert!(msg.contains("link index 99"), "{msg}");
    assert!(TactileSensor::from_points("x", 0, vec![]).is_err());
    assert!(TactileSensor::from_points("x", 0, vec![Vec3::NAN]).is_err());
}
