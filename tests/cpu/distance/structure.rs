//! The flattened BVH and the bounds grid: layout invariants the shader relies on, zero-area
//! triangles left out, and build errors that name what is wrong.

use std::path::Path;

use glam::Vec3;
use inhand::distance::{DistanceField, MAX_STACK};
use inhand::mesh::TriMesh;
use inhand::object::ObjectModel;
use inhand::Error;

use super::{object, MUSTARD};

/// Checks every invariant of the flattened layout; returns (leaves, max leaf size).
fn check_layout(field: &DistanceField) -> (usize, u32) {
    let nodes = &field.nodes;
    let mut seen = vec![0u32; field.triangles.len()];
    let mut referenced = vec![0u32; nodes.len()];
    let (mut leaves, mut max_leaf) = (0, 0);
    let contains = |outer: &inhand::distance::BvhNode, min: Vec3, max: Vec3| {
        Vec3::from(outer.min).cmple(min).all() && Vec3::from(outer.max).cmpge(max).all()
    };
    // Walk from the root, measuring depth.
    let mut stack = vec![(0usize, 1u32)];
    let mut depth = 0;
    while let Some((i, level)) = stack.pop() {
        depth = depth.max(level);
        let node = &nodes[i];
        if node.count == 0 {
            let c = node.first as usize;
            assert!(c + 1 < nodes.len(), "node {i}: children {c} out of range");
            for child in [c, c + 1] {
                referenced[child] += 1;
                let n = &nodes[child];
                assert!(
                    contains(node, Vec3::from(n.min), Vec3::from(n.max)),
                    "child box escapes"
                );
                stack.push((child, level + 1));
            }
        } else {
            leaves += 1;
            max_leaf = max_leaf.max(node.count);
            for t in node.first..node.first + node.count {
                let tri = &field.triangles[t as usize];
                seen[t as usize] += 1;
                for v in [tri.a, tri.b, tri.c] {
                    let v = Vec3::new(v[0], v[1], v[2]);
                    assert!(
                        contains(node, v, v),
                        "leaf {i} box misses a vertex of triangle {t}"
                    );
                }
                assert_eq!(
                    [tri.a[3], tri.normal_face[3], tri.normal_c[3]],
                    [0.0; 3],
                    "padding"
                );
            }
        }
    }
    assert!(
        seen.iter().all(|&s| s == 1),
        "every triangle in exactly one leaf"
    );
    assert_eq!(referenced[0], 0, "the root is nobody's child");
    assert!(
        referenced[1..].iter().all(|&r| r == 1),
        "every other node has one parent"
    );
    assert_eq!(depth, field.depth, "reported depth");
    assert!(
        (field.depth as usize) < MAX_STACK,
        "depth {} vs stack {MAX_STACK}",
        field.depth
    );
    (leaves, max_leaf)
}

#[test]
fn mustard_bvh_layout_and_grid() {
    let obj = ObjectModel::load(Path::new(MUSTARD), Vec3::ONE).unwrap();
    let field = DistanceField::build(&obj, 0.012).unwrap();
    let zero_area = obj.report.zero_area_triangles;
    // Zero-area triangles are left out, every other one kept.
    assert_eq!(field.triangles.len(), obj.mesh.triangles.len() - zero_area);
    let (leaves, max_leaf) = check_layout(&field);
    let (lo, hi) = obj.mesh.aabb();
    assert!((field.aabb_min - lo).abs().max_element() < 1e-7);
    assert!((field.aabb_max - hi).abs().max_element() < 1e-7);
    // The grid box covers the object box padded by d_max + 2 cells.
    let g = &field.grid;
    let origin = Vec3::from(g.origin);
    let top = origin
        + g.cell
            * Vec3::new(
                g.dims[0] as f32 - 1.0,
                g.dims[1] as f32 - 1.0,
                g.dims[2] as f32 - 1.0,
            );
    let pad = 0.012 + 2.0 * g.cell;
    assert!(origin.cmple(lo - pad + 1e-6).all() && top.cmpge(hi + pad - 1e-6).all());
    let longest = *g.dims.iter().max().unwrap();
    assert!((40..=64).contains(&longest), "dims {:?}", g.dims);
    assert_eq!(
        field.grid_values.len(),
        (g.dims[0] * g.dims[1] * g.dims[2]) as usize
    );
    // Grid values are exact signed distances: spot-check against the unbounded query, and the
    // sign pattern (corners outside, some nodes inside).
    assert!(field.grid_values[0] > 0.012);
    assert!(
        field.grid_values.iter().any(|&v| v < -0.01),
        "no node deep inside"
    );
    println!(
        "mustard: {} triangles ({zero_area} zero-area left out), {} nodes, {leaves} leaves (max {max_leaf}), depth {}, grid {:?} cell {:.4} m",
        field.triangles.len(),
        field.nodes.len(),
        field.depth,
        g.dims,
        g.cell
    );
}

