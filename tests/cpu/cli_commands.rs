//! Tests: the `inhand` binary's `inspect` and `generate-assets` subcommands, run as a user
//! would run them (the built binary, parsing its output).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";
const MUSTARD: &str = "assets/third_party/ycb/mustard_bottle.obj";
const CRACKER: &str = "assets/third_party/ycb/cracker_box.obj";
const BUNDLED_HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const BOTTLE: &str = "assets/objects/bottle.obj";

fn inhand(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(args)
        .output()
        .expect("the inhand binary runs")
}

/// Runs `inspect --json`, asserts success and exactly one JSON object on stdout.
fn inspect_json(hand: &str, object: Option<&str>) -> Value {
    let mut args = vec!["inspect", "--json", "--hand", hand];
    if let Some(object) = object {
        args.extend(["--object", object]);
    }
    let out = inhand(&args);
    assert!(
        out.status.success(),
        "inspect {hand} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let value: Value = serde_json::from_str(&text).expect("stdout is exactly one JSON value");
    assert!(value.is_object());
    value
}

fn array<'a>(v: &'a Value, key: &str) -> &'a Vec<Value> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no array '{key}' in {v}"))
}

/// Every link with geometry is closed, has triangles and samples; returns how many there are.
fn assert_link_meshes_closed(report: &Value) -> usize {
    let mut with_mesh = 0;
    for link in array(report, "links") {
        assert!(link["name"].is_string());
        if link["triangles"].as_u64().unwrap() == 0 {
            assert!(link["closed"].is_null(), "{link}");
            continue;
        }
        with_mesh += 1;
        assert_eq!(link["closed"], Value::Bool(true), "link not closed: {link}");
        assert!(link["samples"].as_u64().unwrap() > 0, "{link}");
        assert!(link["welded_vertices"].as_u64().unwrap() >= 4, "{link}");
    }
    with_mesh
}

fn count_kind(report: &Value, kind: &str) -> usize {
    array(report, "joints")
        .iter()
        .filter(|j| j["kind"] == kind)
        .count()
}

#[test]
fn inspect_allegro_and_mustard_bottle() {
    let report = inspect_json(ALLEGRO, Some(MUSTARD));
    assert_eq!(count_kind(&report, "revolute"), 16);
    assert_eq!(report["actuated_joints"], 16);
    for joint in array(&report, "joints") {
        if joint["kind"] == "revolute" {
            let (lo, hi) = (
                joint["lower"].as_f64().unwrap(),
                joint["upper"].as_f64().unwrap(),
            );
            assert!(lo < hi, "{joint}");
        }
    }
    // 4 fingers x 4 links + 4 tips + the base.
    assert_eq!(assert_link_meshes_closed(&report), 21);
    let object = &report["object"];
    assert_eq!(object["closed"], Value::Bool(true));
    assert!(object["triangles"].as_u64().unwrap() >= 16_000);
    // A ~10 x 6 x 19 cm squeeze bottle holds roughly half a litre.
    let volume = object["volume_m3"].as_f64().unwrap();
    assert!((4e-4..9e-4).contains(&volume), "mustard volume {volume} m³");
}

#[test]
fn inspect_cracker_box_reports_a_box_volume() {
    let report = inspect_json(ALLEGRO, Some(CRACKER));
    let object = &report["object"];
    assert_eq!(object["closed"], Value::Bool(true));
    // Cracker box: about 6 x 16 x 21 cm.
    let volume = object["volume_m3"].as_f64().unwrap();
    assert!(
        (1.5e-3..2.6e-3).contains(&volume),
        "cracker box volume {volume} m³"
    );
}

#[test]
fn inspect_bundled_hand_and_bottle() {
    let report = inspect_json(BUNDLED_HAND, Some(BOTTLE));
    assert_eq!(report["hand"], "inhand_hand");
    assert_eq!(count_kind(&report, "revolute"), 16);
    assert_eq!(report["actuated_joints"], 13);
    let mimics = array(&report, "joints")
        .iter()
        .filter(|j| j["mimic"].is_string())
        .count();
    assert_eq!(mimics, 3);
    assert_eq!(
        assert_link_meshes_closed(&report),
        13,
        "palm + 4 digits x 3 phalanges"
    );
    let object = &report["object"];
    assert_eq!(object["closed"], Value::Bool(true));
    assert_eq!(object["open_edges"], 0);
    let volume = object["volume_m3"].as_f64().unwrap();
    assert!(
        (3.8e-4..4.8e-4).contains(&volume),
        "bottle volume {volume} m³"
    );
    assert!(array(&report, "sensors").len() == 4);
}

