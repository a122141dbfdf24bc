//! Meshes as scanned (issue 25): self-intersections within `--mesh-tolerance-mm` accepted
//! with a warning and recorded, deeper ones refused with their depth and segment; open meshes
//! refused naming the hole; thin solids (mean thickness, knife edges) refused; every real
//! mesh still loads; `inspect` exits non-zero for what the tracker refuses.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::{MeshOptions, ObjectModel, MIN_EDGE_ANGLE_RAD, MIN_THICKNESS_M};
use inhand::Pose;

use super::temp_path;

/// Two 40 mm cubes, the second at the first's (+x, +y, +z) corner, overlapping it by
/// `overlap` (metres per axis): a crossing of the surface with itself of known size, as a
/// scan that fused two sheets makes. Two pieces, 24 triangles.
fn overlapping_cubes(overlap: Vec3) -> TriMesh {
    let side = 0.04;
    let half = Vec3::splat(side / 2.0);
    let mut mesh = TriMesh::cuboid(half);
    let second = TriMesh::cuboid(half).transformed(
        &Pose::from_translation(Vec3::splat(side) - overlap),
        Vec3::ONE,
    );
    mesh.merge(&second);
    mesh.name = format!("two cubes overlapping by {overlap} m");
    mesh
}

/// A tetrahedron on an equilateral base of side `base` (metres) with its apex `height` above
/// the base's centroid: a sliver when `height` is small.
fn sliver(base: f32, height: f32) -> TriMesh {
    let positions = vec![
        Vec3::ZERO,
        Vec3::new(base, 0.0, 0.0),
        Vec3::new(base / 2.0, base * 0.866_025_4, 0.0),
        Vec3::new(base / 2.0, base * 0.288_675_1, height),
    ];
    TriMesh {
        name: format!("sliver {base} m x {height} m"),
        positions,
        triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
    }
}

/// `mesh` written as OBJ to a fresh temp file.
fn write_obj(name: &str, mesh: &TriMesh) -> PathBuf {
    let path = temp_path(name);
    mesh.write_obj(&path).unwrap();
    path
}

fn tolerance_mm(mm: f64) -> MeshOptions {
    MeshOptions::from_tolerance_mm("--mesh-tolerance-mm", mm).unwrap()
}

/// The crossing of the YCB mug (6 µm deep along a 28 µm segment) loads, with the
/// self-intersection recorded as accepted; today's main refused it ("intersects itself").
#[test]
fn a_tiny_crossing_loads_with_the_intersection_recorded() {
    let mesh = overlapping_cubes(Vec3::new(6e-6, 28e-6, 6e-6));
    let object = ObjectModel::from_mesh_with(mesh.clone(), &MeshOptions::default())
        .expect("a 6 µm crossing is within the default 0.05 mm");
    let found = object.self_intersection.expect("recorded on the object");
    assert!(found.accepted);
    assert!(found.pairs >= 2, "{found:?}");
    // The deepest corner behind the other's plane is the 28 µm overlap along y: the cube's
    // end faces cross there; its segment is one of the 6 µm edges of the overlap.
    assert!((found.depth_m - 28e-6).abs() < 0.5e-6, "{found:?}");
    let segment = found.segment_m.expect("a crossing has a segment");
    assert!((segment - 6e-6).abs() < 0.5e-6, "{found:?}");
    // The strict test of before still sees it, and so does the tolerance 0.
    assert!(mesh
        .weld(DEFAULT_WELD_TOLERANCE)
        .find_self_intersection()
        .is_some());
    assert!(ObjectModel::from_mesh_with(mesh, &tolerance_mm(0.0)).is_err());
}

/// Deeper than the tolerance: refused naming the triangles, the depth and the segment; the
/// same mesh loads once the tolerance covers it, and a 1 mm crossing is refused by default.
#[test]
fn deeper_crossings_are_refused_with_depth_and_segment() {
    let small = overlapping_cubes(Vec3::new(6e-6, 28e-6, 6e-6));
    let message = ObjectModel::from_mesh_with(small.clone(), &tolerance_mm(0.02))
        .unwrap_err()
        .to_string();
    assert!(message.contains("intersects itself"), "{message}");
    assert!(message.contains("28.0 µm deep"), "{message}");
    assert!(message.contains("segment"), "{message}");
    assert!(message.contains("20.0 µm tolerance"), "{message}");
    assert!(ObjectModel::from_mesh_with(small, &tolerance_mm(0.03)).is_ok());

    let deep = overlapping_cubes(Vec3::new(1e-3, 28e-6, 1e-3));
    let message = ObjectModel::from_mesh_with(deep, &MeshOptions::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("intersects itself"), "{message}");
    assert!(message.contains("1000.0 µm deep"), "{message}");
    let triangles = regex_triangles(&message);
    assert_eq!(triangles.len(), 2, "{message}");
}

