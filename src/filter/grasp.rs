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
//!
//! Sliding contacts (an addition to the paper): a contact that knows the object's surface
//! normal `n_k` there may weigh the tangential part of its displacement by
//! [`GraspSolver::tangential_weight`] `w` instead of 1, i.e. each block's rows are weighted by
//! `W_k = n nᵀ + w²(I − n nᵀ)`. The normal part is a hard fact (a finger can neither enter nor
//! leave the object it presses), the tangential part only holds while friction holds: a finger
//! wrapped around an object rolls and slides on it as the object turns, and a sticking model
//! then drags the object along with the slip. `w = 1` is the paper's sticking contact; `w < 1`
//! lets the normal rows decide what they determine, and the tangential rows fill in the rest
//! (e.g. a pinch's motion along the fingers' common line).
//!
//! Sliding is slow creep, not a free pass: [`GraspSolver::solve_with_slip_budget`] lets a
//! contact slide only while its tangential slip in the solved motion stays within a budget
//! (the tracker's: [`GraspSolver::slip_speed_m_per_s`] times the step). A contact beyond it is
//! solved again as sticking (weight 1), until no contact changes (contacts only ever switch
//! from sliding to sticking, so this ends). Why: a wrapped thumb that cannot follow a slow
//! tilt creeps along the bottle by micrometres per step, and must not drag the estimate with
//! it; fingers that curl centimetres per second (closing on an object that is gone) drag what
//! they hold, and a model that let them slip would squeeze the estimate out of the hand as a
//! consistent explanation instead of reporting that no pose fits.
//!
//! Most contacts of a grasp stick and a few creep, so the sliding contacts' tangential
//! weights are also robust (an M-estimator): `w_k = w / √(1 + (s_k / (c·σ̂))²)` with `s_k`
//! the contact's tangential slip in the current solution, `σ̂ = 1.4826 · median(s)` and the
//! Cauchy constant `c = 2.385`. Without it the tangential rows of a creeping thumb and of
//! three sticking fingers count alike wherever the normal rows cannot decide (a box pinched
//! between parallel faces: its in-plane motion), and the estimate follows the thumb by 2/5.
//! Contacts that all agree (a rigid motion) keep their weights' answer exactly. The slips are
//! those of the linear solutions (the refinement runs once, with the final weights), which is
//! exact to ~r·θ²/2 per step: 0.03 µm for a milliradian step 6 cm from the centre.

use glam::{DQuat, DVec3, Vec3};
use std::ops::AddAssign;

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// One contact, world frame, metres: where it was, where its link carried it, and the
/// object's surface normal there (for sliding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMotion {
    /// The contact point at the previous step (world frame).
    pub point_before_world: Vec3,
    /// The same link point at this step (world frame).
    pub point_after_world: Vec3,
    /// The object's outward unit surface normal at the contact at the previous step (world
    /// frame), or zero when unknown (then every direction weighs 1: a sticking contact).
    pub normal_world: Vec3,
    /// How much this contact counts against the others, in (0, 1]: 1 for a contact whose
    /// position is as certain as the model's ([`contact_information`] of its position σ).
    pub information: f64,
}

/// The position σ (metres) at which a contact counts half: the scale of the tactile threshold
/// and of a contact's slip within a step, below which the joints' uncertainty does not matter.
pub const CONTACT_SIGMA_REFERENCE_M: f64 = 0.0005;

/// A contact's weight from its position σ (metres, from the joints' σ through the finger's
/// kinematics, see `filter::uncertainty`): `1 / (1 + (σ / σ_ref)²)` with σ_ref =
/// [`CONTACT_SIGMA_REFERENCE_M`], so a fingertip at the end of an uncertain finger says less
/// about the object's motion than a contact near the palm. 1 for σ = 0.
pub fn contact_information(sigma_m: f32) -> f64 {
    let r = f64::from(sigma_m) / CONTACT_SIGMA_REFERENCE_M;
    1.0 / (1.0 + r * r)
}

impl ContactMotion {
    /// A contact whose surface normal is unknown (a sticking contact in every direction).
    pub fn sticking(point_before_world: Vec3, point_after_world: Vec3) -> Self {
        Self {
            point_before_world,
            point_after_world,
            normal_world: Vec3::ZERO,
            information: 1.0,
        }
    }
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

/// Solves the object motion from contact motions. Fields missing from a serialised solver take
/// their defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspSolver {
    /// Singular values of the stacked contact matrix `Gᵀ` below `rank_tolerance · σ_max` count
    /// as zero (metre-radian units: with contacts ~5 cm from the centre, 1e-3 ignores rotations
    /// that the contacts pin down with less than ~1 mm of leverage, e.g. about their own line).
    pub rank_tolerance: f64,
    /// Gauss-Newton refinements on the exact rigid model after the linear solution (0: the
    /// paper's linear eq. 15 only).
    pub refine_iterations: u32,
    /// Weight `w` in [0, 1] of a sliding contact's displacement along the surface against
    /// its displacement along the normal (module docs; contacts without a normal weigh 1 in
    /// every direction). 1: the paper's sticking contacts. Default 0.2.
    pub tangential_weight: f64,
    /// The fastest a contact may creep along the surface and still count as sliding, metres
    /// per second (module docs); faster contacts stick. Default 0.005 (0.25 mm per step at
    /// 20 Hz: the simulated Allegro thumb creeps 0.16 mm/s along the tilting bottle, fingers
    /// closing on nothing move ~75 mm/s).
    pub slip_speed_m_per_s: f64,
}

