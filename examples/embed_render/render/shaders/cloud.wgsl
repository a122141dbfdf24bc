// The particle cloud, one instanced marker per particle, read straight from the weigher's
// buffers: its pose (instance vertex buffer over GpuWeigher::particle_buffer) and its
// log-weight (instance vertex buffer over GpuWeigher::log_weight_buffer). Each marker is a
// translucent disc of frame.viewport.z pixels at the particle's object centroid, drawn over
// the scene (no depth test: the centroids lie inside the object). Its brightness b (see
// `brightness`) sets both its colour (deep blue to mint white) and its opacity, so heavy
// particles stand out of a dense cloud of light ones.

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
    // Premultiplied colour and opacity.
    @location(1) colour: vec4<f32>,
}

// Brightness in [floor, 1] from the log-weight's gap below the heaviest, on a log scale of
// the cloud's whole range (gaps span orders of magnitude: a few nats between good poses,
// thousands for a link deep in the object), so 1 for the heaviest, floor for the lightest.
fn brightness(log_weight: f32) -> f32 {
    let gap = max(range.max_log_weight - log_weight, 0.0);
    let spread = max(range.max_log_weight - range.min_log_weight, 1e-6);
    let t = 1.0 - log(1.0 + gap) / log(1.0 + spread);
    return mix(frame.shading.x, 1.0, clamp(t, 0.0, 1.0));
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
    // Rust mirror: render::marker_colour.
    let alpha = frame.viewport.w * (0.25 + 0.75 * b);
    let colour = mix(vec3<f32>(0.15, 0.25, 0.85), vec3<f32>(0.75, 1.0, 0.95), b);
    out.colour = vec4<f32>(colour * alpha, alpha);
    return out;
}

@fragment
fn fs_main(in: MarkerOut) -> @location(0) vec4<f32> {
    let r = length(in.corner);
    if (r > 1.0) {
        discard;
    }
    // Flat inside 0.6 of the radius (the centre pixel shows the particle's own colour),
    // soft towards the rim.
    let edge = 1.0 - smoothstep(0.6, 1.0, r);
    return in.colour * edge;
}