/// The two triangle indices an intersection error names ("triangles A [..] and B [..]").
fn regex_triangles(message: &str) -> Vec<usize> {
    let rest = &message[message.find("triangles ").unwrap() + "triangles ".len()..];
    let first: String = rest.chars().take_while(char::is_ascii_digit).collect();
    let after = &rest[rest.find(" and ").unwrap() + 5..];
    let second: String = after.chars().take_while(char::is_ascii_digit).collect();
    [first, second]
        .iter()
        .filter_map(|s| s.parse().ok())
        .collect()
}

/// The tolerance must be finite and within 0..=1 mm.
#[test]
fn the_tolerance_is_checked() {
    for bad in [-0.01, 1.5, f64::NAN, f64::INFINITY] {
        let err = MeshOptions::from_tolerance_mm("--mesh-tolerance-mm", bad).unwrap_err();
        assert!(err.to_string().contains("--mesh-tolerance-mm"), "{err}");
    }
    assert_eq!(
        MeshOptions::default(),
        MeshOptions::from_tolerance_mm("x", 0.05).unwrap()
    );
}

/// An open mesh is refused naming the hole: how many, where, how wide, its vertices.
#[test]
fn an_open_mesh_is_refused_naming_the_hole() {
    let mut open = TriMesh::cuboid(Vec3::splat(0.02));
    open.name = "box with a missing triangle".into();
    open.triangles.remove(3);
    let message = ObjectModel::from_mesh(open).unwrap_err().to_string();
    assert!(message.contains("3 open"), "{message}");
    assert!(
        message.contains("1 hole: the first is bounded by 3 edges around"),
        "{message}"
    );
    assert!(message.contains("mm across"), "{message}");
    // Two holes in two places.
    let mut two = TriMesh::cuboid(Vec3::splat(0.02));
    two.triangles.remove(11);
    two.triangles.remove(0);
    let message = ObjectModel::from_mesh(two).unwrap_err().to_string();
    assert!(message.contains("holes: the first"), "{message}");
}

/// The 100 nm sliver (the backends disagreed on it by 70 mm) is refused as too thin; the
/// 20 µm sliver on a 40 mm base, on which `inhand crosscheck` finds the backends agreeing,
/// loads; the same 20 µm on a 200 mm base, where the crosscheck finds them 125 mm apart, is
/// refused for its knife edge.
#[test]
fn thin_slivers_are_refused_and_the_crosschecked_ones_load() {
    let message = ObjectModel::from_mesh(sliver(0.04, 1e-7))
        .unwrap_err()
        .to_string();
    assert!(message.contains("too thin"), "{message}");
    assert!(message.contains("0.033 µm thick on average"), "{message}");

    let fine = ObjectModel::from_mesh(sliver(0.04, 20e-6)).expect("20 µm on 40 mm loads");
    assert!(fine.mesh.sharpest_edge().unwrap().angle_rad > MIN_EDGE_ANGLE_RAD);

    let message = ObjectModel::from_mesh(sliver(0.2, 20e-6))
        .unwrap_err()
        .to_string();
    assert!(message.contains("knife edge"), "{message}");
    assert!(message.contains("0.346 mrad"), "{message}");
}

/// A closed slab thinner than the floor is refused, one just above it loads.
#[test]
fn a_thin_slab_is_refused_by_its_mean_thickness() {
    let slab = |t: f32| TriMesh::cuboid(Vec3::new(0.02, 0.02, t / 2.0));
    let message = ObjectModel::from_mesh(slab(3e-6)).unwrap_err().to_string();
    assert!(message.contains("thick on average"), "{message}");
    assert!(ObjectModel::from_mesh(slab(6e-6)).is_ok());
    let thin = slab(3e-6).thinnest_component().unwrap();
    assert!((thin.thickness_m - 3e-6).abs() < 0.01e-6, "{thin:?}");
    assert_eq!(thin.triangles, 12);
}

/// Every mesh of `dir` (recursively), OBJ or STL.
fn meshes_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            found.extend(meshes_under(&path));
        } else if path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("obj") || e.eq_ignore_ascii_case("stl"))
        {
            found.push(path);
        }
    }
    found.sort();
    found
}

/// Every object (bundled and third-party: the YCB and Allegro copies are those of the shared
/// data folder, byte for byte) loads as before, with
/// no self-intersection at all; every hand link mesh, welded, passes the thickness rules
/// with a margin; the thinnest piece and sharpest edge of each are printed.
#[test]
fn every_real_mesh_passes_the_thickness_rules() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut objects = meshes_under(&root.join("assets/objects"));
    objects.extend(meshes_under(&root.join("assets/third_party/ycb")));
    let mut links = meshes_under(&root.join("assets/hands"));
    links.extend(meshes_under(&root.join("assets/third_party/allegro_hand")));
    assert!(
        objects.len() >= 5 && links.len() >= 24,
        "{objects:?} {links:?}"
    );
    for path in &objects {
        let object = ObjectModel::load(path, Vec3::ONE).unwrap();
        assert!(object.self_intersection.is_none(), "{}", path.display());
    }
    for path in objects.iter().chain(&links) {
        let mesh = TriMesh::load(path, Vec3::ONE)
            .unwrap()
            .weld(DEFAULT_WELD_TOLERANCE);
        let thin = mesh.thinnest_component().unwrap();
        let sharp = mesh.sharpest_edge().unwrap();
        println!(
            "{}: thinnest piece {:.1} µm ({} triangles), sharpest edge {:.1} mrad",
            path.display(),
            thin.thickness_m * 1e6,
            thin.triangles,
            sharp.angle_rad * 1e3
        );
        assert!(
            thin.thickness_m > 10.0 * MIN_THICKNESS_M,
            "{}: {thin:?}",
            path.display()
        );
        assert!(
            sharp.angle_rad > 2.0 * MIN_EDGE_ANGLE_RAD,
            "{}: {sharp:?}",
            path.display()
        );
    }
}

