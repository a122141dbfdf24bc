// Pass 1: one invocation per (particle, set) pair of a chunk: the pair distance of
// /work/notes/pair_algorithm.md (cull by the set's bounding sphere, then per sample the grid
// bounds decide whether and how far to search the BVH). Included after common/*.wgsl.

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<uniform> dispatch: DispatchParams;
@group(0) @binding(2) var<uniform> sets: array<SetRecord, MAX_SETS>;
@group(0) @binding(3) var<uniform> link_poses: array<Pose, MAX_LINKS>;
@group(0) @binding(4) var<uniform> set_active: array<vec4<u32>, MAX_SETS / 4u>;
@group(0) @binding(5) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(6) var<storage, read> triangles: array<TriangleRecord>;
@group(0) @binding(7) var<storage, read> grid_values: array<f32>;
@group(0) @binding(8) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> particles: array<Pose>;
@group(0) @binding(10) var<storage, read_write> pairs: array<PairDistance>;
@group(0) @binding(11) var<storage, read_write> status: atomic<u32>;

fn is_set_active(j: u32) -> bool {
    return set_active[j / 4u][j % 4u] != 0u;
}

fn pair_distance(particle: Pose, sample_set: SetRecord) -> PairDistance {
    let d_max = scene.d_max;
    var result = PairDistance(d_max, NO_SAMPLE);
    // Link frame -> object frame.
    let t = pose_inverse_mul(particle, link_poses[sample_set.link]);
    let c = pose_apply(t, sample_set.centre);
    if (sqrt(box_distance2(c, scene.aabb_min, scene.aabb_max)) - sample_set.radius > d_max) {
        return result;
    }
    var m = d_max;
    // One flat loop over samples and traversal steps (see common/bvh.wgsl for why).
    var k = 0u;
    var searching = false;
    var q: Query;
    loop {
        if (searching) {
            if (!query_step(&q)) {
                let hit = query_hit(&q);
                if (hit.found && hit.signed_distance < m) {
                    m = hit.signed_distance;
                    result.sample_index = k;
                }
                searching = false;
                k = k + 1u;
            }
        } else {
            if (k >= sample_set.point_count) {
                break;
            }
            let p = pose_apply(t, points[sample_set.point_first + k].xyz);
            let b = distance_bounds(p);
            let lo = b.x;
            let hi = b.y;
            if (lo >= m) {
                // Cannot lower the minimum.
                k = k + 1u;
            } else {
                // Surely outside: only distances below m matter. Maybe inside: the bound
                // guarantees a triangle within max(-lo, hi), so the sign is never lost.
                q = query_begin(p, select(max(-lo, hi), min(m, hi), lo >= 0.0));
                searching = true;
            }
        }
    }
    result.distance = m;
    return result;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let g = gid.x;
    if (g >= dispatch.pair_count) {
        return;
    }
    let i = g / scene.set_count;
    let j = g % scene.set_count;
    let sample_set = sets[j];
    if (sample_set.kind == SET_KIND_SENSOR && !is_set_active(j)) {
        pairs[g] = PairDistance(scene.d_max, NO_SAMPLE);
        return;
    }
    pairs[g] = pair_distance(particles[i], sample_set);
}
