// Pass 1: one invocation per (particle, set) pair of a chunk: the pair distance, the minimum
// signed distance over the set's sample points placed in the object frame, clamped at d_max.
//
// For particle i (object pose T_WO) and set j (points on link L = sets[j].link):
//   T = T_WO^-1 * T_WL                  link frame -> object frame
//   c = T * centre                      the set's bounding sphere (centre, radius)
//   if |c - object box| - radius > d_max: {d_max, NO_SAMPLE}     culled: no point can reach
//   m = d_max; best = NO_SAMPLE
//   for k in 0 .. point_count (fixed order):
//     p = T * points[k]; (lo, hi) = distance_bounds(p)           common/bounds.wgsl
//     if lo >= m: next k                                         cannot lower the minimum
//     r = lo >= 0 ? min(m, hi) : max(-lo, hi)
//     nearest triangle strictly within r (common/bvh.wgsl), signed by the pseudo-normal of
//     its closest feature (common/triangle.wgsl): if found and sd < m { m = sd; best = k }
//   {m, best}
// With lo >= 0 the point is surely outside, so only distances below m matter. With lo < 0 it
// may be inside, and max(-lo, hi) >= |sd(p)|, so the search surely reaches the surface and
// the sign is never lost, however deep the point. The bounds come from the grid of signed
// distances at regular nodes (the signed distance is 1-Lipschitz). An inactive sensor set
// gets {d_max, NO_SAMPLE} without a search (main below).
//
// CPU port, line by line: pair_distance_reference in src/distance/pair_distance.rs (its
// module docs give the argument in full). The fast CPU backend (src/weigh/fast_cpu.rs over
// src/distance/fast.rs) is not a port: it returns the port's distances with less work
// (tests/cpu/distance/speed.rs). Independent reference: the parry3d backend,
// src/weigh/parry_ref.rs; tests/gpu/crosscheck.rs compares this pass with it.
//
// Included after common/*.wgsl.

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
