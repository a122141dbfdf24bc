//! A pinhole camera: look-at view, perspective projection (wgpu's depth range 0..1) and the
//! pixel a world point lands on, so that tests can find what the frame drew where.

use glam::{Mat4, Vec3, Vec4Swizzles};
use inhand::hand::HandModel;
use inhand::object::ObjectModel;
use inhand::Pose;

/// A perspective camera looking from `eye` at `target`, metres, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position of the eye.
    pub eye: Vec3,
    /// The point at the image centre.
    pub target: Vec3,
    /// Which way is up in the image (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Image size in pixels (width, height).
    pub size: (u32, u32),
}

impl Camera {
    /// A camera that sees the sphere (`centre`, `radius`) whole, looking from direction
    /// `from` (towards the eye, need not be unit) with `up` as the image's up.
    pub fn framing(centre: Vec3, radius: f32, from: Vec3, up: Vec3, size: (u32, u32)) -> Self {
        let fov_y = 40f32.to_radians();
        let aspect = size.0 as f32 / size.1 as f32;
        // The sphere fits the narrower of the two fields of view.
        let half = (fov_y * 0.5).tan().min((fov_y * 0.5).tan() * aspect);
        let distance = radius / half.atan().sin();
        Self {
            eye: centre + from.normalize() * distance,
            target: centre,
            up,
            fov_y,
            size,
        }
    }

    /// World to clip space.
    pub fn view_proj(&self) -> Mat4 {
        let distance = (self.eye - self.target).length();
        let aspect = self.size.0 as f32 / self.size.1 as f32;
        let near = (distance * 0.05).max(1e-3);
        let far = distance * 4.0;
        // Right-handed, depth 0..1 and y up in NDC: wgpu's clip space (glam's "directx").
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, near, far)
            * glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// Where `point` lands in the image: pixel coordinates (x right, y down; the centre of
    /// pixel (i, j) is at (i + 0.5, j + 0.5)), or `None` behind the eye.
    pub fn project(&self, point: Vec3) -> Option<(f32, f32)> {
        let clip = self.view_proj() * point.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.xy() / clip.w;
        Some((
            (ndc.x * 0.5 + 0.5) * self.size.0 as f32,
            (0.5 - ndc.y * 0.5) * self.size.1 as f32,
        ))
    }

    /// The unit vectors of the image's right and up directions in the world.
    pub fn image_axes(&self) -> (Vec3, Vec3) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        (right, right.cross(forward))
    }
}

/// The example's view of a grasp: the links (their bounding spheres at `link_poses`) and the
/// object's box at `object_pose` all in view, seen from behind the back of the hand, the
/// fingers pointing up in the image and wrapped round the object.
pub fn grasp_view(
    hand: &HandModel,
    link_poses: &[Pose],
    object: &ObjectModel,
    object_pose: &Pose,
    palm: &Pose,
    size: (u32, u32),
) -> Camera {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (pose, link) in link_poses.iter().zip(&hand.links) {
        if let Some(g) = &link.geometry {
            let c = pose.transform_point(g.centre);
            (lo, hi) = (lo.min(c - g.radius), hi.max(c + g.radius));
        }
    }
    let (a, b) = object.mesh.aabb();
    for corner in 0..8 {
        let p = Vec3::new(
            if corner & 1 == 0 { a.x } else { b.x },
            if corner & 2 == 0 { a.y } else { b.y },
            if corner & 4 == 0 { a.z } else { b.z },
        );
        let p = object_pose.transform_point(p);
        (lo, hi) = (lo.min(p), hi.max(p));
    }
    let centre = 0.5 * (lo + hi);
    // The box's half diagonal overstates the scene's extent; 0.85 of it still frames it.
    let radius = 0.85 * 0.5 * (hi - lo).length();
    // Palm frame: +x towards the fingers, +z the palm normal (the object's side).
    let from = palm.rotation * Vec3::new(0.35, -0.6, -1.0);
    Camera::framing(centre, radius, from, palm.rotation * Vec3::X, size)
}
