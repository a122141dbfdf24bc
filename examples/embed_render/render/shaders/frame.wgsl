// The host's per-frame uniform and pose helpers, shared by scene.wgsl and cloud.wgsl (joined
// by concat!). Rust twin of FrameUniform: examples/embed_render/render/uniforms.rs.

// A pose as the weigher stores it (inhand::pose::GpuPose, WGSL Pose of the crate's
// shaders/common/pose.wgsl): unit quaternion (x, y, z, w), translation (x, y, z, 0).
struct Pose {
    rotation: vec4<f32>,
    translation: vec4<f32>,
}

struct FrameUniform {
    view_proj: mat4x4<f32>,
    // Eye position (w = 0).
    eye: vec4<f32>,
    // Unit direction towards the light (w = 0).
    light: vec4<f32>,
    // The estimate: where the object is drawn.
    estimate: Pose,
    // Object centroid in the object frame (w = 0): the particle markers sit there.
    centroid: vec4<f32>,
    // Image width, height (pixels), marker radius (pixels), cloud gain (0: no cloud).
    viewport: vec4<f32>,
    // Floor brightness (of the lightest marker), then padding.
    shading: vec4<f32>,
}

// The weigher's log-weights over the drawn particles, reduced by weight_range.wgsl.
struct WeightRange {
    max_log_weight: f32,
    min_log_weight: f32,
    count: u32,
    _pad: u32,
}

fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

fn pose_apply(p: Pose, v: vec3<f32>) -> vec3<f32> {
    return quat_rotate(p.rotation, v) + p.translation.xyz;
}
