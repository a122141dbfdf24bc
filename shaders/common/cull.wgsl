// The culling inputs of pass 1 (shaders/pair_distance.wgsl): what the fast CPU path
// (src/distance/fast.rs over src/distance/coherent.rs) knows beyond a pair's placement, as the
// host uploads it for one weighing (src/weigh/gpu/cull.rs). None of it changes a pair's
// result: every bound is a strict bound on the signed distance, so it only skips samples that
// cannot lower the minimum and caps the minimum strictly above its final value (the argument
// is in pair_distance.wgsl's header).
//
// Rust twins (tests/gpu/layout.rs): SetCull, CullParams -> src/weigh/gpu/layout.rs.

// Bits of CullParams.flags; Rust twins: gpu::CULL_BOUNDS, gpu::CULL_REFERENCE, gpu::CULL_WARM.
// The coarse grid: the grid's bound at the set's centre culls the pair, one bound per sample
// cluster caps the minimum.
const CULL_BOUNDS: u32 = 1u;
// The cloud's reference bounds (SetCull.centre .. upper_min, the per-sample lower bounds).
const CULL_REFERENCE: u32 = 2u;
// Warm starts: each pair's closest sample at the particle's last weighing, searched first.
const CULL_WARM: u32 = 4u;

// Slack of the warm start's cap above the warm sample's distance, metres: the cap must lie
// strictly above the pair's minimum even when the warm sample attains it.
const WARM_EPS: f32 = 1e-6;

// Relative and absolute slack on the reference offset δ (src/distance/coherent.rs DELTA_REL,
// DELTA_ABS): covers the f32 rounding of the two placements, here and on the host.
const DELTA_REL: f32 = 1e-5;
const DELTA_ABS: f32 = 2e-6;

// One set's culling record (32 bytes): the cloud's reference bounds of the set this weighing,
// and where its cluster spheres lie in the points buffer.
struct SetCull {
    // The set's centre at the reference placement, object frame.
    centre: vec3<f32>,
    // The smallest lower bound of the set's samples at the reference.
    lower_min: f32,
    // The smallest strict upper bound at the reference (FAR where none is exact).
    upper_min: f32,
    // Nonzero when the host placed the set this weighing (an active, weighed set).
    placed: u32,
    // The set's cluster spheres: points[cluster_first .. cluster_first + cluster_count],
    // (centre in the link frame, radius).
    cluster_first: u32,
    cluster_count: u32,
}

// One weighing's culling switches (32 bytes).
struct CullParams {
    // The reference rotation of the cloud (unit quaternion xyzw).
    reference_rotation: vec4<f32>,
    // CULL_* bits in force this weighing.
    flags: u32,
    // Index in `cull` of the first pair's hint (the per-sample lower bounds come first).
    hint_first: u32,
    _pad0: u32,
    _pad1: u32,
}

// 2|sin(θ/2)| of the particle's rotation q against the reference: 2·|xyz(q · q_ref⁻¹)|
// (ReferenceBounds::spin).
fn reference_spin(q: vec4<f32>, reference: vec4<f32>) -> f32 {
    return 2.0 * length(quat_mul(q, quat_conjugate(reference)).xyz);
}

// δ of src/distance/coherent.rs: how far any sample of a set of radius `radius`, whose centre
// the particle places at `centre`, lies from its reference point, with the rounding slack.
fn reference_delta(centre: vec3<f32>, record: SetCull, spin: f32, radius: f32) -> f32 {
    let d = length(centre - record.centre) + spin * radius;
    return d * (1.0 + DELTA_REL) + DELTA_ABS;
}