#[test]
fn inspect_reports_an_open_object_and_infinite_limits_as_null() {
    let dir = std::env::temp_dir().join(format!("inhand_cli_inspect_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("wheel.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="wheel">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.02"/></geometry></visual></link>
  <link name="wheel"><visual><geometry><cylinder radius="0.03" length="0.01"/></geometry></visual></link>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="wheel"/><axis xyz="0 0 1"/>
  </joint>
</robot>"#,
    )
    .unwrap();
    // An open box: a cube missing its top face (two triangles).
    let open = dir.join("open_box.obj");
    std::fs::write(
        &open,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
         f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
    )
    .unwrap();
    // Reported in full, then refused as the tracker would (exit status 2, issue 25).
    let out = inhand(&[
        "inspect",
        "--json",
        "--hand",
        urdf.to_str().unwrap(),
        "--object",
        open.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("hole"));
    let report: Value = serde_json::from_slice(&out.stdout).expect("the report still comes");
    let spin = &array(&report, "joints")[0];
    assert_eq!(spin["kind"], "continuous");
    assert!(spin["lower"].is_null() && spin["upper"].is_null(), "{spin}");
    let object = &report["object"];
    assert_eq!(object["closed"], Value::Bool(false));
    assert_eq!(object["open_edges"], 4);
    assert_eq!(object["triangles"], 10);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn inspect_tables_name_links_and_joints() {
    let out = inhand(&["inspect", "--hand", BUNDLED_HAND, "--object", BOTTLE]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "palm",
        "thumb_distal",
        "ring_dip",
        "index_pip",
        "bottle.obj",
    ] {
        assert!(text.contains(needle), "table lacks {needle}:\n{text}");
    }
}

#[test]
fn inspect_missing_files_fail_and_name_them() {
    let out = inhand(&["inspect", "--hand", "no/such/hand.urdf"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no/such/hand.urdf"), "{stderr}");
    assert!(out.stdout.is_empty());

    let out = inhand(&[
        "inspect",
        "--hand",
        BUNDLED_HAND,
        "--object",
        "missing_object.obj",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("missing_object.obj"), "{stderr}");

    let out = inhand(&["inspect", "--hand", BUNDLED_HAND, "--spacing", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--spacing"));
}

#[test]
fn generate_assets_writes_the_bundled_files() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("inhand_cli_generate_{}", std::process::id()));
    let out = inhand(&["generate-assets", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in inhand::assets_gen::bundled_files() {
        let written = std::fs::read_to_string(dir.join(&file.relative_path)).unwrap();
        assert!(written == file.contents, "{} differs", file.relative_path);
    }
    assert!(Path::new(&dir)
        .join(inhand::assets_gen::HAND_URDF)
        .is_file());
    std::fs::remove_dir_all(&dir).ok();
}

/// `bench --step` on a tiny cloud: one row per case with all six phases, a weighing and (in
/// the held grasp) a prediction that took time, no device wait on the CPU, and the median
/// step no shorter than its longest phase; a backend the tracker cannot step is refused.
#[test]
fn bench_step_reports_every_phase() {
    let out = inhand(&[
        "bench",
        "--step",
        "--particles",
        "40",
        "--steps",
        "2",
        "--warmup",
        "1",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let rows = array(&report, "results");
    let cases: Vec<&str> = rows.iter().map(|r| r["case"].as_str().unwrap()).collect();
    assert_eq!(cases, ["converged", "wide"]);
    for row in rows {
        let phases = array(row, "phases");
        let names: Vec<&str> = phases.iter().map(|p| p[0].as_str().unwrap()).collect();
        assert_eq!(
            names,
            [
                "kinematics",
                "prediction",
                "process-noise",
                "weighing",
                "estimate",
                "resampling"
            ]
        );
        let seconds = |name: &str| {
            phases
                .iter()
                .find(|p| p[0] == name)
                .and_then(|p| p[1].as_f64())
                .unwrap()
        };
        assert!(seconds("weighing") > 0.0, "{row}");
        if row["case"] == "converged" {
            assert!(seconds("prediction") > 0.0, "{row}");
        }
        assert_eq!(row["device_wait_seconds"].as_f64(), Some(0.0));
        let step = row["step_seconds"].as_f64().unwrap();
        assert!(step >= seconds("weighing"), "{row}");
        assert_eq!(row["host_seconds"].as_f64(), Some(step));
    }
    let refused = inhand(&["bench", "--step", "--backends", "parry"]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--backends"));
}
