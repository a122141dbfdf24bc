//! Welding, validation counts, pseudo-normals, the real models, ObjectModel refusals.

use std::path::PathBuf;

use glam::Vec3;
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::ObjectModel;
use inhand::Error;

use super::{ALLEGRO_VISUAL, YCB};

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
        // A scale of 10 scales the volume by 1e3; a mirror keeps it outward. (Millimetres,
        // x1000, would put the scan beyond inhand::limits::MAX_COORDINATE_M.)
        let big = ObjectModel::load(&path, Vec3::new(-10.0, 10.0, 10.0)).unwrap();
        assert!((big.report.signed_volume / v / 1e3 - 1.0).abs() < 1e-4);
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