/// Runs `inhand inspect` on `object` with `extra` flags: (exit code, stdout JSON, stderr).
fn inspect(object: &Path, extra: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .arg("inspect")
        .arg("--hand")
        .arg(root.join("assets/hands/inhand_hand/inhand_hand.urdf"))
        .arg("--object")
        .arg(object)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (
        out.status.code(),
        json,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `inspect --json` reports the self-intersection (`{triangles, depth_mm, segment_mm,
/// accepted, pairs}`, `null` when none) and exits 2 with the tracker's error for an object
/// the tracker refuses: a deep crossing, an open mesh, a sliver, and the tiny crossing at
/// `--mesh-tolerance-mm 0`.
#[test]
fn inspect_reports_and_fails_as_the_tracker_would() {
    let tiny = write_obj("tiny.obj", &overlapping_cubes(Vec3::new(6e-6, 28e-6, 6e-6)));
    let (code, json, stderr) = inspect(&tiny, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    let found = &json["object"]["self_intersection"];
    assert_eq!(found["accepted"], true, "{json}");
    assert_eq!(found["triangles"].as_array().unwrap().len(), 2);
    let depth = found["depth_mm"].as_f64().unwrap();
    assert!((depth - 0.028).abs() < 0.001, "{found}");
    assert!(json["object"]["refused"].is_null());
    assert!(
        stderr.contains("warning:") && stderr.contains("accepted"),
        "{stderr}"
    );

    let (code, json, stderr) = inspect(&tiny, &["--mesh-tolerance-mm", "0"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(json["object"]["self_intersection"]["accepted"], false);
    assert!(stderr.contains("intersects itself"), "{stderr}");

    let bottle = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/objects/bottle.obj");
    let (code, json, _) = inspect(&bottle, &[]);
    assert_eq!(code, Some(0));
    assert!(json["object"]["self_intersection"].is_null(), "{json}");

    let mut open = TriMesh::cuboid(Vec3::splat(0.02));
    open.triangles.pop();
    let sliver_path = write_obj("sliver.obj", &sliver(0.04, 1e-7));
    for (path, says) in [
        (write_obj("open.obj", &open), "hole"),
        (sliver_path, "too thin"),
    ] {
        let (code, json, stderr) = inspect(&path, &[]);
        assert_eq!(code, Some(2), "{stderr}");
        assert!(stderr.contains(says), "{stderr}");
        // The report still comes, with the refusal in it.
        let refused = json["object"]["refused"].as_str().unwrap_or_default();
        assert!(refused.contains(says), "{json}");
    }
}

/// `--mesh-tolerance-mm` is on every command that takes `--object`, and reaches the loading:
/// at 0 the tiny crossing is refused before anything runs.
#[test]
fn every_command_taking_an_object_has_the_tolerance() {
    let bin = env!("CARGO_BIN_EXE_inhand");
    for command in [
        &["track"][..],
        &["simulate"],
        &["bench"],
        &["crosscheck"],
        &["inspect"],
        &["figures", "step-time"],
        &["figures", "cloud"],
    ] {
        let out = Command::new(bin)
            .args(command)
            .arg("--help")
            .output()
            .unwrap();
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains("--object"), "{command:?}: {help}");
        assert!(help.contains("--mesh-tolerance-mm"), "{command:?}: {help}");
    }
    let tiny = write_obj(
        "tiny_cli.obj",
        &overlapping_cubes(Vec3::new(6e-6, 28e-6, 6e-6)),
    );
    // track reads its input's first bytes (the format is told by content) before the models:
    // an empty JSON-lines file, so that the object is what refuses.
    let empty_input = temp_path("empty_input.jsonl");
    std::fs::write(&empty_input, "").unwrap();
    let empty_input = empty_input.to_str().unwrap();
    for command in [
        &["simulate", "--seconds", "0.1", "--particles", "10"][..],
        &[
            "bench",
            "--backends",
            "cpu",
            "--particles",
            "10",
            "--repetitions",
            "1",
        ],
        &["track", "--input", empty_input],
    ] {
        let out = Command::new(bin)
            .args(command)
            .arg("--object")
            .arg(&tiny)
            .args(["--mesh-tolerance-mm", "0"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command:?}: {stderr}");
        assert!(
            stderr.contains("intersects itself"),
            "{command:?}: {stderr}"
        );
    }
}
