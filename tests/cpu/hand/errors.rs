//! Bad URDFs and options: each refused with an error naming the file, the line and the cause.

use std::path::Path;

use inhand::hand::{HandModel, HandOptions};
use inhand::Error;

use super::{error_text, load_text, robot, ALLEGRO};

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

#[test]
fn limit_effort_is_kept_and_a_negative_effort_refused() {
    let (_, hand) = load_text(
        "effort",
        &robot(
            r#"<link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
  <limit lower="-1" upper="1" effort="2.5"/></joint>
<joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
        ),
    );
    let hand = hand.unwrap();
    let effort = |name: &str| hand.joints[hand.joint_index(name).unwrap()].effort;
    assert_eq!(effort("j1"), Some(2.5));
    assert_eq!(effort("j2"), None);
    let allegro = HandModel::load_urdf(Path::new(ALLEGRO), &HandOptions::default()).unwrap();
    assert!(allegro
        .actuated_joints()
        .iter()
        .all(|&j| allegro.joints[j].effort == Some(10.0)));
    let msg = urdf_error(
        "negative_effort",
        r#"<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
  <limit lower="-1" upper="1" effort="-3"/></joint>"#,
        5,
    );
    assert!(
        msg.contains("joint 'j'") && msg.contains("effort -3"),
        "{msg}"
    );
}
