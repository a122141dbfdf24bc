//! Loading: OBJ and STL (ASCII, binary), refusals naming file, line and cause, round trips.

use glam::Vec3;
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::Error;

use super::{format_error, temp_path, write_temp};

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
