// Pass 1: one invocation per (particle, set) pair of a chunk (set-major, see main): the pair distance, the minimum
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
// Culling (common/cull.wgsl, the bounds of the fast CPU path; each switched by a CullParams
// flag, all off = the loop above exactly). Before the loop:
//   CULL_BOUNDS     if lo(c) - radius >= d_max: {d_max, NO_SAMPLE}       the coarse grid
//                   per cluster (centre cc, radius rc): m = min(m, hi(T cc) + rc)
//   CULL_REFERENCE  δ = |c - c_ref| + 2|sin(θ/2)| radius (src/distance/coherent.rs):
//                   if lower_min - δ >= d_max: {d_max, NO_SAMPLE}; m = min(m, upper_min + δ);
//                   sample k's lower bound lower[k] - δ
//   CULL_WARM       the hint h (the pair's closest sample at the particle's last weighing) is
//                   searched first by the rule above: if found, m = min(m, sd_h + WARM_EPS);
//                   in its turn h is not searched again: it is kept iff found and sd_h < m
// and in the loop a sample whose reference lower bound reaches m is skipped before it is even
// placed. Why the result {m, best} is bit for bit the loop's above: let k* be the
// first sample attaining the minimum sd*. Every cap is strictly above sd* (a strict upper
// bound of some sample's distance, or sd_h + WARM_EPS with sd_h >= sd*), so until k* the
// running m stays > sd* and no bound skips k* (its bounds are below sd*); its search radius
// is the loop's rule on the same grid bounds, so it finds the same triangle (a search's
// result does not depend on its radius once the nearest lies within it: pruning only drops
// nodes farther than that) and sets m = sd*, best = k*; later samples cannot go below sd*
// and ties do not replace it (strict <). The warm sample in its turn: its search would use
// radius min(m, hi) > sd_h (outside, lo >= 0) or max(-lo, hi) >= |sd_h| (maybe inside), so it
// would find sd_h exactly when sd_h < m or the radius reaches it anyway, and keep it exactly
// when sd_h < m: what the loop does without searching (a warm search that found nothing had
// |sd_h| >= its radius, so sd_h >= the m of then >= any later m). A pair culled by a bound
// has every sd >= d_max, which the loop also returns as {d_max, NO_SAMPLE}. The skipped
// samples are ones whose distance exceeds the running m: the loop would not have kept them
// either. tests/gpu/cull.rs checks the culled pairs equal the unculled ones bit for bit, on
// recorded clouds, and both against parry.
//
// Work counters: status[1] searches, status[2] BVH nodes popped, status[3] triangle tests,
// summed over the dispatch (u32, wrapping), read back by the host (GpuWeigher::last_work).
//
// CPU port, line by line: pair_distance_reference in src/distance/pair_distance.rs (its
// module docs give the argument in full), with the culling off; with it on the results are
// the same (above). The fast CPU backend (src/weigh/fast_cpu.rs over src/distance/fast.rs) is
// not a port: it returns the port's distances with less work (tests/cpu/distance/speed.rs).
// Independent reference: the parry3d backend, src/weigh/parry_ref.rs; tests/gpu/crosscheck.rs
// and tests/gpu/cull.rs compare this pass with it.
//
// Included after common/*.wgsl.

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<uniform> dispatch: DispatchParams;
@group(0) @binding(2) var<uniform> sets: array<SetRecord, MAX_SETS>;
@group(0) @binding(3) var<uniform> link_poses: array<Pose, MAX_LINKS>;
@group(0) @binding(4) var<uniform> set_active: array<vec4<u32>, MAX_SETS / 4u>;
@group(0) @binding(5) var<uniform> set_cull: array<SetCull, MAX_SETS>;
@group(0) @binding(6) var<uniform> cull_params: CullParams;
@group(0) @binding(7) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(8) var<storage, read> triangles: array<TriangleRecord>;
@group(0) @binding(9) var<storage, read> grid_values: array<f32>;
// Each set's points (xyz link frame, w = 0), then every set's cluster spheres (xyz centre
// link frame, w radius).
@group(0) @binding(10) var<storage, read> points: array<vec4<f32>>;
// This weighing's per-sample reference lower bounds (f32 bits, indexed like `points`), then
// one hint per pair (particle-major over the whole weighing, NO_SAMPLE: none).
@group(0) @binding(11) var<storage, read> cull: array<u32>;
@group(0) @binding(12) var<storage, read> particles: array<Pose>;
@group(0) @binding(13) var<storage, read_write> pairs: array<PairDistance>;
// [0]: STATUS_* bits; [1..4]: the work counters (header).
@group(0) @binding(14) var<storage, read_write> status: array<atomic<u32>, 4>;

fn is_set_active(j: u32) -> bool {
    return set_active[j / 4u][j % 4u] != 0u;
}

// The loop's search radius of a sample with grid bounds b under the running minimum m.
fn search_radius(b: vec2<f32>, m: f32) -> f32 {
    // Surely outside: only distances below m matter. Maybe inside: the bound guarantees a
    // triangle within max(-lo, hi), so the sign is never lost.
    return select(max(-b.x, b.y), min(m, b.y), b.x >= 0.0);
}

// The work of one pair, summed into the status counters once.
struct Work {
    searches: u32,
    nodes: u32,
    tests: u32,
}

