//! The six coordinates the pose figures draw ([`super::trajectory`], [`super::in_palm`]): a
//! pose relative to a reference pose, in the reference's frame.

use glam::Vec3;

use crate::pose::Pose;

/// `pose` relative to `reference`, in the reference's frame: the translation of the object
/// centroid in mm (x, y, z), then the rotation vector in degrees (rx, ry, rz; the shorter
/// way round).
pub(super) fn coordinates(reference: &Pose, pose: &Pose, centroid: Vec3) -> [f32; 6] {
    let to_ref = reference.rotation.conjugate();
    let p = to_ref * (pose.transform_point(centroid) - reference.transform_point(centroid));
    let mut q = (to_ref * pose.rotation).normalize();
    if q.w < 0.0 {
        q = -q;
    }
    let r = q.to_scaled_axis();
    [
        p.x * 1e3,
        p.y * 1e3,
        p.z * 1e3,
        r.x.to_degrees(),
        r.y.to_degrees(),
        r.z.to_degrees(),
    ]
}