impl Default for GraspSolver {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-3,
            refine_iterations: 3,
            tangential_weight: 0.2,
            slip_speed_m_per_s: 0.005,
        }
    }
}

/// Residual below which the refinement stops, metres (far below f32 resolution of poses).
const REFINE_STOP_M: f64 = 1e-12;

/// Passes of the slip budget and the robust reweighting of sliding contacts.
const ROBUST_PASSES: usize = 3;

/// Cauchy constant of the robust tangential weights, in units of the robust scale (95 %
/// efficiency at Gaussian residuals: the textbook value).
const CAUCHY_C: f64 = 2.385;

/// Smallest robust scale, metres: contacts that agree to a tenth of a micrometre are all
/// inliers (f32 poses resolve ~0.03 µm at 0.3 m).
const MIN_SCALE_M: f64 = 1e-7;

/// The Cauchy scale `c · 1.4826 · median(slips)` (at least [`MIN_SCALE_M`]).
fn robust_scale(slips: &[f64]) -> f64 {
    let mut sorted = slips.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    CAUCHY_C * (1.4826 * median).max(MIN_SCALE_M)
}

impl GraspSolver {
    /// The paper's linear solution: the minimum-norm least-squares twist of
    /// `Δc_k = v + ω × (c_k − o)`, every contact weighted as [`GraspSolver::tangential_weight`]
    /// says (no slip budget). No contacts: zero.
    pub fn solve_linear(&self, contacts: &[ContactMotion], centre_world: Vec3) -> CentredTwist {
        let weights = self.initial_weights(contacts);
        self.solve_weighted_linear(contacts, &weights, centre_world.as_dvec3())
    }

    /// The linear solution refined on the exact rigid model (module docs), without a slip
    /// budget: every contact with a normal slides. No contacts: zero.
    pub fn solve(&self, contacts: &[ContactMotion], centre_world: Vec3) -> CentredTwist {
        self.solve_with_slip_budget(contacts, centre_world, f64::INFINITY)
    }

    /// Like [`GraspSolver::solve`], but a contact whose tangential slip in the solved motion
    /// exceeds `slip_budget_m` (metres) sticks (module docs). No contacts: zero.
    pub fn solve_with_slip_budget(
        &self,
        contacts: &[ContactMotion],
        centre_world: Vec3,
        slip_budget_m: f64,
    ) -> CentredTwist {
        if contacts.is_empty() {
            return CentredTwist::default();
        }
        let o = centre_world.as_dvec3();
        // A contact's tangential weight; 1 means it sticks (no normal, or beyond the budget).
        let sliding = self.tangential_weight.clamp(0.0, 1.0);
        let mut weights = self.initial_weights(contacts);
        let mut twist = self.solve_weighted_linear(contacts, &weights, o);
        let mut slips = Vec::with_capacity(contacts.len());
        // Each pass sticks the contacts beyond the budget, reweighs the sliding ones robustly
        // and solves again; it ends after ROBUST_PASSES passes once no contact was newly
        // stuck. A stuck contact never slides again, so that happens within
        // ROBUST_PASSES + contacts passes.
        for pass in 1.. {
            if weights.iter().all(|&w| w >= 1.0) {
                break;
            }
            let motion = twist.to_pose(centre_world);
            slips.clear();
            slips.extend(contacts.iter().map(|c| tangential_slip(c, &motion)));
            let mut newly_stuck = false;
            for (slip, w) in slips.iter().zip(&mut weights) {
                if *w < 1.0 && *slip > slip_budget_m {
                    *w = 1.0;
                    newly_stuck = true;
                }
            }
            if pass > ROBUST_PASSES && !newly_stuck {
                break;
            }
            let scale = robust_scale(&slips);
            for (slip, w) in slips.iter().zip(&mut weights) {
                if *w < 1.0 {
                    let r = slip / scale;
                    *w = sliding / (1.0 + r * r).sqrt();
                }
            }
            twist = self.solve_weighted_linear(contacts, &weights, o);
        }
        let mut rotation = DQuat::from_scaled_axis(twist.rotation);
        for _ in 0..self.refine_iterations {
            let centre_now = o + twist.translation;
            // Each contact at the current motion: where its object point went, how far its
            // link point is from there, and the normal turned with the object.
            let moved = contacts.iter().zip(&weights).map(|(c, &w)| {
                let before = c.point_before_world.as_dvec3();
                let predicted = centre_now + rotation * (before - o);
                Row {
                    point: predicted,
                    displacement: c.point_after_world.as_dvec3() - predicted,
                    normal: rotation * c.normal_world.as_dvec3(),
                    tangential_weight: w,
                    information: c.information,
                }
            });
            let worst = moved
                .clone()
                .map(|row| row.displacement.length())
                .fold(0.0, f64::max);
            if worst < REFINE_STOP_M {
                break;
            }
            let step = self.solve_increment(moved, centre_now);
            twist.translation += step.translation;
            rotation = (DQuat::from_scaled_axis(step.rotation) * rotation).normalize();
        }
        twist.rotation = rotation.to_scaled_axis();
        twist
    }

