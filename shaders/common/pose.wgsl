// Rigid transforms: unit quaternion (xyz, w) then translation, as src/pose.rs.

// A pose as the host writes it (Rust twin: pose::GpuPose); translation.w is padding.
struct Pose {
    rotation: vec4<f32>,
    translation: vec4<f32>,
}

// Rotates v by unit quaternion q: v + 2w(q×v) + 2 q×(q×v).
fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// Hamilton product a * b (first b, then a).
fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(
        a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz),
        a.w * b.w - dot(a.xyz, b.xyz),
    );
}

fn quat_conjugate(q: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(-q.xyz, q.w);
}

// inverse(a) * b: the frame of b expressed in the frame of a (e.g. link frame -> object frame).
fn pose_inverse_mul(a: Pose, b: Pose) -> Pose {
    let qa_inv = quat_conjugate(a.rotation);
    var out: Pose;
    out.rotation = normalize(quat_mul(qa_inv, b.rotation));
    out.translation = vec4<f32>(quat_rotate(qa_inv, b.translation.xyz - a.translation.xyz), 0.0);
    return out;
}

// Maps a point of the child frame into the parent frame.
fn pose_apply(t: Pose, p: vec3<f32>) -> vec3<f32> {
    return quat_rotate(t.rotation, p) + t.translation.xyz;
}
