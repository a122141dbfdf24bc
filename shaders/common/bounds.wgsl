// Bounds on the signed distance of a point from the bounds grid (the signed distance is
// 1-Lipschitz): lo <= sd(p) <= hi. Reads `scene` and `grid_values` of the including pass.
// CPU port: DistanceField::bounds in src/distance/query.rs.

// Slack for the grid values' rounding, metres.
const GRID_EPS: f32 = 1e-6;
// Stands for +inf (WGSL has no infinity literal); far above any distance in metres.
const FAR: f32 = 1e30;

fn distance_bounds(p: vec3<f32>) -> vec2<f32> {
    let g = scene.grid;
    let top = g.origin + g.cell * vec3<f32>(g.dims - vec3<u32>(1u));
    if (any(p < g.origin) || any(p > top)) {
        return vec2<f32>(sqrt(box_distance2(p, scene.aabb_min, scene.aabb_max)), FAR);
    }
    // Nearest node, rounding half away from zero like Rust's f32::round (coordinates >= 0 here).
    let fi = floor((p - g.origin) / g.cell + vec3<f32>(0.5));
    let n = min(vec3<u32>(max(fi, vec3<f32>(0.0))), g.dims - vec3<u32>(1u));
    let value = grid_values[n.x + g.dims.x * (n.y + g.dims.y * n.z)];
    let e = length(p - (g.origin + g.cell * vec3<f32>(n)));
    return vec2<f32>(value - e - GRID_EPS, value + e + GRID_EPS);
}
