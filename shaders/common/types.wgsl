// Shared data layouts of the weighing shaders.
//
// Every struct here has a Rust twin with the same size and member offsets, checked by
// tests/gpu/layout.rs (naga layouter vs std::mem::offset_of!):
//   BvhNode, TriangleRecord, GridHeader, PairDistance -> src/distance/layout.rs
//   SetRecord, SceneParams, DispatchParams -> src/weigh/gpu/layout.rs
// Pose (src/pose.rs GpuPose) lives in pose.wgsl.

// Invocations per workgroup of both passes; Rust twin: gpu::WORKGROUP_SIZE.
const WORKGROUP_SIZE: u32 = 64u;
// Capacity of the uniform set table and link-pose table; Rust twins: gpu::MAX_SETS, gpu::MAX_LINKS.
const MAX_SETS: u32 = 128u;
const MAX_LINKS: u32 = 128u;
// PairDistance::NO_SAMPLE: the pair was culled or no sample came below d_max.
const NO_SAMPLE: u32 = 0xffffffffu;
// SetRecord.kind values (SetKind::Link, SetKind::Sensor).
const SET_KIND_LINK: u32 = 0u;
const SET_KIND_SENSOR: u32 = 1u;
// Bits of the status word; Rust twin: gpu::STATUS_STACK_OVERFLOW.
const STATUS_STACK_OVERFLOW: u32 = 1u;

// One node of the flattened BVH2 (inner: count == 0, children first and first + 1;
// leaf: triangles first .. first + count).
struct BvhNode {
    min: vec3<f32>,
    first: u32,
    max: vec3<f32>,
    count: u32,
}

// One object triangle with the pseudo-normals of its seven features (w = 0).
struct TriangleRecord {
    a: vec4<f32>,
    b: vec4<f32>,
    c: vec4<f32>,
    normal_face: vec4<f32>,
    normal_ab: vec4<f32>,
    normal_bc: vec4<f32>,
    normal_ca: vec4<f32>,
    normal_a: vec4<f32>,
    normal_b: vec4<f32>,
    normal_c: vec4<f32>,
}

// Bounds grid header: node (i, j, k) at origin + cell * (i, j, k), value i + nx * (j + ny * k).
struct GridHeader {
    origin: vec3<f32>,
    cell: f32,
    dims: vec3<u32>,
    _pad: u32,
}

// The result of one (particle, set) pair.
struct PairDistance {
    distance: f32,
    sample_index: u32,
}

// One sample set: bounding sphere (link frame), carrying link, kind and its points' range.
struct SetRecord {
    centre: vec3<f32>,
    radius: f32,
    link: u32,
    kind: u32,
    point_first: u32,
    point_count: u32,
}

// The fixed part of the scene: grid, object box and model parameters (metres).
struct SceneParams {
    grid: GridHeader,
    aabb_min: vec3<f32>,
    _pad_min: f32,
    aabb_max: vec3<f32>,
    _pad_max: f32,
    d_max: f32,
    sensor_log_inlier: f32,
    sensor_log_outlier: f32,
    set_count: u32,
}

// One dispatch (a chunk of particles). The chunk's storage ranges are bound starting at its
// first particle, so indices here are chunk-relative (first_particle says where it starts).
struct DispatchParams {
    particle_count: u32,
    pair_count: u32,
    // The chunk's first particle in the whole weighing (for buffers bound whole).
    first_particle: u32,
    _pad1: u32,
}
