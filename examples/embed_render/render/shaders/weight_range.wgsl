// The host's compute pass between the weighing and the drawing: the largest and smallest
// log-weight of the drawn particles, from the weigher's log-weight buffer bound as read-only
// storage (the binding spans exactly the particles). One workgroup: each invocation strides
// over the buffer, then a tree reduction in workgroup memory. max/min are exact, so the
// result does not depend on the order.

const GROUP: u32 = 256u;

@group(0) @binding(0) var<storage, read> log_weights: array<f32>;
@group(0) @binding(1) var<storage, read_write> range: WeightRange;

var<workgroup> highest: array<f32, GROUP>;
var<workgroup> lowest: array<f32, GROUP>;

@compute @workgroup_size(GROUP)
fn main(@builtin(local_invocation_index) lane: u32) {
    let n = arrayLength(&log_weights);
    var hi = -3.0e38;
    var lo = 3.0e38;
    for (var i = lane; i < n; i = i + GROUP) {
        hi = max(hi, log_weights[i]);
        lo = min(lo, log_weights[i]);
    }
    highest[lane] = hi;
    lowest[lane] = lo;
    workgroupBarrier();
    for (var stride = GROUP / 2u; stride > 0u; stride = stride / 2u) {
        if (lane < stride) {
            highest[lane] = max(highest[lane], highest[lane + stride]);
            lowest[lane] = min(lowest[lane], lowest[lane + stride]);
        }
        workgroupBarrier();
    }
    if (lane == 0u) {
        range.max_log_weight = highest[0];
        range.min_log_weight = lowest[0];
        range.count = n;
        range._pad = 0u;
    }
}
