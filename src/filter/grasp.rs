//! The grasp matrix (paper II.C, eq. 7, 14, 15): from the motion of sticking contacts to the
//! object's motion, by an SVD pseudo-inverse with a rank tolerance.
//!
//! For contacts `c_k` (world frame) moving by `Δc_k`, and an object centre `o`, the linear
//! contact model is `Δc_k ≈ v + ω × (c_k − o)`: a stack of 3x6 blocks `[I, −[c_k − o]×]`, the
//! transposed grasp matrix `Gᵀ`. Its least-squares, minimum-norm solution is `G⁺ᵀ · stack(Δc)`.
//! One or two contacts (or collinear ones) leave `Gᵀ` rank-deficient; singular values below
//! `rank_tolerance · σ_max` are treated as zero, which gives the minimum-norm twist (a single
//! contact mostly translates the object, because rotating it moves the contact only by the
//! lever arm, a few centimetres per radian).
//!
//! The paper's eq. 15 replaces velocities by small displacements, which is first order in the
//! rotation. A finger turning by 0.05 rad per step would then leave a second-order error of
//! about 60 µm per step on a 5 cm lever. [`GraspSolver::solve`] therefore refines the linear
//! answer with a few Gauss-Newton steps on the exact rigid model `c_k' = o + v + R(c_k − o)`;
//! each step is the same pseudo-inverse at the moved points, so the rank handling is unchanged
//! and an exactly rigid motion of three or more non-collinear contacts is recovered exactly.
//! Everything is computed in f64 (nalgebra) on the 6x6 normal matrix `G Gᵀ`, whose singular
//! values are the squares of those of `Gᵀ` (so the tolerance is squared too).

use glam::{DQuat, DVec3, Vec3};
use nalgebra::{Matrix6, Vector6};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// One sticking contact, world frame, metres: where it was and where its link carried it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMotion {
    /// The contact point at the previous step (world frame).
    pub point_before_world: Vec3,
    /// The same link point at this step (world frame).
    pub point_after_world: Vec3,
}

/// An object motion about a centre `o`, world frame: `p ↦ o + translation + R(rotation)(p − o)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CentredTwist {
    /// Displacement of the centre, metres.
    pub translation: DVec3,
    /// Rotation vector (axis times angle), radians.
    pub rotation: DVec3,
}

impl CentredTwist {
    /// The world-frame rigid motion `translate(o + v) · rot(ω) · translate(−o)`.
    pub fn to_pose(&self, centre_world: Vec3) -> Pose {
        let o = centre_world.as_dvec3();
        let rotation = DQuat::from_scaled_axis(self.rotation);
        let translation = o + self.translation - rotation * o;
        Pose::new(rotation.as_quat(), translation.as_vec3())
    }

    /// True for the zero motion.
    pub fn is_zero(&self) -> bool {
        self.translation == DVec3::ZERO && self.rotation == DVec3::ZERO
    }
}

/// Solves the object motion from contact motions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspSolver {
    /// Singular values of the stacked contact matrix `Gᵀ` below `rank_tolerance · σ_max` count
    /// as zero (metre-radian units: with contacts ~5 cm from the centre, 1e-3 ignores rotations
    /// that the contacts pin down with less than ~1 mm of leverage, e.g. about their own line).
    pub rank_tolerance: f64,
    /// Gauss-Newton refinements on the exact rigid model after the linear solution (0: the
    /// paper's linear eq. 15 only).
    pub refine_iterations: u32,
}

impl Default for GraspSolver {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-3,
            refine_iterations: 3,
        }
    }
}

/// Residual below which the refinement stops, metres (far below f32 resolution of poses).
const REFINE_STOP_M: f64 = 1e-12;

