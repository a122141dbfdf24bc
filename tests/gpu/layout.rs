//! GPU tests: every WGSL struct's size and member offsets equal its Rust twin's (naga's
//! layouter on the compiled shader modules vs `size_of` / `offset_of!`), both modules
//! validate, and every file under `shaders/` is part of a module.

use std::mem::size_of;

use inhand::distance::{BvhNode, GridHeader, TriangleRecord};
use inhand::pose::GpuPose;
use inhand::weigh::gpu::{
    CullParams, DispatchParams, SceneParams, SetCull, SetRecord, PAIR_DISTANCE_WGSL,
    PARTICLE_WEIGHT_WGSL, SHADER_FILES,
};
use inhand::weigh::PairDistance;

/// (struct name, size, [(member, offset)]) as naga lays them out.
pub type Layout = (String, u32, Vec<(String, u32)>);

/// Every struct of `source` (parsed and validated by naga) with its size and member offsets.
pub fn layouts(source: &str) -> Vec<Layout> {
    let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| {
        panic!("WGSL does not parse:\n{}", e.emit_to_string(source));
    });
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("WGSL does not validate: {e:?}"));
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    module
        .types
        .iter()
        .filter_map(|(handle, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, .. } => Some((
                ty.name.clone().unwrap_or_default(),
                layouter[handle].size,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
            )),
            _ => None,
        })
        .collect()
}

/// Ok when the WGSL struct `name` has the Rust size and the same members at the same offsets.
fn compare(
    all: &[Layout],
    name: &str,
    size: usize,
    members: &[(&str, usize)],
) -> Result<(), String> {
    let (_, wgsl_size, wgsl_members) = all
        .iter()
        .find(|(n, _, _)| n == name)
        .ok_or_else(|| format!("struct {name} not in the WGSL"))?;
    if *wgsl_size as usize != size {
        return Err(format!(
            "{name}: WGSL size {wgsl_size} vs Rust size_of {size}"
        ));
    }
    let expected: Vec<(String, u32)> = members
        .iter()
        .map(|(m, o)| (m.to_string(), *o as u32))
        .collect();
    if wgsl_members != &expected {
        return Err(format!(
            "{name}: WGSL members {wgsl_members:?} vs Rust {expected:?}"
        ));
    }
    Ok(())
}

/// Panics unless the WGSL struct `name` has the Rust size and member offsets.
pub fn check(all: &[Layout], name: &str, size: usize, members: &[(&str, usize)]) {
    compare(all, name, size, members).unwrap_or_else(|e| panic!("{e}"));
}

macro_rules! members {
    ($ty:ty: $($field:ident),*) => {
        &[$((stringify!($field), std::mem::offset_of!($ty, $field))),*]
    };
}
// Shared with the embedding example's layout test (`embed_render.rs`).
pub(crate) use members;

#[test]
fn structs_match_rust_layouts() {
    let pair = layouts(PAIR_DISTANCE_WGSL);
    let weight = layouts(PARTICLE_WEIGHT_WGSL);
    for all in [&pair, &weight] {
        check(
            all,
            "PairDistance",
            size_of::<PairDistance>(),
            members!(PairDistance: distance, sample_index),
        );
        check(
            all,
            "SetRecord",
            size_of::<SetRecord>(),
            members!(SetRecord: centre, radius, link, kind, point_first, point_count),
        );
        check(
            all,
            "GridHeader",
            size_of::<GridHeader>(),
            members!(GridHeader: origin, cell, dims, _pad),
        );
        check(
            all,
            "SceneParams",
            size_of::<SceneParams>(),
            members!(SceneParams: grid, aabb_min, _pad_min, aabb_max, _pad_max, d_max, sensor_log_inlier, sensor_log_outlier, set_count),
        );
        check(
            all,
            "DispatchParams",
            size_of::<DispatchParams>(),
            members!(DispatchParams: particle_count, pair_count, first_particle, _pad1),
        );
        check(
            all,
            "BvhNode",
            size_of::<BvhNode>(),
            members!(BvhNode: min, first, max, count),
        );
        check(
            all,
            "TriangleRecord",
            size_of::<TriangleRecord>(),
            members!(TriangleRecord: a, b, c, normal_face, normal_ab, normal_bc, normal_ca, normal_a, normal_b, normal_c),
        );
    }
    check(
        &pair,
        "SetCull",
        size_of::<SetCull>(),
        members!(SetCull: centre, lower_min, upper_min, placed, cluster_first, cluster_count),
    );
    check(
        &pair,
        "CullParams",
        size_of::<CullParams>(),
        members!(CullParams: reference_rotation, flags, hint_first, _pad0, _pad1),
    );
    check(
        &pair,
        "Pose",
        size_of::<GpuPose>(),
        members!(GpuPose: rotation, translation),
    );
}

#[test]
fn a_changed_layout_is_detected() {
    // The check itself must be able to fail: a WGSL struct with a member moved.
    let moved = PARTICLE_WEIGHT_WGSL.replace(
        "struct PairDistance {\n    distance: f32,\n    sample_index: u32,\n}",
        "struct PairDistance {\n    sample_index: u32,\n    distance: f32,\n}",
    );
    assert_ne!(moved, PARTICLE_WEIGHT_WGSL, "the test's edit did not apply");
    let all = layouts(&moved);
    let result = compare(
        &all,
        "PairDistance",
        size_of::<PairDistance>(),
        members!(PairDistance: distance, sample_index),
    );
    assert!(result.is_err(), "a swapped member passed the layout check");
}

#[test]
fn every_shader_file_is_compiled() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut on_disk: Vec<String> = Vec::new();
    for dir in ["shaders", "shaders/common"] {
        for entry in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "wgsl") {
                on_disk.push(format!(
                    "{dir}/{}",
                    path.file_name().unwrap().to_string_lossy()
                ));
            }
        }
    }
    on_disk.sort();
    let mut listed: Vec<String> = SHADER_FILES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "SHADER_FILES vs shaders/ on disk");
    for file in SHADER_FILES {
        let text = std::fs::read_to_string(format!("{root}/{file}")).unwrap();
        assert!(
            PAIR_DISTANCE_WGSL.contains(&text) || PARTICLE_WEIGHT_WGSL.contains(&text),
            "{file} is in neither compiled module"
        );
    }
}
