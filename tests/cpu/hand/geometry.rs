//! Mesh resolution (package://, file://, relative), primitives, origins, scale and merged
//! visuals.

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::Error;

use super::{assert_close, cube_obj, robot, temp_dir, write};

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
  <joint name="j3" type="fixed"><parent link="base"/><child link="two"/></joint>
  <link name="tool"/>
  <joint name="j4" type="fixed"><parent link="two"/><child link="tool"/></joint>"#,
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
    // Default sensors: the leaves with geometry; the bare "tool" leaf stands for "two".
    let sensors: Vec<&str> = hand.sensors.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(sensors, ["can", "ball", "two"]);
}