impl GraspSolver {
    /// The paper's linear solution: the minimum-norm least-squares twist of
    /// `Δc_k = v + ω × (c_k − o)`. No contacts: zero.
    pub fn solve_linear(&self, contacts: &[ContactMotion], centre_world: Vec3) -> CentredTwist {
        let o = centre_world.as_dvec3();
        let points: Vec<(DVec3, DVec3)> = contacts
            .iter()
            .map(|c| {
                let before = c.point_before_world.as_dvec3();
                (before, c.point_after_world.as_dvec3() - before)
            })
            .collect();
        self.solve_increment(&points, o)
    }

    /// The linear solution refined on the exact rigid model (module docs). No contacts: zero.
    pub fn solve(&self, contacts: &[ContactMotion], centre_world: Vec3) -> CentredTwist {
        let mut twist = self.solve_linear(contacts, centre_world);
        if contacts.is_empty() {
            return twist;
        }
        let o = centre_world.as_dvec3();
        let mut rotation = DQuat::from_scaled_axis(twist.rotation);
        let mut moved: Vec<(DVec3, DVec3)> = Vec::with_capacity(contacts.len());
        for _ in 0..self.refine_iterations {
            let centre_now = o + twist.translation;
            moved.clear();
            let mut worst = 0.0f64;
            for c in contacts {
                let before = c.point_before_world.as_dvec3();
                let predicted = centre_now + rotation * (before - o);
                let residual = c.point_after_world.as_dvec3() - predicted;
                worst = worst.max(residual.length());
                moved.push((predicted, residual));
            }
            if worst < REFINE_STOP_M {
                break;
            }
            let step = self.solve_increment(&moved, centre_now);
            twist.translation += step.translation;
            rotation = (DQuat::from_scaled_axis(step.rotation) * rotation).normalize();
        }
        twist.rotation = rotation.to_scaled_axis();
        twist
    }

    /// Minimum-norm solution of `d_k = v + ω × (p_k − o)` for `(p_k, d_k)` pairs.
    fn solve_increment(&self, points: &[(DVec3, DVec3)], o: DVec3) -> CentredTwist {
        if points.is_empty() {
            return CentredTwist::default();
        }
        // Normal equations of the stacked blocks B_k = [I, S_k], S_k = −[r]×:
        // BᵀB = [[I, S], [Sᵀ, SᵀS]] with Sᵀ = [r]×, SᵀS = |r|² I − r rᵀ; Bᵀd = [d, r × d].
        let mut normal = Matrix6::<f64>::zeros();
        let mut rhs = Vector6::<f64>::zeros();
        for &(p, d) in points {
            let r = p - o;
            let skew = [[0.0, -r.z, r.y], [r.z, 0.0, -r.x], [-r.y, r.x, 0.0]];
            let rr = r.length_squared();
            let rxd = r.cross(d);
            for a in 0..3 {
                normal[(a, a)] += 1.0;
                for b in 0..3 {
                    // Top-right S = −[r]×, bottom-left Sᵀ = [r]×.
                    normal[(a, 3 + b)] -= skew[a][b];
                    normal[(3 + a, b)] += skew[a][b];
                    let rot = if a == b { rr } else { 0.0 } - r[a] * r[b];
                    normal[(3 + a, 3 + b)] += rot;
                }
                rhs[a] += d[a];
                rhs[3 + a] += rxd[a];
            }
        }
        let svd = normal.svd(true, true);
        let largest = svd.singular_values.max();
        if largest <= 0.0 || !largest.is_finite() {
            return CentredTwist::default();
        }
        // σ(GGᵀ) = σ(Gᵀ)², so the tolerance on Gᵀ's singular values is squared here.
        let eps = self.rank_tolerance * self.rank_tolerance * largest;
        let x = match svd.solve(&rhs, eps) {
            Ok(x) => x,
            Err(_) => return CentredTwist::default(),
        };
        CentredTwist {
            translation: DVec3::new(x[0], x[1], x[2]),
            rotation: DVec3::new(x[3], x[4], x[5]),
        }
    }
}
