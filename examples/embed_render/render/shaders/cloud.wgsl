// The particle cloud, one instanced marker per particle, read straight from the weigher's
// buffers: its pose (instance vertex buffer over GpuWeigher::particle_buffer) and its
// log-weight (instance vertex buffer over GpuWeigher::log_weight_buffer). Each marker is a
// disc of frame.viewport.z pixels at the particle's object centroid, drawn over the scene
// (no depth test) and added to it: brightness 1 for the heaviest particle, falling linearly
// with its log-weight to the floor at frame.shading.x nats below it.

@group(0) @binding(0) var<uniform> frame: FrameUniform;
@group(0) @binding(2) var<uniform> range: WeightRange;

struct Instance {
    @location(0) rotation: vec4<f32>,
    @location(1) translation: vec4<f32>,
    @location(2) log_weight: f32,
}

struct MarkerOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) colour: vec3<f32>,
}

// Brightness in [floor, 1] from the log-weight relative to the heaviest.
fn brightness(log_weight: f32) -> f32 {
    let window = frame.shading.x;
    let below = range.max_log_weight - log_weight;
    let t = clamp(1.0 - below / window, 0.0, 1.0);
    return mix(frame.shading.y, 1.0, t);
}

@vertex
fn vs_main(@builtin(vertex_index) corner_index: u32, particle: Instance) -> MarkerOut {
    // Two triangles over the square (-1, -1) .. (1, 1).
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let corner = corners[corner_index];
    let pose = Pose(particle.rotation, particle.translation);
    let centre = frame.view_proj * vec4<f32>(pose_apply(pose, frame.centroid.xyz), 1.0);
    let pixels = frame.viewport.z * 2.0 / frame.viewport.xy;
    var out: MarkerOut;
    out.clip = centre + vec4<f32>(corner * pixels * centre.w, 0.0, 0.0);
    out.corner = corner;
    let b = brightness(particle.log_weight);
    // Dim blue (light) to warm white (heavy).
    out.colour = frame.viewport.w * b * mix(vec3<f32>(0.15, 0.35, 1.0), vec3<f32>(1.0, 0.95, 0.6), b);
    return out;
}

@fragment
fn fs_main(in: MarkerOut) -> @location(0) vec4<f32> {
    let r = length(in.corner);
    if (r > 1.0) {
        discard;
    }
    // Flat inside 0.6 of the radius (the centre pixel shows the particle's own brightness),
    // soft towards the rim.
    let edge = 1.0 - smoothstep(0.6, 1.0, r);
    return vec4<f32>(in.colour * edge, 1.0);
}
