//! Tests: mesh. Loading (OBJ, STL ASCII and binary) and every malformed-file refusal naming the
//! file and cause; welding; validation counts; pseudo-normals; surface sampling guarantees;
//! primitives against analytic volumes; the real Allegro and YCB models; ObjectModel refusals.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{Quat, Vec3};
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::ObjectModel;
use inhand::{Error, Pose};

const ALLEGRO_VISUAL: &str = "../shared/data/hands/allegro_hand/meshes/visual";
const YCB: &str = "../shared/data/objects";

/// A fresh file path in a per-process temp folder; `name` keeps its extension.
fn temp_path(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!("inhand_mesh_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!("{n}_{name}"))
}

/// Writes `bytes` to a fresh temp file called (…)`name`.
fn write_temp(name: &str, bytes: &[u8]) -> PathBuf {
    let path = temp_path(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Loads `path` at unit scale expecting a MeshFormat error; returns (line, message).
fn format_error(path: &Path) -> (Option<usize>, String) {
    match TriMesh::load(path, Vec3::ONE) {
        Err(e @ Error::MeshFormat { .. }) => {
            let message = e.to_string();
            let Error::MeshFormat {
                path: named, line, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(named, path, "error must name the file");
            assert!(message.contains(&path.display().to_string()), "{message}");
            (line, message)
        }
        other => panic!("{}: expected MeshFormat, got {other:?}", path.display()),
    }
}

const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn empty_files_are_refused() {
    for name in ["empty.obj", "empty.stl", "blank.obj"] {
        let content: &[u8] = if name == "blank.obj" { b"  \n\n" } else { b"" };
        let (_, message) = format_error(&write_temp(name, content));
        assert!(message.contains("empty file"), "{message}");
    }
}

#[test]
fn truncated_obj_names_the_line() {
    let (line, message) = format_error(&write_temp(
        "face.obj",
        format!("{TRIANGLE_OBJ}f 1 2").as_bytes(),
    ));
    assert_eq!(line, Some(4));
    assert!(message.contains("truncated face"), "{message}");
    let (line, message) = format_error(&write_temp("vertex.obj", b"# cut\nv 0 0 0\nv 1 0"));
    assert_eq!(line, Some(3));
    assert!(message.contains("truncated vertex"), "{message}");
}

#[test]
fn face_index_out_of_range_names_the_line() {
    for (face, bad) in [("f 1 2 4", "4"), ("f 1 2 0", "0"), ("f -4 1 2", "-4")] {
        let path = write_temp("range.obj", format!("{TRIANGLE_OBJ}\n{face}\n").as_bytes());
        let (line, message) = format_error(&path);
        assert_eq!(line, Some(5), "{message}");
        assert!(
            message.contains(&format!("face index {bad} out of range")),
            "{message}"
        );
    }
    // Negative (relative) indices in range are fine.
    let path = write_temp(
        "relative.obj",
        format!("{TRIANGLE_OBJ}f -3 -2 -1\n").as_bytes(),
    );
    assert_eq!(
        TriMesh::load(&path, Vec3::ONE).unwrap().triangles,
        vec![[0, 1, 2]]
    );
}

#[test]
fn non_finite_vertices_are_refused() {
    for value in ["nan", "inf", "-inf", "1e39"] {
        let text = format!("v 0 0 0\nv 1 {value} 0\nv 0 1 0\nf 1 2 3\n");
        let (line, message) = format_error(&write_temp("nan.obj", text.as_bytes()));
        assert_eq!(line, Some(2), "{value}: {message}");
        assert!(message.contains("not finite"), "{message}");
    }
    let (line, message) = format_error(&write_temp("word.obj", b"v 0 zero 0\n"));
    assert_eq!(line, Some(1));
    assert!(message.contains("'zero' is not a number"), "{message}");
    // Binary STL: one triangle, second corner NaN.
    let mut cube = TriMesh::cuboid(Vec3::splat(0.5));
    cube.positions[cube.triangles[0][1] as usize].y = f32::NAN;
    let path = temp_path("nan.stl");
    cube.write_stl_binary(&path).unwrap();
    let (line, message) = format_error(&path);
    assert_eq!(line, None);
    assert!(
        message.contains("triangle 0 vertex 1 is not finite"),
        "{message}"
    );
}

#[test]
fn binary_stl_with_wrong_triangle_count_is_refused() {
    let path = temp_path("cube.stl");
    TriMesh::cuboid(Vec3::splat(0.5))
        .write_stl_binary(&path)
        .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 84 + 50 * 12);
    // Truncated by 10 bytes.
    let (_, message) = format_error(&write_temp("short.stl", &bytes[..bytes.len() - 10]));
    assert!(
        message.contains("declares 12 triangles (684 bytes expected) but the file has 674"),
        "{message}"
    );
    // Count field says 13.
    let mut wrong = bytes.clone();
    wrong[80..84].copy_from_slice(&13u32.to_le_bytes());
    let (_, message) = format_error(&write_temp("count.stl", &wrong));
    assert!(message.contains("declares 13 triangles"), "{message}");
    // Shorter than a header.
    let (_, message) = format_error(&write_temp("tiny.stl", &bytes[..40]));
    assert!(message.contains("at least 84"), "{message}");
}

#[test]
fn truncated_ascii_stl_names_the_facet() {
    let path = temp_path("cube_ascii.stl");
    TriMesh::cuboid(Vec3::splat(0.5))
        .write_stl_ascii(&path)
        .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    // Line 1 is `solid`, lines 2-8 the first facet: cut inside the second one (line 9).
    let cut: Vec<&str> = text.lines().take(10).collect();
    let (line, message) = format_error(&write_temp("cut.stl", cut.join("\n").as_bytes()));
    assert_eq!(line, Some(10));
    assert!(
        message.contains("ends inside the facet of line 9"),
        "{message}"
    );
    let no_end: Vec<&str> = text.lines().take(text.lines().count() - 1).collect();
    let (_, message) = format_error(&write_temp("noend.stl", no_end.join("\n").as_bytes()));
    assert!(message.contains("without 'endsolid'"), "{message}");
}

#[test]
fn unknown_extension_and_bad_scale_are_refused() {
    let path = write_temp("mesh.ply", TRIANGLE_OBJ.as_bytes());
    let (_, message) = format_error(&path);
    assert!(message.contains("expected a .obj or .stl"), "{message}");
    let path = write_temp("ok.obj", format!("{TRIANGLE_OBJ}f 1 2 3\n").as_bytes());
    let err = TriMesh::load(&path, Vec3::new(1.0, 0.0, 1.0)).unwrap_err();
    assert!(matches!(err, Error::InvalidInput { .. }), "{err}");
    let (_, message) = format_error(&write_temp("points.obj", TRIANGLE_OBJ.as_bytes()));
    assert!(
        message.contains("no triangles (3 vertices, no faces)"),
        "{message}"
    );
    let missing = temp_path("missing.obj");
    assert!(matches!(
        TriMesh::load(&missing, Vec3::ONE),
        Err(Error::Io { .. })
    ));
}

#[test]
fn obj_polygons_objects_and_scale() {
    // A unit square as one quad in object "a", a triangle in object "b"; upper-case extension.
    let text = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nf 1 2 5\n";
    let path = write_temp("MODELS.OBJ", text.as_bytes());
    let mesh = TriMesh::load(&path, Vec3::new(2.0, 3.0, 4.0)).unwrap();
    assert_eq!(mesh.triangles.len(), 3);
    assert!(
        (mesh.area() - (6.0 + 0.5 * 2.0 * 4.0)).abs() < 1e-9,
        "{}",
        mesh.area()
    );
    let (lo, hi) = mesh.aabb();
    assert_eq!((lo, hi), (Vec3::ZERO, Vec3::new(2.0, 3.0, 4.0)));
}

#[test]
fn stl_round_trip_of_a_cube_ascii_and_binary() {
    let cube = TriMesh::cuboid(Vec3::new(0.01, 0.02, 0.03));
    for binary in [false, true] {
        let path = temp_path(if binary { "rt_bin.stl" } else { "rt_ascii.stl" });
        if binary {
            cube.write_stl_binary(&path).unwrap();
        } else {
            cube.write_stl_ascii(&path).unwrap();
        }
        let raw = TriMesh::load(&path, Vec3::ONE).unwrap();
        assert_eq!((raw.positions.len(), raw.triangles.len()), (36, 12));
        assert!(!raw.validate().closed(), "STL is unwelded as loaded");
        let welded = raw.weld(DEFAULT_WELD_TOLERANCE);
        assert_eq!(welded.positions.len(), 8);
        let report = welded.validate();
        assert!(report.is_solid(), "{report:?}");
        assert!((report.signed_volume / (0.02 * 0.04 * 0.06) - 1.0).abs() < 1e-6);
        // Same corners, bit for bit, triangle by triangle.
        for (a, b) in cube.triangles.iter().zip(&welded.triangles) {
            let pa = a.map(|i| cube.positions[i as usize]);
            let pb = b.map(|i| welded.positions[i as usize]);
            assert_eq!(pa, pb);
        }
    }
}

#[test]
fn binary_stl_whose_header_starts_with_solid_loads_as_binary() {
    let path = temp_path("solid_header.stl");
    TriMesh::cuboid(Vec3::splat(1.0))
        .write_stl_binary(&path)
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[..6].copy_from_slice(b"solid ");
    let mesh = TriMesh::load(&write_temp("solid_header.stl", &bytes), Vec3::ONE).unwrap();
    assert_eq!(mesh.triangles.len(), 12);
}

#[test]
fn write_obj_round_trips_bit_identically() {
    let sphere = TriMesh::sphere(0.0123, 2);
    let path = temp_path("sphere.obj");
    sphere.write_obj(&path).unwrap();
    let back = TriMesh::load(&path, Vec3::ONE).unwrap().weld(0.0);
    assert_eq!(back.triangles.len(), sphere.triangles.len());
    for (a, b) in sphere.triangles.iter().zip(&back.triangles) {
        let pa = a.map(|i| sphere.positions[i as usize]);
        let pb = b.map(|i| back.positions[i as usize]);
        assert_eq!(pa, pb);
    }
}

#[test]
fn weld_merges_within_tolerance_first_wins_and_drops_collapsed() {
    let mesh = TriMesh {
        name: "strip".into(),
        positions: vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(1.0, 0.0, 4e-7), // within 1 µm of vertex 1
            Vec3::new(0.0, 1.0, 2e-6), // 2 µm from vertex 2: stays
            Vec3::ONE,
            Vec3::new(3e-7, 0.0, 0.0), // within 1 µm of vertex 0
        ],
        triangles: vec![[0, 1, 2], [3, 5, 4], [6, 0, 5], [1, 5, 2]],
    };
    let welded = mesh.weld(1e-6);
    // Triangle [6, 0, 5] collapses (6 -> 0). Vertex 3 -> 1 (its position is vertex 1's).
    assert_eq!(welded.triangles, vec![[0, 1, 2], [1, 3, 4], [1, 3, 2]]);
    assert_eq!(
        welded.positions,
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::ONE,
            Vec3::new(0.0, 1.0, 2e-6)
        ]
    );
    // Zero tolerance merges only identical positions.
    assert_eq!(mesh.weld(0.0).positions.len(), 7);
}

#[test]
fn weld_cancels_opposite_coincident_triangles() {
    let mut cube = TriMesh::cuboid(Vec3::splat(0.5));
    let fin = [cube.positions[0], cube.positions[3], cube.positions[5]];
    let base = cube.positions.len() as u32;
    cube.positions.extend(fin);
    cube.triangles.push([base, base + 1, base + 2]);
    cube.triangles.push([0, 5, 3]); // same three points, opposite winding
    let report = cube.weld(DEFAULT_WELD_TOLERANCE).validate();
    assert!(report.is_solid(), "{report:?}");
    assert_eq!(report.triangles, 12);
    // Same winding twice is a real defect and stays visible.
    let mut doubled = TriMesh::cuboid(Vec3::splat(0.5));
    doubled.triangles.push(doubled.triangles[0]);
    assert_eq!(
        doubled
            .weld(DEFAULT_WELD_TOLERANCE)
            .validate()
            .non_manifold_edges,
        3
    );
}

#[test]
fn validate_counts_open_inconsistent_and_non_manifold_edges() {
    let cube = TriMesh::cuboid(Vec3::splat(0.5));
    let report = cube.validate();
    assert!(report.is_solid());
    assert_eq!((report.vertices, report.triangles), (8, 12));

    let mut open_box = cube.clone();
    open_box.triangles.truncate(10); // drop the +x face (two triangles)
    let report = open_box.validate();
    assert_eq!(report.open_edges, 4);
    assert!(!report.closed());
    assert_eq!(open_box.open_edges().len(), 4);

    let mut flipped_one = cube.clone();
    flipped_one.triangles[0].swap(1, 2);
    let report = flipped_one.validate();
    assert_eq!((report.open_edges, report.inconsistent_edges), (0, 3));

    let mut fin = cube.clone();
    fin.positions.push(Vec3::new(0.0, 0.0, 3.0));
    fin.triangles.push([4, 5, 8]); // on the edge 4-5 of the +z face
    let report = fin.validate();
    assert_eq!((report.non_manifold_edges, report.open_edges), (1, 2));

    let mut degenerate = cube;
    degenerate.positions.push(Vec3::new(0.0, 0.5, 0.5)); // midpoint of vertices 6 and 7
    degenerate.triangles.push([6, 7, 8]);
    degenerate.triangles.push([1, 1, 2]);
    assert_eq!(degenerate.validate().zero_area_triangles, 2);
}

#[test]
fn open_and_flipped_boxes_are_refused_as_objects() {
    let mut open_box = TriMesh::cuboid(Vec3::splat(0.05));
    open_box.triangles.truncate(10);
    let message = ObjectModel::from_mesh(open_box).unwrap_err().to_string();
    assert!(
        message.contains("4 open, 0 non-manifold, 0 inconsistent"),
        "{message}"
    );
    assert!(
        message.contains("(0.0500, "),
        "names open edge coordinates: {message}"
    );

    let mut flipped = TriMesh::cuboid(Vec3::splat(0.05));
    for t in &mut flipped.triangles {
        t.swap(1, 2);
    }
    let report = flipped.validate();
    assert!(report.closed() && report.signed_volume < 0.0 && !report.is_solid());
    let err = ObjectModel::from_mesh(flipped).unwrap_err();
    assert!(matches!(err, Error::MeshTopology { .. }));
    assert!(err.to_string().contains("inward"), "{err}");
}

#[test]
fn allegro_visual_meshes_close_only_after_welding() {
    // Open edges as stored, measured: two files happen to be closed already.
    let expected_open = [
        ("base_link", 36),
        ("link_0.0", 0),
        ("link_1.0", 28),
        ("link_2.0", 60),
        ("link_3.0", 56),
        ("link_12.0_right", 0),
        ("link_13.0", 20),
        ("link_14.0", 20),
        ("link_15.0", 36),
        ("link_tip", 174),
    ];
    for (name, open) in expected_open {
        let path = PathBuf::from(format!("{ALLEGRO_VISUAL}/{name}.obj"));
        let raw = TriMesh::load(&path, Vec3::ONE).unwrap();
        assert_eq!(raw.validate().open_edges, open, "{name} as stored");
        let report = raw.weld(DEFAULT_WELD_TOLERANCE).validate();
        assert!(report.is_solid(), "{name} welded: {report:?}");
        ObjectModel::from_mesh(raw).unwrap();
    }
}

#[test]
fn ycb_objects_load_as_solids_with_plausible_volume() {
    // (file, volume range m³, triangles after welding): cracker box ~16x6x21 cm, mustard
    // bottle ~0.6 l (its one doubled vertex makes a 4-triangle fin that welding removes).
    for (name, min, max, triangles) in [
        ("cracker_box", 1.5e-3, 2.5e-3, 16_384),
        ("mustard_bottle", 0.4e-3, 0.9e-3, 16_380),
    ] {
        let path = PathBuf::from(format!("{YCB}/{name}.obj"));
        let object = ObjectModel::load(&path, Vec3::ONE).unwrap();
        let v = object.report.signed_volume;
        assert!(v > min && v < max, "{name}: {v}");
        assert_eq!(object.report.triangles, triangles, "{name}");
        let (lo, hi) = object.mesh.aabb();
        assert!(object.centroid.cmpgt(lo).all() && object.centroid.cmplt(hi).all());
        // The scan frame's origin is near the bottom: the centroid is well above it.
        assert!(object.centroid.z > 0.03, "{name}: {}", object.centroid);
        // Millimetres scale the volume by 1e9; a mirror keeps it outward.
        let mm = ObjectModel::load(&path, Vec3::new(-1000.0, 1000.0, 1000.0)).unwrap();
        assert!((mm.report.signed_volume / v / 1e9 - 1.0).abs() < 1e-4);
    }
}

#[test]
fn pseudo_normals_of_a_cube() {
    let cube = TriMesh::cuboid(Vec3::new(0.1, 0.2, 0.3));
    let normals = cube.pseudo_normals();
    for (p, n) in cube.positions.iter().zip(&normals.vertex) {
        let expected = p.signum().normalize();
        assert!(n.distance(expected) < 1e-6, "{p}: {n}");
    }
    for (t, tri) in cube.triangles.iter().enumerate() {
        let face = normals.face[t];
        assert_eq!(face.abs().max_element(), 1.0);
        for k in 0..3 {
            let (a, b) = (
                cube.positions[tri[k] as usize],
                cube.positions[tri[(k + 1) % 3] as usize],
            );
            let shared = (a.signum() + b.signum()) * 0.5; // zero where a and b differ
            let edge = normals.edge[t][k];
            let differing = (a.signum() - b.signum())
                .abs()
                .cmpgt(Vec3::ZERO)
                .bitmask()
                .count_ones();
            if differing == 1 {
                // A cube edge: halfway between its two faces.
                assert!(
                    edge.distance(shared.normalize()) < 1e-6,
                    "{edge} vs {shared}"
                );
            } else {
                // A face diagonal: the face normal.
                assert!(edge.distance(face) < 1e-6);
            }
        }
    }
    // Zero-area triangles add nothing and create no NaN.
    let mut degenerate = cube.clone();
    degenerate.triangles.push([0, 0, 1]);
    let normals = degenerate.pseudo_normals();
    assert_eq!(normals.face[12], Vec3::ZERO);
    assert!(normals.edge[12].iter().all(|e| e.is_finite()));
    assert!(normals.vertex[0].distance(Vec3::splat(-1.0).normalize()) < 1e-6);
}

/// An independent dense reference of the surface: a barycentric grid on every triangle with
/// sub-edges no longer than `step`, so every surface point is within `step` of a node.
fn dense_reference(mesh: &TriMesh, step: f32) -> Vec<Vec3> {
    let mut points = Vec::new();
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let n = (longest / step).ceil().max(1.0) as usize;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                points.push(a + u * (b - a) + v * (c - a));
            }
        }
    }
    points
}

