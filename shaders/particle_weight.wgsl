// Pass 2: one invocation per particle of a chunk: the log-weight, summing over the sets in
// order (f32): Σ_links log Φ(d/σ_j) + Σ_active sensors the robust −½(d/σ_j)², with this step's
// σ of each set (σ_l or σ_s widened by the set's position uncertainty; 0 for an inactive
// sensor), which the host computes (WeighScene::step_sigmas) and uploads.
//
// CPU port, line by line: WeighScene::log_weight_with in src/weigh/particle_weight.rs (with
// step_sigmas and pair_term); the terms are src/model.rs, ported in common/model.wgsl and
// checked against libm by tests/cpu/model.rs.
//
// Included after common/types.wgsl and common/model.wgsl.

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<uniform> dispatch: DispatchParams;
@group(0) @binding(2) var<uniform> sets: array<SetRecord, MAX_SETS>;
@group(0) @binding(3) var<uniform> set_sigma: array<vec4<f32>, MAX_SETS / 4u>;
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
        let sigma = set_sigma[j / 4u][j % 4u];
        if (sigma > 0.0) {
            if (sets[j].kind == SET_KIND_LINK) {
                log_weight = log_weight + link_term(d, sigma);
            } else {
                log_weight = log_weight + sensor_term(d, sigma, scene.sensor_log_inlier,
                    scene.sensor_log_outlier);
            }
        }
    }
    log_weights[i] = log_weight;
}
