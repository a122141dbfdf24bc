//! Hostile URDFs: deep nesting, truncation, numbers that overflow or leave their range.

use std::path::Path;
use std::time::{Duration, Instant};

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::limits::MAX_XML_DEPTH;

/// Loads URDF text as if read from `hand.urdf`.
fn load(text: &str) -> inhand::Result<HandModel> {
    HandModel::from_urdf_str(Path::new("hand.urdf"), text, &HandOptions::default())
}

fn nested(depth: usize) -> String {
    format!(
        "<robot name=\"r\"><link name=\"a\"/>\n{}{}</robot>\n",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    )
}

#[test]
fn deeply_nested_xml_is_refused_before_parsing_not_a_stack_overflow() {
    // The reproduction: 20,000 levels aborted the process.
    let start = Instant::now();
    let msg = load(&nested(20_000)).unwrap_err().to_string();
    assert!(msg.starts_with("hand.urdf:2:"), "{msg}");
    assert!(
        msg.contains(&format!("more than {MAX_XML_DEPTH} deep")),
        "{msg}"
    );
    assert!(start.elapsed() < Duration::from_secs(2));
    // At the limit (the robot element is one level) the document parses and loads.
    assert!(load(&nested(MAX_XML_DEPTH - 1)).is_ok());
    assert!(load(&nested(MAX_XML_DEPTH)).is_err());
    // Comments, CDATA and quoted '>' do not confuse the depth count.
    let tricky = "<robot name=\"r\"><!-- <x><x><x> --><link name=\"a\"><![CDATA[<y><y>]]></link>\
                  <link name=\"b\" note=\"a > b\"/><joint name=\"j\" type=\"fixed\">\
                  <parent link=\"a\"/><child link=\"b\"/></joint></robot>";
    assert_eq!(load(tricky).unwrap().links.len(), 2);
}

#[test]
fn a_truncated_urdf_is_reported_at_its_last_line_not_line_1() {
    let text = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n  <link name=\"a\">\n    <visual>\n";
    let msg = load(text).unwrap_err().to_string();
    assert!(msg.starts_with("hand.urdf:4:"), "{msg}");
    assert!(msg.contains("truncated"), "{msg}");
}

fn two_links(joint: &str) -> String {
    format!(
        "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" \
         {joint}<parent link=\"a\"/><child link=\"b\"/></joint></robot>"
    )
}

#[test]
fn a_huge_joint_axis_is_normalised_not_zero() {
    // |axis|² overflowed f32 to infinity and the axis became (0, 0, 0): the joint never moved.
    let hand = load(&two_links(
        "type=\"revolute\"><axis xyz=\"0 -1e20 0\"/><limit lower=\"-1\" upper=\"1\"/>",
    ))
    .unwrap();
    let axis = hand.joints[0].axis;
    assert!((axis - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6, "{axis}");
    let poses = hand.forward_kinematics(&[0.5]).unwrap();
    assert!(poses[1].rotation.angle_between(glam::Quat::IDENTITY) > 0.49);
    // Zero stays an error; so does a tiny one.
    let msg = load(&two_links(
        "type=\"revolute\"><axis xyz=\"0 0 0\"/><limit lower=\"-1\" upper=\"1\"/>",
    ))
    .unwrap_err()
    .to_string();
    assert!(msg.contains("zero length"), "{msg}");
}

#[test]
fn out_of_range_urdf_numbers_are_refused_naming_the_line() {
    for (joint, needle) in [
        (
            "type=\"fixed\"><origin xyz=\"1e6 0 0\"/>",
            "'xyz' 1000000 is beyond the 100 m",
        ),
        ("type=\"fixed\"><origin rpy=\"0 1e30 0\"/>", "rad accepted"),
        (
            "type=\"revolute\"><limit lower=\"-1e9\" upper=\"1\"/>",
            "'lower' -1000000000 is beyond",
        ),
        (
            "type=\"fixed\"><origin xyz=\"0 0\"/>",
            "expected three finite numbers",
        ),
    ] {
        let msg = load(&two_links(joint)).unwrap_err().to_string();
        assert!(msg.starts_with("hand.urdf:2:"), "{joint}: {msg}");
        assert!(msg.contains(needle), "{joint}: {msg}");
    }
    let shape = |geometry: &str| {
        format!(
            "<robot name=\"r\"><link name=\"a\"><visual><geometry>\n{geometry}</geometry>\
             </visual></link></robot>"
        )
    };
    for (geometry, needle) in [
        ("<box size=\"1e9 1 1\"/>", "beyond the 100 m"),
        ("<sphere radius=\"1e30\"/>", "beyond the 100 m"),
        (
            "<mesh filename=\"m.obj\" scale=\"1e-9 1 1\"/>",
            "SCALE_RANGE",
        ),
    ] {
        let msg = load(&shape(geometry)).unwrap_err().to_string();
        assert!(msg.starts_with("hand.urdf:2:"), "{geometry}: {msg}");
        assert!(msg.contains(needle), "{geometry}: {msg}");
    }
}

#[test]
fn chained_mimic_multipliers_that_overflow_are_refused() {
    // Each multiplier is within range, their product is not: FK gave NaN link poses with Ok.
    let mut body = String::from("<robot name=\"r\"><link name=\"l0\"/>");
    for k in 1..=4 {
        body += &format!("<link name=\"l{k}\"/>");
    }
    body += "<joint name=\"j1\" type=\"revolute\"><parent link=\"l0\"/><child link=\"l1\"/>\
             <limit lower=\"-1\" upper=\"1\"/></joint>";
    for k in 2..=4 {
        body += &format!(
            "<joint name=\"j{k}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{k}\"/>\
             <mimic joint=\"j{}\" multiplier=\"90\"/></joint>",
            k - 1,
            k - 1
        );
    }
    body += "</robot>";
    let msg = load(&body).unwrap_err().to_string();
    assert!(
        msg.contains("mimic chain") && msg.contains("j3 -> j2 -> j1"),
        "{msg}"
    );
    // With multipliers of 1 the chain loads and its kinematics are finite.
    let one = body.replace("multiplier=\"90\"", "multiplier=\"1\"");
    let hand = load(&one).unwrap();
    assert!(hand
        .forward_kinematics(&[1.0])
        .unwrap()
        .iter()
        .all(|p| p.is_finite()));
    // A single multiplier of 1e38 is refused at its line.
    let single = body.replacen("multiplier=\"90\"", "multiplier=\"1e38\"", 1);
    let msg = load(&single).unwrap_err().to_string();
    assert!(
        msg.contains("'multiplier'") && msg.contains("beyond"),
        "{msg}"
    );
}

#[test]
fn a_huge_link_surface_is_refused_before_seconds_of_sampling() {
    // Found by the URDF fuzzer: a 1 m cylinder link sampled at 1 cm took 13 s (instrumented).
    let text =
        std::fs::read_to_string("tests/fuzz_corpus/urdf/found_timeout_big_cylinder.urdf").unwrap();
    let options = HandOptions {
        sample_spacing: 0.01,
        ..HandOptions::default()
    };
    let start = Instant::now();
    let msg = HandModel::from_urdf_str(Path::new("hand.urdf"), &text, &options)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("too fine") && msg.contains("hand.urdf#b"),
        "{msg}"
    );
    assert!(start.elapsed() < Duration::from_secs(2));
}