    /// Every contact's tangential weight before the slip budget: `tangential_weight` where
    /// the normal is known, 1 where it is not.
    fn initial_weights(&self, contacts: &[ContactMotion]) -> Vec<f64> {
        let w = self.tangential_weight.clamp(0.0, 1.0);
        contacts
            .iter()
            .map(|c| {
                if c.normal_world.length_squared() > 0.0 {
                    w
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// The linear solution with the given per-contact tangential weights.
    fn solve_weighted_linear(
        &self,
        contacts: &[ContactMotion],
        weights: &[f64],
        o: DVec3,
    ) -> CentredTwist {
        let rows = contacts.iter().zip(weights).map(|(c, &w)| {
            let before = c.point_before_world.as_dvec3();
            Row {
                point: before,
                displacement: c.point_after_world.as_dvec3() - before,
                normal: c.normal_world.as_dvec3(),
                tangential_weight: w,
                information: c.information,
            }
        });
        self.solve_increment(rows, o)
    }

    /// Weighted minimum-norm solution of `d_k = v + ω × (p_k − o)` for the rows' points `p_k`
    /// and displacements `d_k`.
    fn solve_increment(&self, rows: impl Iterator<Item = Row>, o: DVec3) -> CentredTwist {
        // Normal equations of the stacked blocks B_k = [I, S_k], S_k = −[r]×, each weighted
        // by W_k: Σ BᵀWB x = Σ BᵀW d, with BᵀWB = [[W, WS], [SᵀW, SᵀWS]].
        let mut normal = Matrix6::<f64>::zeros();
        let mut rhs = Vector6::<f64>::zeros();
        for row in rows {
            let r = row.point - o;
            let s = Matrix3::new(0.0, r.z, -r.y, -r.z, 0.0, r.x, r.y, -r.x, 0.0);
            let w = row.weight();
            let d = Vector3::new(row.displacement.x, row.displacement.y, row.displacement.z);
            let ws = w * s;
            let wd = w * d;
            normal.fixed_view_mut::<3, 3>(0, 0).add_assign(&w);
            normal.fixed_view_mut::<3, 3>(0, 3).add_assign(&ws);
            normal
                .fixed_view_mut::<3, 3>(3, 0)
                .add_assign(&ws.transpose());
            normal
                .fixed_view_mut::<3, 3>(3, 3)
                .add_assign(&(s.transpose() * ws));
            rhs.fixed_rows_mut::<3>(0).add_assign(&wd);
            rhs.fixed_rows_mut::<3>(3).add_assign(&(s.transpose() * wd));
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

/// One contact row of the least-squares problem: a point, its displacement, its normal and
/// the weight of its tangential part.
#[derive(Clone, Copy, Debug)]
struct Row {
    point: DVec3,
    displacement: DVec3,
    normal: DVec3,
    tangential_weight: f64,
    information: f64,
}

impl Row {
    /// The row weight `c·(n nᵀ + w²(I − n nᵀ))` (`c·I` without a normal or with w >= 1),
    /// `c` the contact's information.
    fn weight(&self) -> Matrix3<f64> {
        let length = self.normal.length();
        let shape = if length.is_nan() || length <= 0.0 || self.tangential_weight >= 1.0 {
            Matrix3::identity()
        } else {
            let n = Vector3::new(self.normal.x, self.normal.y, self.normal.z) / length;
            let w2 = self.tangential_weight.max(0.0).powi(2);
            Matrix3::identity() * w2 + n * n.transpose() * (1.0 - w2)
        };
        if self.information == 1.0 {
            shape
        } else {
            shape * self.information
        }
    }
}

/// How far (metres) contact `c` slides along the surface if the object moves by `motion`
/// (world frame): its link point's displacement minus the object point's, tangential part.
fn tangential_slip(c: &ContactMotion, motion: &Pose) -> f64 {
    let carried = motion.transform_point(c.point_before_world).as_dvec3();
    let slip = c.point_after_world.as_dvec3() - carried;
    let normal = motion.transform_vector(c.normal_world).as_dvec3();
    let length = normal.length();
    if length.is_nan() || length <= 0.0 {
        return slip.length();
    }
    let n = normal / length;
    (slip - n * slip.dot(n)).length()
}
