//! Tests: hand. URDF parsing, tree checks, forward kinematics (closed-form arm, Allegro
//! composed by hand from its URDF numbers), mimic and prismatic joints, mesh resolution,
//! primitives, tactile sensors, and bad input with errors naming the file and the cause.
//! This file holds the shared helpers; the tests are in `hand/*.rs` by concern.

mod allegro;
mod errors;
mod geometry;
mod kinematics;
mod sensors;

use std::path::{Path, PathBuf};

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};

pub const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";

/// A fresh, empty folder for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inhand_hand_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `dir/name` (creating folders) and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, text).unwrap();
    path
}

/// A closed, outward cube OBJ with corners 0 and `edge` (metres).
pub fn cube_obj(edge: f32) -> String {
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
pub fn load_text(tag: &str, urdf: &str) -> (PathBuf, inhand::Result<HandModel>) {
    let dir = temp_dir(tag);
    let path = write(&dir, "hand.urdf", urdf);
    let hand = HandModel::load_urdf(&path, &HandOptions::default());
    (path, hand)
}

pub fn robot(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<robot name=\"test\">\n{body}\n</robot>\n")
}

/// The error text; panics (failing the test) if `result` is Ok.
pub fn error_text<T: std::fmt::Debug>(result: inhand::Result<T>) -> String {
    result.expect_err("expected an error").to_string()
}

pub fn assert_close(a: Vec3, b: Vec3, tol: f32, what: &str) {
    assert!((a - b).length() < tol, "{what}: {a} vs {b}");
}

// ---------------------------------------------------------------- planar arm

pub const PLANAR_ARM: &str = r#"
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