/// Largest distance from a point of `reference` to its nearest sample (brute force).
fn max_gap(reference: &[Vec3], samples: &[Vec3]) -> f32 {
    reference
        .iter()
        .map(|r| {
            samples
                .iter()
                .map(|s| s.distance_squared(*r))
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
        .sqrt()
}

/// Smallest distance between two samples (brute force).
fn min_separation(samples: &[Vec3]) -> f32 {
    let mut best = f32::INFINITY;
    for (i, a) in samples.iter().enumerate() {
        for b in &samples[i + 1..] {
            best = best.min(a.distance(*b));
        }
    }
    best
}

/// Whether `p` lies on some triangle of `mesh` (within `tolerance` metres of its plane and
/// inside its edges).
fn on_surface(mesh: &TriMesh, p: Vec3, tolerance: f32) -> bool {
    mesh.triangles.iter().any(|tri| {
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        if n.length() == 0.0 || n.normalize().dot(p - a).abs() > tolerance {
            return false;
        }
        [(a, b), (b, c), (c, a)].iter().all(|&(x, y)| {
            (y - x).cross(p - x).dot(n) >= -tolerance * n.length() * (y - x).length()
        })
    })
}

#[test]
fn sampling_is_deterministic_spaced_and_covering() {
    let tip = TriMesh::load(
        Path::new(&format!("{ALLEGRO_VISUAL}/link_tip.obj")),
        Vec3::ONE,
    )
    .unwrap()
    .weld(DEFAULT_WELD_TOLERANCE);
    let cuboid = TriMesh::cuboid(Vec3::new(0.03, 0.01, 0.02));
    // A long sliver beside a box: random points almost never land on it, its corners are
    // 10 cm apart, so only the fill grid can cover it.
    let mut sliver = TriMesh::cuboid(Vec3::splat(0.01));
    sliver.positions.extend([
        Vec3::new(0.2, 0.0, 0.0),
        Vec3::new(0.3, 0.0, 0.0),
        Vec3::new(0.25, 1e-5, 0.0),
    ]);
    sliver.triangles.push([8, 9, 10]);
    for (mesh, spacing) in [
        (&tip, 0.005),
        (&cuboid, 0.004),
        (&tip, 0.003),
        (&sliver, 0.005),
    ] {
        let samples = mesh.sample_surface(spacing, 7);
        assert_eq!(samples, mesh.sample_surface(spacing, 7), "same seed");
        assert_ne!(samples, mesh.sample_surface(spacing, 8), "different seed");
        assert!(min_separation(&samples) >= 0.875 * spacing * (1.0 - 1e-5));
        // The guarantee holds at every point of a dense grid on the surface.
        let gap = max_gap(&dense_reference(mesh, spacing / 8.0), &samples);
        assert!(
            gap <= spacing * (1.0 + 1e-5),
            "gap {gap} > spacing {spacing}"
        );
        assert!(samples.iter().all(|&s| on_surface(mesh, s, 1e-6)));
    }
    // A fingertip at 5 mm needs tens of samples, not thousands.
    let count = tip.sample_surface(0.005, 1).len();
    assert!((20..=150).contains(&count), "{count}");
    // Invalid spacings are refused, not looped on.
    for spacing in [0.0, -1.0, f32::NAN, 1e-7] {
        assert!(tip.try_sample_surface(spacing, 1).is_err(), "{spacing}");
        assert!(tip.sample_surface(spacing, 1).is_empty());
    }
}

#[test]
fn primitives_are_solid_with_analytic_volume() {
    use std::f64::consts::PI;
    let (r, l) = (0.02f64, 0.05f64);
    let cases: Vec<(TriMesh, f64, f64)> = vec![
        // (mesh, analytic volume, relative tolerance: the polygonal approximation's deficit)
        (
            TriMesh::cuboid(Vec3::new(0.01, 0.02, 0.03)),
            0.02 * 0.04 * 0.06,
            1e-6,
        ),
        (
            TriMesh::cylinder(r as f32, l as f32, 64),
            PI * r * r * l,
            2e-3,
        ),
        (
            TriMesh::sphere(r as f32, 4),
            4.0 / 3.0 * PI * r.powi(3),
            3e-3,
        ),
        (
            TriMesh::capsule(r as f32, l as f32, 64),
            PI * r * r * l + 4.0 / 3.0 * PI * r.powi(3),
            5e-3,
        ),
        (
            TriMesh::capsule(r as f32, 0.0, 64),
            4.0 / 3.0 * PI * r.powi(3),
            5e-3,
        ),
    ];
    for (mesh, analytic, tolerance) in cases {
        let report = mesh.validate();
        assert!(report.is_solid(), "{}: {report:?}", mesh.name);
        assert_eq!(report.zero_area_triangles, 0, "{}", mesh.name);
        let relative = (report.signed_volume - analytic) / analytic;
        assert!(
            relative <= 1e-6 && relative > -tolerance,
            "{}: {relative}",
            mesh.name
        );
        assert!(mesh.volume_centroid().length() < 1e-6, "{}", mesh.name);
    }
    // The prism's volume is exactly the inscribed polygon's.
    let prism = TriMesh::cylinder(r as f32, l as f32, 6)
        .validate()
        .signed_volume;
    assert!((prism / (1.5 * 3f64.sqrt() * r * r * l) - 1.0).abs() < 1e-5);
    let (lo, hi) = TriMesh::capsule(0.01, 0.04, 16).aabb();
    assert!(
        lo.distance(Vec3::new(-0.01, -0.01, -0.03)) < 1e-6 && hi.z == 0.03,
        "{lo} {hi}"
    );
}

#[test]
fn transformed_and_merged_meshes() {
    let cube = TriMesh::cuboid(Vec3::splat(0.01));
    let pose = Pose::new(Quat::from_rotation_z(0.7), Vec3::new(0.1, 0.2, 0.3));
    let moved = cube.transformed(&pose, Vec3::new(2.0, 1.0, 1.0));
    assert!(moved.volume_centroid().distance(Vec3::new(0.1, 0.2, 0.3)) < 1e-6);
    assert!((moved.validate().signed_volume / 16e-6 - 1.0).abs() < 1e-5);
    // Scale applies before the rotation: the long axis is x rotated by 0.7 rad.
    let far = moved
        .positions
        .iter()
        .map(|p| (*p - pose.translation).length())
        .fold(0.0, f32::max);
    assert!((far - Vec3::new(0.02, 0.01, 0.01).length()).abs() < 1e-6);
    let mirrored = cube.transformed(&Pose::default(), Vec3::new(-1.0, 1.0, 1.0));
    assert!(mirrored.validate().is_solid());

    let mut both = cube.clone();
    both.merge(&cube.transformed(&Pose::from_translation(Vec3::X), Vec3::ONE));
    let report = both.validate();
    assert!(report.is_solid());
    assert_eq!((report.vertices, report.triangles), (16, 24));
    assert!((report.signed_volume / 16e-6 - 1.0).abs() < 1e-5);
    assert!(both.volume_centroid().distance(Vec3::new(0.5, 0.0, 0.0)) < 1e-6);
}

#[test]
fn zz_probe_timing() {
    for f in ["cracker_box", "mustard_bottle"] {
        let o = ObjectModel::load(Path::new(&format!("{YCB}/{f}.obj")), Vec3::ONE).unwrap();
        for s in [0.01f32, 0.005, 0.002] {
            let t = std::time::Instant::now();
            let n = o.mesh.sample_surface(s, 1).len();
            println!("{f} area {:.4} spacing {s}: {n} samples in {:?}", o.mesh.area(), t.elapsed());
        }
        let t = std::time::Instant::now();
        let _ = o.mesh.pseudo_normals();
        let w = std::time::Instant::now();
        let _ = TriMesh::load(Path::new(&format!("{YCB}/{f}.obj")), Vec3::ONE).unwrap();
        println!("normals {:?}, load {:?}", w - t, w.elapsed());
    }
    for e in std::fs::read_dir(ALLEGRO_VISUAL).unwrap() {
        let p = e.unwrap().path();
        if p.extension().unwrap() != "obj" { continue; }
        let m = TriMesh::load(&p, Vec3::ONE).unwrap().weld(DEFAULT_WELD_TOLERANCE);
        println!("{}: area {:.5} m², samples 5 mm {} / 3 mm {} / 10 mm {}", p.file_name().unwrap().to_string_lossy(), m.area(), m.sample_surface(0.005, 1).len(), m.sample_surface(0.003, 1).len(), m.sample_surface(0.01, 1).len());
    }
}
