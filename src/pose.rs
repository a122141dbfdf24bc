//! Rigid transforms (`Pose`), the se(3) exponential and logarithm, and the GPU layout of a pose.
//!
//! Convention: `Pose` maps points of a child frame into its parent frame,
//! `p_parent = rotation * p_child + translation`; `a * b` composes (first `b`, then `a`), so
//! `T_WL = T_WP * T_PL`. Twists are `[v, ω]` (metres, radians), `ω` the rotation vector.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// A rigid transform: rotation (unit quaternion) then translation, in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Unit quaternion, `[x, y, z, w]` when serialised.
    pub rotation: Quat,
    /// Translation in metres.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: Quat::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// A pose from its parts; the rotation is normalised.
    pub fn new(rotation: Quat, translation: Vec3) -> Self {
        Self {
            rotation: rotation.normalize(),
            translation,
        }
    }

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            rotation: Quat::IDENTITY,
            translation,
        }
    }

    /// A pure rotation.
    pub fn from_rotation(rotation: Quat) -> Self {
        Self::new(rotation, Vec3::ZERO)
    }

    /// URDF `<origin xyz rpy>`: fixed-axis roll (x), pitch (y), yaw (z), i.e. `Rz·Ry·Rx`.
    pub fn from_xyz_rpy(xyz: [f32; 3], rpy: [f32; 3]) -> Self {
        let rotation = Quat::from_rotation_z(rpy[2])
            * Quat::from_rotation_y(rpy[1])
            * Quat::from_rotation_x(rpy[0]);
        Self::new(rotation, Vec3::from(xyz))
    }

    /// The inverse transform (parent to child).
    pub fn inverse(&self) -> Pose {
        let inv = self.rotation.conjugate();
        Pose {
            rotation: inv,
            translation: -(inv * self.translation),
        }
    }

    /// Maps a point of the child frame into the parent frame.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }

    /// Rotates a direction of the child frame into the parent frame.
    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation * v
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation.is_finite() && self.translation.is_finite()
    }

    /// Position distance in metres and rotation angle in radians between two poses.
    pub fn distance_to(&self, other: &Pose) -> (f32, f32) {
        let dp = (self.translation - other.translation).length();
        let dq = (self.rotation.conjugate() * other.rotation).normalize();
        let angle = 2.0 * dq.w.abs().min(1.0).acos();
        (dp, angle)
    }

    /// The se(3) exponential of a twist `[v, ω]`, with the rotation about the frame origin.
    pub fn exp(twist: [f32; 6]) -> Pose {
        let v = Vec3::new(twist[0], twist[1], twist[2]);
        let w = Vec3::new(twist[3], twist[4], twist[5]);
        let theta = w.length();
        let rotation = Quat::from_scaled_axis(w);
        // V = I + (1-cos θ)/θ² [ω]x + (θ - sin θ)/θ³ [ω]x², with series near θ = 0.
        let (b, c) = if theta < 1e-4 {
            (
                0.5 - theta * theta / 24.0,
                1.0 / 6.0 - theta * theta / 120.0,
            )
        } else {
            let t2 = theta * theta;
            (
                (1.0 - theta.cos()) / t2,
                (theta - theta.sin()) / (t2 * theta),
            )
        };
        let wxv = w.cross(v);
        let translation = v + b * wxv + c * w.cross(wxv);
        Pose::new(rotation, translation)
    }

    /// The se(3) logarithm: the twist `[v, ω]` whose [`Pose::exp`] is this pose.
    pub fn log(&self) -> [f32; 6] {
        let q = if self.rotation.w < 0.0 {
            -self.rotation
        } else {
            self.rotation
        };
        let w = q.to_scaled_axis();
        let theta = w.length();
        // V⁻¹ = I - ½[ω]x + (1/θ²)(1 - (θ sin θ)/(2(1 - cos θ)))[ω]x²
        let d = if theta < 1e-4 {
            1.0 / 12.0 + theta * theta / 720.0
        } else {
            (1.0 - theta * theta.sin() / (2.0 * (1.0 - theta.cos()))) / (theta * theta)
        };
        let t = self.translation;
        let wxt = w.cross(t);
        let v = t - 0.5 * wxt + d * w.cross(wxt);
        [v.x, v.y, v.z, w.x, w.y, w.z]
    }

    /// The GPU layout of this pose.
    pub fn to_gpu(&self) -> GpuPose {
        GpuPose {
            rotation: self.rotation.to_array(),
            translation: [
                self.translation.x,
                self.translation.y,
                self.translation.z,
                0.0,
            ],
        }
    }
}

impl std::ops::Mul for Pose {
    type Output = Pose;
    fn mul(self, rhs: Pose) -> Pose {
        Pose {
            rotation: (self.rotation * rhs.rotation).normalize(),
            translation: self.rotation * rhs.translation + self.translation,
        }
    }
}

/// A pose as the shaders read it. WGSL mirror: `struct Pose` in `shaders/common/pose.wgsl`,
/// kept equal by the naga layout test in `tests/gpu/layout.rs`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuPose {
    /// Unit quaternion `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// Translation `[x, y, z, 0]` in metres (w is padding).
    pub translation: [f32; 4],
}

/// A unit vector drawn uniformly on the sphere (rejection sampling in the unit ball), for
/// the simulation's random axes and directions.
pub fn random_unit<R: rand::Rng>(rng: &mut R) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let l = v.length();
        if l > 1e-3 && l <= 1.0 {
            return v / l;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        let twist = [0.01, -0.02, 0.03, 0.3, -0.2, 0.5];
        let back = Pose::exp(twist).log();
        for (a, b) in twist.iter().zip(back.iter()) {
            assert!((a - b).abs() < 1e-5, "{twist:?} vs {back:?}");
        }
    }

    #[test]
    fn inverse_composes_to_identity() {
        let p = Pose::from_xyz_rpy([0.1, 0.2, -0.3], [0.3, -0.7, 1.1]);
        let id = p * p.inverse();
        assert!(id.translation.length() < 1e-6);
        assert!(id.rotation.angle_between(Quat::IDENTITY) < 1e-3);
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        // Roll 90° then yaw 90°: x stays on... compose by hand: Rz(90)·Rx(90) maps y to z then z stays z.
        let p = Pose::from_xyz_rpy(
            [0.0; 3],
            [
                std::f32::consts::FRAC_PI_2,
                0.0,
                std::f32::consts::FRAC_PI_2,
            ],
        );
        let y = p.transform_vector(Vec3::Y);
        assert!((y - Vec3::Z).length() < 1e-6, "{y}");
        let x = p.transform_vector(Vec3::X);
        assert!((x - Vec3::Y).length() < 1e-6, "{x}");
    }
}