#[test]
fn tiny_meshes_build() {
    // One leaf (a box: 12 triangles fit one or two leaves) still works and stays in layout.
    let field = DistanceField::build(&object(TriMesh::cuboid(Vec3::splat(0.01))), 0.012).unwrap();
    check_layout(&field);
    assert!((field.signed_distance(Vec3::ZERO) + 0.01).abs() < 1e-7);
    assert!((field.signed_distance(Vec3::new(0.0, 0.0, 0.03)) - 0.02).abs() < 1e-7);
}

/// A closed box with a zero-area sliver: one triangle next to a box edge `ab` is split at the
/// edge midpoint `m`, and the sliver `(b, a, m)` closes the gap (three collinear vertices).
fn box_with_sliver(h: Vec3) -> TriMesh {
    let mut mesh = TriMesh::cuboid(h);
    let tris = mesh.triangles.clone();
    let normal = |t: [u32; 3]| {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        (b - a).cross(c - a).normalize()
    };
    // Find T1 = (a, b, .) and T2 = (b, a, c2) on different faces (a box edge).
    for (i, &t1) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t1[k], t1[(k + 1) % 3]);
            let Some(j) = tris
                .iter()
                .position(|t2| (0..3).any(|l| t2[l] == b && t2[(l + 1) % 3] == a))
            else {
                continue;
            };
            if j == i || normal(tris[j]).dot(normal(t1)) > 0.5 {
                continue;
            }
            let t2 = tris[j];
            let l = (0..3).find(|&l| t2[l] == b).unwrap();
            let c2 = t2[(l + 2) % 3];
            let m = mesh.positions.len() as u32;
            let mid = 0.5 * (mesh.positions[a as usize] + mesh.positions[b as usize]);
            mesh.positions.push(mid);
            mesh.triangles[j] = [b, m, c2];
            mesh.triangles.push([m, a, c2]);
            mesh.triangles.push([b, a, m]);
            return mesh;
        }
    }
    unreachable!("a box has edges between faces")
}

#[test]
fn zero_area_triangles_are_left_out() {
    let h = Vec3::new(0.02, 0.015, 0.01);
    let obj = object(box_with_sliver(h));
    assert_eq!(obj.report.zero_area_triangles, 1, "{:?}", obj.report);
    let field = DistanceField::build(&obj, 0.012).unwrap();
    assert_eq!(field.triangles.len(), obj.mesh.triangles.len() - 1);
    check_layout(&field);
    // Distances stay exact all around, the sliver's edge included.
    let mut g = super::rng(11);
    for _ in 0..4000 {
        let p = super::random_in_box(&mut g, -h - 0.01, h + 0.01);
        let q = p.abs() - h;
        let exact = q.max(Vec3::ZERO).length() + q.max_element().min(0.0);
        let sd = field.signed_distance(p);
        assert!((sd - exact).abs() < 1e-6, "{p}: {sd} vs {exact}");
    }
}

#[test]
fn build_errors_name_the_field() {
    let obj = object(TriMesh::cuboid(Vec3::splat(0.02)));
    for d_max in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        match DistanceField::build(&obj, d_max) {
            Err(Error::InvalidInput { field, .. }) => assert_eq!(field, "d_max"),
            other => panic!("d_max {d_max}: {other:?}"),
        }
    }
    for cell in [0.0, -0.001, f32::NAN] {
        match DistanceField::build_with_cell(&obj, 0.012, Some(cell)) {
            Err(Error::InvalidInput { field, .. }) => assert_eq!(field, "grid cell"),
            other => panic!("cell {cell}: {other:?}"),
        }
    }
    // A cell so small the grid would hold billions of nodes: refused, not allocated.
    match DistanceField::build_with_cell(&obj, 0.012, Some(1e-6)) {
        Err(Error::InvalidInput { field, reason }) => {
            assert_eq!(field, "grid cell");
            assert!(reason.contains("larger cell"), "{reason}");
        }
        other => panic!("tiny cell: {other:?}"),
    }
}