fn pair_distance(particle: Pose, sample_set: SetRecord, j: u32, hint: u32) -> PairDistance {
    let d_max = scene.d_max;
    var result = PairDistance(d_max, NO_SAMPLE);
    // Link frame -> object frame.
    let t = pose_inverse_mul(particle, link_poses[sample_set.link]);
    let c = pose_apply(t, sample_set.centre);
    if (sqrt(box_distance2(c, scene.aabb_min, scene.aabb_max)) - sample_set.radius > d_max) {
        return result;
    }
    var m = d_max;
    let flags = cull_params.flags;
    let record = set_cull[j];
    if ((flags & CULL_BOUNDS) != 0u) {
        if (distance_bounds(c).x - sample_set.radius >= d_max) {
            return result;
        }
        // Every member s of a cluster (centre cc, radius rc) has sd(s) < hi(T cc) + rc.
        for (var ci = 0u; ci < record.cluster_count; ci = ci + 1u) {
            let sphere = points[record.cluster_first + ci];
            m = min(m, distance_bounds(pose_apply(t, sphere.xyz)).y + sphere.w);
        }
    }
    // The reference offset δ (CULL_REFERENCE), or -1: no reference bounds.
    var delta = -1.0;
    if ((flags & CULL_REFERENCE) != 0u && record.placed != 0u) {
        let spin = reference_spin(particle.rotation, cull_params.reference_rotation);
        delta = reference_delta(c, record, spin, sample_set.radius);
        if (record.lower_min - delta >= d_max) {
            return result;
        }
        m = min(m, record.upper_min + delta);
    }
    // The warm sample, searched before sample 0 (CULL_WARM), or NO_SAMPLE; then `warm_k` is
    // the sample whose result `warm_sd` (found: `warm_found`) the loop takes in its turn.
    var warm = select(NO_SAMPLE, hint, (flags & CULL_WARM) != 0u && hint < sample_set.point_count);
    var warm_k = NO_SAMPLE;
    var warm_found = false;
    var warm_sd = 0.0;
    var work = Work(0u, 0u, 0u);
    // One flat loop over the warm sample, the samples and traversal steps (see
    // common/bvh.wgsl for why); the warm sample takes the samples' branch.
    var k = 0u;
    var searching = false;
    var warming = false;
    var q: Query;
    loop {
        if (searching) {
            if (!query_step(&q)) {
                let hit = query_hit(&q);
                work.nodes = work.nodes + q.popped;
                work.tests = work.tests + q.tested;
                if (warming) {
                    // A cap now; the result is the sample's in its turn (header).
                    warm_found = hit.found;
                    warm_sd = hit.signed_distance;
                    if (hit.found) {
                        m = min(m, hit.signed_distance + WARM_EPS);
                    }
                    warming = false;
                } else {
                    if (hit.found && hit.signed_distance < m) {
                        m = hit.signed_distance;
                        result.sample_index = k;
                    }
                    k = k + 1u;
                }
                searching = false;
            }
        } else {
            let is_warm = warm != NO_SAMPLE;
            if (!is_warm && delta >= 0.0) {
                // The samples the reference bound rules out, in one go, before they are
                // placed (a tight loop: one iteration of the flat loop costs all its branches).
                loop {
                    if (k >= sample_set.point_count || k == warm_k) {
                        break;
                    }
                    if (bitcast<f32>(cull[sample_set.point_first + k]) - delta < m) {
                        break;
                    }
                    k = k + 1u;
                }
            }
            if (!is_warm && k >= sample_set.point_count) {
                break;
            }
            let index = sample_set.point_first + select(k, warm, is_warm);
            if (!is_warm && k == warm_k) {
                // Searched already: what its search now would keep (header).
                if (warm_found && warm_sd < m) {
                    m = warm_sd;
                    result.sample_index = k;
                }
                k = k + 1u;
            } else {
                let p = pose_apply(t, points[index].xyz);
                let b = distance_bounds(p);
                if (b.x < m) {
                    q = query_begin(p, search_radius(b, m));
                    searching = true;
                    warming = is_warm;
                    warm_k = select(warm_k, warm, is_warm);
                    work.searches = work.searches + 1u;
                } else if (!is_warm) {
                    // Cannot lower the minimum.
                    k = k + 1u;
                }
                warm = NO_SAMPLE;
            }
        }
    }
    atomicAdd(&status[1], work.searches);
    atomicAdd(&status[2], work.nodes);
    atomicAdd(&status[3], work.tests);
    result.distance = m;
    return result;
}

// Invocation g of a chunk of n particles weighs particle i = g % n with set j = g / n (set-
// major): neighbouring invocations run the same set's loop for neighbouring particles of a
// coherent cloud, so the lanes of a SIMD group take the same branches and stop together
// (particle-major, a group would wait for the slowest of 8 different sets). The pairs are
// written particle-major.
@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let g = gid.x;
    if (g >= dispatch.pair_count) {
        return;
    }
    let i = g % dispatch.particle_count;
    let j = g / dispatch.particle_count;
    let sample_set = sets[j];
    let pair = i * scene.set_count + j;
    if (sample_set.kind == SET_KIND_SENSOR && !is_set_active(j)) {
        pairs[pair] = PairDistance(scene.d_max, NO_SAMPLE);
        return;
    }
    let hint = cull[cull_params.hint_first + dispatch.first_particle * scene.set_count + pair];
    pairs[pair] = pair_distance(particles[i], sample_set, j, hint);
}
