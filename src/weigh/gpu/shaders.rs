//! The WGSL sources of both passes, joined from `shaders/` at compile time (no string
//! replacement: the common files are plain prefixes).

/// Pass 1 (`shaders/pair_distance.wgsl`) with the common files it needs.
pub const PAIR_DISTANCE_WGSL: &str = concat!(
    include_str!("../../../shaders/common/types.wgsl"),
    include_str!("../../../shaders/common/pose.wgsl"),
    include_str!("../../../shaders/common/triangle.wgsl"),
    include_str!("../../../shaders/common/bvh.wgsl"),
    include_str!("../../../shaders/common/bounds.wgsl"),
    include_str!("../../../shaders/common/cull.wgsl"),
    include_str!("../../../shaders/pair_distance.wgsl"),
);

/// Pass 2 (`shaders/particle_weight.wgsl`) with the common files it needs.
pub const PARTICLE_WEIGHT_WGSL: &str = concat!(
    include_str!("../../../shaders/common/types.wgsl"),
    include_str!("../../../shaders/common/model.wgsl"),
    include_str!("../../../shaders/particle_weight.wgsl"),
);

/// Every WGSL file under `shaders/` (relative to the crate root), so tests can check that
/// each one is part of a compiled module.
pub const SHADER_FILES: &[&str] = &[
    "shaders/common/types.wgsl",
    "shaders/common/pose.wgsl",
    "shaders/common/triangle.wgsl",
    "shaders/common/bvh.wgsl",
    "shaders/common/bounds.wgsl",
    "shaders/common/cull.wgsl",
    "shaders/common/model.wgsl",
    "shaders/pair_distance.wgsl",
    "shaders/particle_weight.wgsl",
];
