//! Hostile meshes: concave, non-planar and self-crossing OBJ faces, self-intersecting solids,
//! meshes far from their origin, and every model in assets/ accepted by the validator.

use std::f32::consts::TAU;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use inhand::distance::DistanceField;
use inhand::limits::MAX_FACE_VERTICES;
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::ObjectModel;
use inhand::Pose;

use super::temp_dir;

/// A star polygon of `points` tips (radius 40 mm, notches at 15 mm), starting at a tip (a
/// fan from it crosses the notches).
fn star(points: usize) -> Vec<Vec3> {
    (0..2 * points)
        .map(|k| {
            let r = if k % 2 == 0 { 0.04 } else { 0.015 };
            let a = k as f32 * TAU / (2 * points) as f32;
            Vec3::new(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

/// OBJ text of a prism `height` tall over `polygon` (counter-clockwise seen from +z): the
/// caps as single faces, the sides as quads.
fn prism_obj(polygon: &[Vec3], height: f32) -> String {
    let n = polygon.len();
    let mut s = String::new();
    for p in polygon {
        s += &format!("v {} {} 0\n", p.x, p.y);
    }
    for p in polygon {
        s += &format!("v {} {} {height}\n", p.x, p.y);
    }
    s += "f";
    for k in 0..n {
        s += &format!(" {}", n + k + 1);
    }
    s += "\nf";
    for k in (0..n).rev() {
        s += &format!(" {}", k + 1);
    }
    s += "\n";
    for k in 0..n {
        let j = (k + 1) % n;
        s += &format!("f {} {} {} {}\n", k + 1, j + 1, n + j + 1, n + k + 1);
    }
    s
}

fn write(name: &str, text: &str) -> PathBuf {
    let path = temp_dir("mesh").join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Area of a simple polygon (shoelace).
fn polygon_area(p: &[Vec3]) -> f32 {
    (0..p.len())
        .map(|k| p[k].x * p[(k + 1) % p.len()].y - p[(k + 1) % p.len()].x * p[k].y)
        .sum::<f32>()
        * 0.5
}

/// Unsigned area of the triangles whose corners all lie at height `z`.
fn cap_area(mesh: &TriMesh, z: f32) -> f32 {
    mesh.triangles
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .filter(|c| c.iter().all(|p| (p.z - z).abs() < 1e-7))
        .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length())
        .sum()
}

#[test]
fn concave_obj_faces_are_ear_clipped_not_fanned_into_overlaps() {
    let polygon = star(5);
    let path = write("star.obj", &prism_obj(&polygon, 0.02));
    let object = ObjectModel::load(&path, Vec3::ONE).unwrap();
    let area = polygon_area(&polygon);
    // Non-overlapping triangles cover the cap exactly once.
    let top = cap_area(&object.mesh, 0.02);
    assert!((top / area - 1.0).abs() < 1e-4, "cap {top} vs star {area}");
    assert!((object.report.signed_volume as f32 / (area * 0.02) - 1.0).abs() < 1e-4);
    // The fan from the first vertex (a tip) covers more than the star: overlapping
    // triangles, which the validator refuses.
    let mut fanned = object.mesh.clone();
    let n = polygon.len() as u32;
    let top_index = |k: u32| {
        let p = Vec3::new(polygon[k as usize].x, polygon[k as usize].y, 0.02);
        fanned.positions.iter().position(|q| *q == p).unwrap() as u32
    };
    let fan: Vec<[u32; 3]> = (1..n - 1)
        .map(|k| [top_index(0), top_index(k), top_index(k + 1)])
        .collect();
    fanned.triangles.retain(|t| {
        !t.iter()
            .all(|&i| (object.mesh.positions[i as usize].z - 0.02).abs() < 1e-7)
    });
    fanned.triangles.extend(fan);
    let report = fanned.validate();
    assert!(
        report.closed() && report.inconsistent_edges == 0,
        "{report:?}"
    );
    assert!(cap_area(&fanned, 0.02) > 1.01 * area);
    assert!(
        report.self_intersection.is_some(),
        "the fan must be refused"
    );
    // And the distances of the accepted mesh have the right sign: inside at the centre and
    // in a tip, outside in a notch (the defect reported +23 mm outside as -23 mm).
    let field = DistanceField::build(&object, 0.012).unwrap();
    let at = |radius: f32, angle: f32| Vec3::new(radius * angle.cos(), radius * angle.sin(), 0.01);
    assert!(field.signed_distance(at(0.0, 0.0)) < -0.005);
    assert!(field.signed_distance(at(0.03, 0.0)) < 0.0, "in a tip");
    assert!(
        field.signed_distance(at(0.03, TAU / 10.0)) > 0.001,
        "in a notch"
    );
}

#[test]
fn non_planar_and_self_crossing_obj_faces_are_refused_with_their_line() {
    let bent = "v 0 0 0\nv 1 0 0\nv 1 1 0.2\nv 0 1 0\nf 1 2 3 4\n";
    let msg = TriMesh::load(&write("bent.obj", bent), Vec3::splat(0.01))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("bent.obj:5:") && msg.contains("not planar"),
        "{msg}"
    );
    let bowtie = "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n";
    let msg = TriMesh::load(&write("bowtie.obj", bowtie), Vec3::splat(0.01))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("bowtie.obj:5:") && msg.contains("not a simple polygon"),
        "{msg}"
    );
    // A planar convex quad becomes the fan (0, 1, 2), (0, 2, 3) as before.
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let mesh = TriMesh::load(&write("quad.obj", quad), Vec3::splat(0.01)).unwrap();
    assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn huge_obj_faces_are_refused_and_the_largest_allowed_is_fast() {
    let mut big = String::new();
    let n = MAX_FACE_VERTICES + 1;
    for k in 0..n {
        let a = k as f32 * TAU / n as f32;
        big += &format!("v {} {} 0\n", a.cos(), a.sin());
    }
    big += "f";
    for k in 1..=n {
        big += &format!(" {k}");
    }
    let msg = TriMesh::load(&write("huge.obj", &big), Vec3::splat(0.01))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("more than 1024 vertices"), "{msg}");
    // The largest face accepted, a star (half its corners reflex), triangulates at once.
    let polygon = star(MAX_FACE_VERTICES / 2);
    let start = Instant::now();
    let mesh = TriMesh::load(&write("bigstar.obj", &prism_obj(&polygon, 0.02)), Vec3::ONE).unwrap();
    let seconds = start.elapsed().as_secs_f32();
    assert!(seconds < 10.0, "{seconds} s");
    let top = cap_area(&mesh, 0.02);
    assert!((top / polygon_area(&polygon) - 1.0).abs() < 1e-3);
}

/// A closed, outward cube mesh of edge `e` with its minimum corner at `at`.
fn cube(at: Vec3, e: f32) -> TriMesh {
    TriMesh::cuboid(Vec3::splat(e / 2.0))
        .transformed(&Pose::from_translation(at + e / 2.0), Vec3::ONE)
}

#[test]
fn self_intersecting_meshes_are_refused_naming_two_triangles() {
    // Two closed cubes that overlap: closed, consistent, positive volume, and wrong.
    let mut two = cube(Vec3::ZERO, 0.02);
    two.merge(&cube(Vec3::splat(0.01), 0.02));
    two.name = "two cubes".into();
    let report = two.weld(DEFAULT_WELD_TOLERANCE).validate();
    assert!(report.closed() && report.inconsistent_edges == 0 && report.signed_volume > 0.0);
    let [a, b] = report
        .self_intersection
        .expect("overlapping cubes intersect");
    assert!(a < 12 && b >= 12, "one triangle of each cube: {a}, {b}");
    let msg = ObjectModel::from_mesh(two).unwrap_err().to_string();
    assert!(
        msg.contains("two cubes")
            && msg.contains(&format!("triangles {a} "))
            && msg.contains("intersects itself"),
        "{msg}"
    );
    // Side by side, touching along a face but not crossing: accepted as two solids.
    let mut apart = cube(Vec3::ZERO, 0.02);
    apart.merge(&cube(Vec3::new(0.03, 0.0, 0.0), 0.02));
    assert!(apart.validate().self_intersection.is_none());
    // A corner pushed through the opposite faces folds the surface over itself.
    let mut folded = cube(Vec3::ZERO, 0.02).weld(DEFAULT_WELD_TOLERANCE);
    let corner = folded
        .positions
        .iter()
        .position(|p| *p == Vec3::splat(0.02))
        .unwrap();
    folded.positions[corner] = Vec3::new(-0.005, 0.01, 0.012);
    assert!(folded.validate().self_intersection.is_some());
    // A tetrahedron and a flat fold of two triangles on one edge.
    let flat = TriMesh {
        name: "fold".into(),
        positions: vec![
            Vec3::ZERO,
            Vec3::new(0.01, 0.0, 0.0),
            Vec3::new(0.0, 0.01, 0.0),
            Vec3::new(0.002, 0.005, 0.0),
        ],
        triangles: vec![[0, 1, 2], [1, 0, 3]],
    };
    assert_eq!(flat.find_self_intersection(), Some([0, 1]));
}

/// Every mesh file under `dir`, recursively.
fn meshes_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            meshes_under(&path, out);
        } else if path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "obj" | "stl"))
        {
            out.push(path);
        }
    }
}

