// Closest triangle to a point within a radius: depth-first BVH2 traversal with an explicit
// stack, nearer child first, as a resumable query that does one step per call (one node or
// one triangle). Reads the module-scope bindings `nodes`, `triangles` and `status` (its word
// 0) declared by the pass that includes this file. CPU port: DistanceField::closest_counted in
// src/distance/query.rs (the same visiting order from an ordinary loop; the CPU adds a plane
// test that skips only triangles the exact test would reject).
//
// Why steps instead of one function with nested loops: on lavapipe (Mesa llvmpipe, LLVM 15)
// the sample loop around a nested traversal loop was seen to end early for some lanes when
// the lanes of a SIMD group diverged (1 pair in 100,000 on the bundled bottle lost its
// deepest samples). Driving the whole pair from one flat loop avoids nested divergent loops;
// the visiting order is unchanged.

const MAX_STACK: u32 = 32u;

// Squared distance from p to the box [lo, hi] (0 inside).
fn box_distance2(p: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let d = max(max(lo - p, p - hi), vec3<f32>(0.0));
    return dot(d, d);
}

// The state of one closest-triangle query.
struct Query {
    p: vec3<f32>,
    best_d2: f32,
    best_point: vec3<f32>,
    best_triangle: u32,
    best_region: u32,
    found: bool,
    sp: u32,
    // Triangles of the current leaf still to test: tri_next .. tri_end.
    tri_next: u32,
    tri_end: u32,
    // Work counters: nodes popped and triangles tested (pass 1 sums them per pair).
    popped: u32,
    tested: u32,
    stack: array<u32, MAX_STACK>,
}

struct Hit {
    found: bool,
    signed_distance: f32,
    triangle: u32,
}

// A query for the closest triangle strictly nearer than `radius`.
fn query_begin(p: vec3<f32>, radius: f32) -> Query {
    var q: Query;
    q.p = p;
    q.best_d2 = radius * radius;
    q.found = false;
    q.sp = 0u;
    q.tri_next = 0u;
    q.tri_end = 0u;
    q.popped = 0u;
    q.tested = 0u;
    let root = nodes[0];
    if (box_distance2(p, root.min, root.max) < q.best_d2) {
        q.stack[0] = 0u;
        q.sp = 1u;
    }
    return q;
}

fn query_push(q: ptr<function, Query>, node: u32) {
    if ((*q).sp < MAX_STACK) {
        (*q).stack[(*q).sp] = node;
        (*q).sp = (*q).sp + 1u;
    } else {
        // The host turns this into an error: the result may have missed a subtree.
        atomicOr(&status[0], STATUS_STACK_OVERFLOW);
    }
}

// One step: tests one triangle of the current leaf, or pops one node. False when done.
fn query_step(q: ptr<function, Query>) -> bool {
    if ((*q).tri_next < (*q).tri_end) {
        let t = (*q).tri_next;
        (*q).tri_next = t + 1u;
        (*q).tested = (*q).tested + 1u;
        let tri = triangles[t];
        let c = closest_on_triangle((*q).p, tri.a.xyz, tri.b.xyz, tri.c.xyz);
        let diff = (*q).p - c.point;
        let d2 = dot(diff, diff);
        if (d2 < (*q).best_d2) {
            (*q).best_d2 = d2;
            (*q).best_triangle = t;
            (*q).best_point = c.point;
            (*q).best_region = c.region;
            (*q).found = true;
        }
        return true;
    }
    if ((*q).sp == 0u) {
        return false;
    }
    (*q).sp = (*q).sp - 1u;
    (*q).popped = (*q).popped + 1u;
    let node = nodes[(*q).stack[(*q).sp]];
    // The best may have shrunk since this node was pushed.
    if (box_distance2((*q).p, node.min, node.max) >= (*q).best_d2) {
        return true;
    }
    if (node.count > 0u) {
        (*q).tri_next = node.first;
        (*q).tri_end = node.first + node.count;
        return true;
    }
    let first = nodes[node.first];
    let second = nodes[node.first + 1u];
    let d_first = box_distance2((*q).p, first.min, first.max);
    let d_second = box_distance2((*q).p, second.min, second.max);
    let second_nearer = d_second < d_first;
    let index_near = select(node.first, node.first + 1u, second_nearer);
    let index_far = select(node.first + 1u, node.first, second_nearer);
    let d_near = min(d_first, d_second);
    let d_far = select(d_second, d_first, second_nearer);
    // Farther first so the nearer is popped first.
    if (d_far < (*q).best_d2) {
        query_push(q, index_far);
    }
    if (d_near < (*q).best_d2) {
        query_push(q, index_near);
    }
    return true;
}

// The result of a finished query, signed by the pseudo-normal of the closest feature
// (>= 0 on the outer side).
fn query_hit(q: ptr<function, Query>) -> Hit {
    var hit: Hit;
    hit.found = (*q).found;
    hit.triangle = (*q).best_triangle;
    hit.signed_distance = 0.0;
    if ((*q).found) {
        let diff = (*q).p - (*q).best_point;
        let d = length(diff);
        let n = region_normal(triangles[(*q).best_triangle], (*q).best_region);
        hit.signed_distance = select(-d, d, dot(diff, n) >= 0.0);
    }
    return hit;
}
