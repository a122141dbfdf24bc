// Closest triangle to a point within a radius: depth-first BVH2 traversal with an explicit
// stack, nearer child first. Reads the module-scope bindings `nodes`, `triangles` and
// `status` declared by the pass that includes this file.

const MAX_STACK: u32 = 32u;

// Squared distance from p to the box [lo, hi] (0 inside).
fn box_distance2(p: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let d = max(max(lo - p, p - hi), vec3<f32>(0.0));
    return dot(d, d);
}

struct Hit {
    found: bool,
    signed_distance: f32,
    triangle: u32,
}

// The closest triangle strictly nearer than `radius`, with the signed distance from the
// pseudo-normal of the closest feature (>= 0 on the outer side). Stack overflow sets
// STATUS_STACK_OVERFLOW in `status` (the host then reports an error) and drops the node.
fn closest(p: vec3<f32>, radius: f32) -> Hit {
    var best_d2 = radius * radius;
    var best_triangle = 0u;
    var best_point = vec3<f32>(0.0);
    var best_region = 0u;
    var found = false;
    var stack: array<u32, MAX_STACK>;
    var sp = 0u;
    let root = nodes[0];
    if (box_distance2(p, root.min, root.max) < best_d2) {
        stack[0] = 0u;
        sp = 1u;
    }
    while (sp > 0u) {
        sp = sp - 1u;
        let node = nodes[stack[sp]];
        // The best may have shrunk since this node was pushed.
        if (box_distance2(p, node.min, node.max) >= best_d2) {
            continue;
        }
        if (node.count == 0u) {
            let near = nodes[node.first];
            let far = nodes[node.first + 1u];
            let d_first = box_distance2(p, near.min, near.max);
            let d_second = box_distance2(p, far.min, far.max);
            var index_near = node.first;
            var index_far = node.first + 1u;
            var d_near = d_first;
            var d_far = d_second;
            if (d_second < d_first) {
                index_near = node.first + 1u;
                index_far = node.first;
                d_near = d_second;
                d_far = d_first;
            }
            // Farther first so the nearer is popped first.
            if (d_far < best_d2) {
                if (sp < MAX_STACK) {
                    stack[sp] = index_far;
                    sp = sp + 1u;
                } else {
                    atomicOr(&status, STATUS_STACK_OVERFLOW);
                }
            }
            if (d_near < best_d2) {
                if (sp < MAX_STACK) {
                    stack[sp] = index_near;
                    sp = sp + 1u;
                } else {
                    atomicOr(&status, STATUS_STACK_OVERFLOW);
                }
            }
        } else {
            for (var t = node.first; t < node.first + node.count; t = t + 1u) {
                let tri = triangles[t];
                let q = closest_on_triangle(p, tri.a.xyz, tri.b.xyz, tri.c.xyz);
                let diff = p - q.point;
                let d2 = dot(diff, diff);
                if (d2 < best_d2) {
                    best_d2 = d2;
                    best_triangle = t;
                    best_point = q.point;
                    best_region = q.region;
                    found = true;
                }
            }
        }
    }
    var hit: Hit;
    hit.found = found;
    hit.triangle = best_triangle;
    hit.signed_distance = 0.0;
    if (found) {
        let diff = p - best_point;
        let d = length(diff);
        let n = region_normal(triangles[best_triangle], best_region);
        hit.signed_distance = select(-d, d, dot(diff, n) >= 0.0);
    }
    return hit;
}
