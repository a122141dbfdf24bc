//! JSON-lines input: every error names the line and the field; held joints, the palm kept
//! from the previous line, numeric tactile readings, blank lines.

use inhand::io::{JsonLinesDecoder, JsonLinesOptions};
use serde_json::{json, Value};

use super::bundled_hand;

fn decoder(hold_missing: bool) -> JsonLinesDecoder {
    JsonLinesDecoder::new(
        &bundled_hand(),
        "stdin",
        JsonLinesOptions {
            hold_missing,
            tactile_threshold: 0.5,
        },
    )
}

/// A valid line at time `t`: every actuated joint at 0.2 rad.
fn line(t: f64) -> Value {
    let hand = bundled_hand();
    let joints: serde_json::Map<String, Value> = hand
        .joint_names()
        .iter()
        .map(|n| (n.to_string(), json!(0.2)))
        .collect();
    json!({"t": t, "joints": joints, "palm": {"p": [0.1, 0.2, 0.3], "q": [0, 0, 0, 1]}})
}

fn with(mut v: Value, path: &[&str], value: Value) -> Value {
    let mut at = &mut v;
    for key in &path[..path.len() - 1] {
        at = at.get_mut(*key).unwrap();
    }
    at[path[path.len() - 1]] = value;
    v
}

fn without(mut v: Value, path: &[&str]) -> Value {
    let mut at = &mut v;
    for key in &path[..path.len() - 1] {
        at = at.get_mut(*key).unwrap();
    }
    at.as_object_mut().unwrap().remove(path[path.len() - 1]);
    v
}

/// The error of `text` as line 7, after a committed line at t = 1.
fn error(text: &str) -> String {
    let mut d = decoder(false);
    let first = d.decode(6, &line(1.0).to_string()).unwrap().unwrap();
    d.commit(first);
    d.decode(7, text).unwrap_err().to_string()
}

fn assert_error(text: &str, field: &str, words: &str) {
    let e = error(text);
    let at = if field.is_empty() {
        "stdin:7: ".to_owned()
    } else {
        format!("stdin:7: field '{field}': ")
    };
    assert!(e.starts_with(&at), "'{e}' should start with '{at}'");
    assert!(e.contains(words), "'{e}' should say '{words}'");
}

#[test]
fn every_bad_line_names_its_line_and_field() {
    let ok = line(2.0);
    assert_error("{\"t\": 2.0, \"joints\": ", "", "malformed JSON");
    assert_error("[1, 2]", "", "expected a JSON object, got an array");
    assert_error(
        &with(ok.clone(), &["joint"], json!({})).to_string(),
        "joint",
        "unknown field",
    );
    assert_error(&without(ok.clone(), &["t"]).to_string(), "t", "is missing");
    assert_error(
        &with(ok.clone(), &["t"], json!("NaN")).to_string(),
        "t",
        "expected a number",
    );
    assert_error(
        &with(ok.clone(), &["t"], json!(null)).to_string(),
        "t",
        "got null",
    );
    assert_error(
        &line(0.5).to_string(),
        "t",
        "time went back: 0.5 s after 1 s",
    );
    assert_error(
        &without(ok.clone(), &["joints"]).to_string(),
        "joints",
        "is missing",
    );
    assert_error(
        &with(ok.clone(), &["joints", "wrist"], json!(0.1)).to_string(),
        "joints.wrist",
        "is not a joint of the hand (actuated joints: thumb_abd",
    );
    assert_error(
        &with(ok.clone(), &["joints", "index_dip"], json!(0.1)).to_string(),
        "joints.index_dip",
        "is a mimic joint",
    );
    assert_error(
        &with(ok.clone(), &["joints", "thumb_mcp"], json!("0.1")).to_string(),
        "joints.thumb_mcp",
        "expected a number",
    );
    assert_error(
        &without(ok.clone(), &["joints", "ring_mcp"]).to_string(),
        "joints",
        "missing actuated joints: ring_mcp",
    );
    assert_error(
        &with(ok.clone(), &["joints", "thumb_mcp"], json!(1e300)).to_string(),
        "joints.thumb_mcp",
        "does not fit a 32-bit float",
    );
    assert_error(
        &with(ok.clone(), &["palm", "q"], json!([0, 0, 0, 2])).to_string(),
        "palm.q",
        "norm 2",
    );
    assert_error(
        &with(ok.clone(), &["palm", "p"], json!([0, 0])).to_string(),
        "palm.p",
        "an array of 3 numbers",
    );
    assert_error(
        &with(ok.clone(), &["palm", "r"], json!(1)).to_string(),
        "palm.r",
        "unknown field",
    );
    assert_error(
        &with(ok.clone(), &["tactile"], json!({"thumb": true})).to_string(),
        "tactile.thumb",
        "is not a tactile sensor of the hand (sensors: thumb_distal",
    );
    assert_error(
        &with(ok.clone(), &["tactile"], json!({"thumb_distal": "yes"})).to_string(),
        "tactile.thumb_distal",
        "true/false or a force",
    );
    assert_error(
        &with(ok, &["truth"], json!({"p": [0, 0, 0]})).to_string(),
        "truth.q",
        "is missing",
    );
}

