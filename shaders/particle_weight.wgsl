// Pass 2: one invocation per particle of a chunk: the log-weight, summing over the sets in
// order (f32): Σ_links log Φ(d/σ_l) + Σ_active sensors −½(d/σ_s)². Included after
// common/types.wgsl and common/model.wgsl.

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<uniform> dispatch: DispatchParams;
@group(0) @binding(2) var<uniform> sets: array<SetRecord, MAX_SETS>;
@group(0) @binding(3) var<uniform> set_active: array<vec4<u32>, MAX_SETS / 4u>;
@group(0) @binding(4) var<storage, read> pairs: array<PairDistance>;
@group(0) @binding(5) var<storage, read_write> log_weights: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= dispatch.particle_count) {
        return;
    }
    let first = i * scene.set_count;
    var log_weight = 0.0;
    for (var j = 0u; j < scene.set_count; j = j + 1u) {
        let d = pairs[first + j].distance;
        let sample_set = sets[j];
        if (sample_set.kind == SET_KIND_LINK) {
            log_weight = log_weight + link_term(d, scene.sigma_link);
        } else if (set_active[j / 4u][j % 4u] != 0u) {
            log_weight = log_weight + sensor_term(d, scene.sigma_sensor);
        }
    }
    log_weights[i] = log_weight;
}