#[test]
fn every_mesh_in_assets_is_free_of_self_intersections() {
    let mut paths = Vec::new();
    meshes_under(Path::new("assets"), &mut paths);
    assert!(paths.len() >= 25, "{paths:?}");
    let mut triangles = 0;
    let start = Instant::now();
    for path in &paths {
        let mesh = TriMesh::load(path, Vec3::ONE)
            .unwrap()
            .weld(DEFAULT_WELD_TOLERANCE);
        triangles += mesh.triangles.len();
        assert_eq!(mesh.find_self_intersection(), None, "{}", path.display());
    }
    eprintln!(
        "{} meshes, {triangles} triangles checked in {:.2} s",
        paths.len(),
        start.elapsed().as_secs_f32()
    );
}

#[test]
fn an_empty_welded_mesh_is_not_closed_and_a_far_mesh_is_out_of_range() {
    let path = write("collapsed.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n");
    let mesh = TriMesh::load(&path, Vec3::ONE)
        .unwrap()
        .weld(DEFAULT_WELD_TOLERANCE);
    assert_eq!(mesh.triangles.len(), 0);
    assert!(
        !mesh.validate().closed(),
        "0 triangles are not a closed surface"
    );
    let (code, out, err) = super::inhand(&[
        "inspect",
        "--hand",
        "assets/hands/inhand_hand/inhand_hand.urdf",
        "--object",
        path.to_str().unwrap(),
    ]);
    // Reported, then refused as the tracker would (exit status 2, issue 25).
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no triangles left"), "{err}");
    assert!(out.contains("closed: NO"), "{out}");
    // The bottle 10 km from its origin: refused as out of range, not called non-manifold.
    let bottle = TriMesh::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let far = bottle.transformed(&Pose::from_translation(Vec3::new(1e4, 0.0, 0.0)), Vec3::ONE);
    let far_path = temp_dir("far").join("far.obj");
    far.write_obj(&far_path).unwrap();
    let msg = ObjectModel::load(&far_path, Vec3::ONE)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("beyond the 100 m") && msg.contains("far.obj"),
        "{msg}"
    );
}
