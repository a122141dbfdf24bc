// The hand's links at the poses the weigher weighed with (its link-pose uniform buffer,
// bound as is) and the object at the estimate; Lambert shading, two-sided.

// Rust twin: meshes::OBJECT_TAG.
const OBJECT_TAG: u32 = 0xffffffffu;
// The weigher's link table capacity (inhand::weigh::gpu::MAX_LINKS).
const MAX_LINKS: u32 = 128u;

@group(0) @binding(0) var<uniform> frame: FrameUniform;
@group(0) @binding(1) var<uniform> link_poses: array<Pose, MAX_LINKS>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) link: u32,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) colour: vec3<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var pose: Pose;
    var colour: vec3<f32>;
    if (v.link == OBJECT_TAG) {
        pose = frame.estimate;
        colour = vec3<f32>(0.95, 0.42, 0.12);
    } else {
        pose = link_poses[min(v.link, MAX_LINKS - 1u)];
        colour = vec3<f32>(0.60, 0.64, 0.72);
    }
    var out: VertexOut;
    out.clip = frame.view_proj * vec4<f32>(pose_apply(pose, v.position), 1.0);
    out.normal = quat_rotate(pose.rotation, v.normal);
    out.colour = colour;
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let lambert = max(dot(n, frame.light.xyz), 0.0);
    return vec4<f32>(in.colour * (0.3 + 0.7 * lambert), 1.0);
}