#[test]
fn state_carries_over_committed_lines_only() {
    let mut d = decoder(true);
    assert!(
        d.decode(1, "   ").unwrap().is_none(),
        "blank lines are skipped"
    );
    let first = d.decode(2, &line(0.0).to_string()).unwrap().unwrap();
    let first = d.commit(first);
    assert_eq!(first.line, Some(2));
    assert_eq!(first.palm_world.translation, glam::Vec3::new(0.1, 0.2, 0.3));
    // No palm, one joint missing, tactile as a force: the palm and the joint are kept.
    let next = without(without(line(0.05), &["palm"]), &["joints", "thumb_abd"]);
    let next = with(next, &["joints", "thumb_mcp"], json!(0.7));
    let next = with(
        next,
        &["tactile"],
        json!({"thumb_distal": 0.6, "index_distal": 0.4}),
    );
    let decoded = d.decode(3, &next.to_string()).unwrap().unwrap();
    let r = &decoded.reading;
    assert_eq!(r.palm_world, first.palm_world);
    assert_eq!((r.joints[0], r.joints[1]), (0.2, 0.7));
    assert!(r.tactile["thumb_distal"] && !r.tactile["index_distal"]);
    assert_eq!(r.stamp_ns, 50_000_000);
    // Not committed: an earlier time than 0.05 s is still fine.
    assert!(d.decode(4, &line(0.01).to_string()).is_ok());
    d.commit(decoded);
    let e = d
        .decode(5, &line(0.01).to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("time went back"), "{e}");
    // Without holding, a joint never given is an error, not a silent 0.
    let strict = decoder(false);
    let e = strict
        .decode(1, &without(line(0.0), &["joints", "thumb_abd"]).to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing actuated joints: thumb_abd"), "{e}");
}

#[test]
fn prefixed_joint_names_fail_at_the_first_line_naming_the_prefix_unless_renamed() {
    // Issue 25, defect 3 for a stream: the names carry `rh_`.
    let hand = bundled_hand();
    let names = hand.joint_names();
    let prefixed: serde_json::Map<String, Value> = names
        .iter()
        .map(|n| (format!("rh_{n}"), json!(0.2)))
        .collect();
    let text = json!({"t": 0.0, "joints": prefixed}).to_string();
    for hold in [false, true] {
        let e = decoder(hold).decode(1, &text).unwrap_err().to_string();
        assert!(
            e.starts_with("stdin:1: field 'joints.rh_")
                && e.contains("is not a joint of the hand")
                && e.contains("prefix 'rh_'")
                && e.contains("--joint-prefix rh_"),
            "{e}"
        );
    }
    let strip = inhand::io::reading::JointRenames {
        prefix: Some("rh_".into()),
        ..Default::default()
    };
    let renamed = decoder(false).with_renames(strip.clone());
    let decoded = renamed.decode(1, &text).unwrap().unwrap();
    assert_eq!(decoded.reading.joints, vec![0.2f32; names.len()]);
    // A joint that the first line lacks: an error there, unless held.
    let mut short = prefixed.clone();
    short.remove("rh_thumb_abd");
    let text = json!({"t": 0.0, "joints": short}).to_string();
    let e = renamed.decode(1, &text).unwrap_err().to_string();
    assert!(
        e.starts_with("stdin:1: field 'joints'") && e.contains("thumb_abd"),
        "{e}"
    );
    let held = decoder(true).with_renames(strip).decode(1, &text);
    assert!(held.unwrap().is_some());
}
