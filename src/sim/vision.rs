//! The simulated camera (issue 27): a pose estimator that sees the object at `rate_hz`, with
//! white noise (σ per axis), a constant hand-eye bias drawn per run (a shift of exactly
//! `bias_mm` in a random direction and a turn of exactly `bias_deg` about a random axis
//! through the centroid), frames late by `latency_ms`, a fraction lost once the fingers touch
//! (occlusion), outliers (`outlier_mm` in a random direction in `outlier_fraction` of the
//! frames) and flips (turned 180° about the object's symmetry axis, the object z axis when
//! it has none, in `flip` of the frames).
//!
//! Each frame reaches the tracker ([`crate::filter::Tracker::observe_pose`]) at the first
//! step at or after its stamp plus the latency, stamped with the step it was taken at, with
//! the covariance the camera declares: per axis σ² plus the bias's expected share (b²/3 for a
//! bias of length b in a random direction), since the tracker does not know the bias.
//!
//! The camera alone, the baseline `baseline_vision_add_s_mm`: the last frame that has
//! arrived held (outliers and flips included: the camera alone cannot tell), the first frame
//! (the initial guess) before it.

use std::collections::VecDeque;

use glam::{Quat, Vec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use super::metrics::ErrorSummary;
use super::phases::PhaseFigures;
use super::physics::PhysicsFacts;
use crate::filter::fact::PoseObservation;
use crate::pose::random_unit;
use crate::pose::Pose;
use crate::{Error, Result};

/// A true link closer to the object than this counts as a touch (the occlusion starts).
const TOUCH_M: f32 = 0.002;

/// The camera's settings (`simulate --vision-*`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VisionConfig {
    /// Frames per second.
    pub rate_hz: f32,
    /// White noise per position axis, mm.
    pub sigma_mm: f32,
    /// White noise per rotation axis, degrees.
    pub sigma_deg: f32,
    /// Length of the constant position bias (random direction per run), mm.
    pub bias_mm: f32,
    /// Angle of the constant rotation bias (random axis per run), degrees.
    pub bias_deg: f32,
    /// How late each frame arrives, ms.
    pub latency_ms: f32,
    /// Fraction of the frames lost once the fingers touch.
    pub occlusion: f32,
    /// Length of an outlier's error (random direction), mm; 0: no outliers.
    pub outlier_mm: f32,
    /// Fraction of the frames that are outliers (when `outlier_mm` > 0).
    pub outlier_fraction: f32,
    /// Fraction of the frames turned 180° about the symmetry axis.
    pub flip: f32,
}

impl Default for VisionConfig {
    fn default() -> Self {
        VisionConfig {
            rate_hz: 5.0,
            sigma_mm: 5.0,
            sigma_deg: 5.0,
            bias_mm: 10.0,
            bias_deg: 5.0,
            latency_ms: 100.0,
            occlusion: 0.5,
            outlier_mm: 0.0,
            outlier_fraction: 0.2,
            flip: 0.0,
        }
    }
}

impl VisionConfig {
    /// Refuses values out of range, naming the flag.
    pub fn validate(&self) -> Result<()> {
        let positive = [("--vision-rate-hz", self.rate_hz, 1000.0)];
        let non_negative = [
            ("--vision-sigma-mm", self.sigma_mm, 1000.0),
            ("--vision-sigma-deg", self.sigma_deg, 180.0),
            ("--vision-bias-mm", self.bias_mm, 1000.0),
            ("--vision-bias-deg", self.bias_deg, 180.0),
            ("--vision-latency-ms", self.latency_ms, 10_000.0),
            ("--vision-outlier-mm", self.outlier_mm, 1000.0),
            ("--vision-occlusion", self.occlusion, 1.0),
            ("--vision-outlier-fraction", self.outlier_fraction, 1.0),
            ("--vision-flip", self.flip, 1.0),
        ];
        for (flag, v, max) in positive {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(Error::invalid(
                    flag,
                    format!("must be in (0, {max}], got {v}"),
                ));
            }
        }
        for (flag, v, max) in non_negative {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(Error::invalid(
                    flag,
                    format!("must be in [0, {max}], got {v}"),
                ));
            }
        }
        if self.sigma_mm + self.bias_mm <= 0.0 || self.sigma_deg + self.bias_deg <= 0.0 {
            return Err(Error::invalid(
                "--vision-sigma-mm",
                "σ and bias cannot both be 0: the camera must declare a covariance",
            ));
        }
        Ok(())
    }

    /// The per-axis σ the camera declares: position (m), rotation (rad).
    pub fn declared_sigmas(&self) -> (f32, f32) {
        let p = (self.sigma_mm.powi(2) + self.bias_mm.powi(2) / 3.0).sqrt() * 1e-3;
        let r = (self.sigma_deg.powi(2) + self.bias_deg.powi(2) / 3.0).sqrt();
        (p, r.to_radians())
    }
}

/// One simulated frame, with what the simulation knows of it.
#[derive(Clone, Debug)]
pub struct SimFrame {
    /// What the tracker is given.
    pub observation: PoseObservation,
    /// Whether it is an outlier or a flip.
    pub outlier: bool,
}

/// The camera of one run.
#[derive(Debug)]
pub struct Camera {
    config: VisionConfig,
    rng: StdRng,
    bias_shift: Vec3,
    bias_turn: Quat,
    centroid: Vec3,
    axis: Vec3,
    next_capture: f64,
    touched: bool,
    in_flight: VecDeque<(f64, SimFrame)>,
    /// The camera alone: the last frame arrived (the first frame before).
    pub held: Option<Pose>,
    /// Frames that reached the tracker, and of them the outliers.
    pub counts: FrameCounts,
}

/// The frames of a run and what became of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameCounts {
    /// Frames given to the tracker.
    pub vision_frames: usize,
    /// Of them, outliers and flips.
    pub vision_outlier_frames: usize,
    /// Outliers the tracker rejected.
    pub vision_outliers_rejected: usize,
    /// Inliers the tracker rejected.
    pub vision_inliers_rejected: usize,
}

fn normal3(rng: &mut StdRng, sigma: f32) -> Vec3 {
    let mut d = || StandardNormal.sample(rng);
    Vec3::new(d(), d(), d()) * sigma
}

impl Camera {
    /// The camera of the run seeded `seed` (its bias drawn now), for an object with this
    /// centroid and symmetry axis (object frame).
    pub fn new(config: &VisionConfig, seed: u64, centroid: Vec3, axis: Option<Vec3>) -> Camera {
        let mut rng = StdRng::seed_from_u64(seed ^ 0x7669_7369_6f6e_0027);
        let bias_shift = random_unit(&mut rng) * (config.bias_mm * 1e-3);
        let bias_turn = Quat::from_axis_angle(random_unit(&mut rng), config.bias_deg.to_radians());
        Camera {
            config: config.clone(),
            rng,
            bias_shift,
            bias_turn,
            centroid,
            axis: axis.unwrap_or(Vec3::Z).normalize(),
            next_capture: f64::NEG_INFINITY,
            touched: false,
            in_flight: VecDeque::new(),
            held: None,
            counts: FrameCounts::default(),
        }
    }

    /// The frame the camera takes of `truth` now (stamp `t`), drawn in full.
    fn take(&mut self, t: f64, truth: &Pose) -> SimFrame {
        let c = &self.config;
        let flip = c.flip > 0.0 && self.rng.random::<f32>() < c.flip;
        let outlier = c.outlier_mm > 0.0 && self.rng.random::<f32>() < c.outlier_fraction;
        let noise_shift = normal3(&mut self.rng, c.sigma_mm * 1e-3);
        let noise_turn = Quat::from_scaled_axis(normal3(&mut self.rng, c.sigma_deg.to_radians()));
        let outlier_shift = random_unit(&mut self.rng) * (c.outlier_mm * 1e-3);
        let mut rotation = truth.rotation;
        if flip {
            rotation *= Quat::from_axis_angle(self.axis, std::f32::consts::PI);
        }
        rotation = (noise_turn * self.bias_turn * rotation).normalize();
        let mut centre = truth.transform_point(self.centroid) + self.bias_shift + noise_shift;
        if outlier {
            centre += outlier_shift;
        }
        let pose = Pose::new(rotation, centre - rotation * self.centroid);
        let (sp, sr) = c.declared_sigmas();
        SimFrame {
            observation: PoseObservation::isotropic(t, pose, sp, sr, "world"),
            outlier: outlier || flip,
        }
    }

    /// The first frame, taken before the run (the initial guess); it also reaches the
    /// tracker after the latency like every other.
    pub fn first(&mut self, t: f64, truth: &Pose) -> Pose {
        let frame = self.take(t, truth);
        let pose = frame.observation.pose;
        self.held = Some(pose);
        self.in_flight
            .push_back((t + f64::from(self.config.latency_ms) * 1e-3, frame));
        self.next_capture = t + 1.0 / f64::from(self.config.rate_hz);
        pose
    }

    /// The frames that arrive at step `t` (the object at `truth`, the fingers touching when
    /// `min_link_distance` is below 2 mm); a frame is taken first when one is due.
    pub fn arrivals(&mut self, t: f64, truth: &Pose, min_link_distance: f32) -> Vec<SimFrame> {
        self.touched |= min_link_distance < TOUCH_M;
        if t + 1e-9 >= self.next_capture {
            if self.next_capture.is_finite() {
                self.next_capture += 1.0 / f64::from(self.config.rate_hz);
                // A step longer than a frame period takes one frame.
                if self.next_capture <= t {
                    self.next_capture = t + 1.0 / f64::from(self.config.rate_hz);
                }
            } else {
                self.next_capture = t + 1.0 / f64::from(self.config.rate_hz);
            }
            let lost = self.touched && self.rng.random::<f32>() < self.config.occlusion;
            let frame = self.take(t, truth);
            if !lost {
                let at = t + f64::from(self.config.latency_ms) * 1e-3;
                self.in_flight.push_back((at, frame));
            }
        }
        let mut due = Vec::new();
        while self
            .in_flight
            .front()
            .is_some_and(|(at, _)| *at <= t + 1e-9)
        {
            if let Some((_, frame)) = self.in_flight.pop_front() {
                self.held = Some(frame.observation.pose);
                due.push(frame);
            }
        }
        due
    }

    /// Counts a frame the tracker was given and whether it rejected it.
    pub fn count(&mut self, frame: &SimFrame, rejected: bool) {
        let c = &mut self.counts;
        c.vision_frames += 1;
        if frame.outlier {
            c.vision_outlier_frames += 1;
            c.vision_outliers_rejected += usize::from(rejected);
        } else {
            c.vision_inliers_rejected += usize::from(rejected);
        }
    }
}

/// The camera's figures of one run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct VisionFigures {
    /// The camera alone (module docs) over the evaluated steps.
    pub baseline: ErrorSummary,
    /// The frames and the rejections.
    pub counts: FrameCounts,
}

/// The camera alone's ADD-S at lift-off and over the carry into `figures`, from its ADD-S
/// at each step (`vision_add_s_mm`, one per truth step).
pub fn add_phase_figures(
    figures: &mut PhaseFigures,
    facts: &PhysicsFacts,
    vision_add_s_mm: &[f32],
) {
    let e = &facts.events;
    let end = e.carry_end.min(vision_add_s_mm.len());
    if let (Some(t), Some(k)) = (figures.lift_off.as_mut(), e.lift_off) {
        t.vision_mm = vision_add_s_mm.get(k).copied();
    }
    if let (Some(t), Some(k)) = (figures.carry.as_mut(), e.lift_off) {
        let carry = &vision_add_s_mm[k.min(end)..end];
        t.vision_mm = (!carry.is_empty()).then(|| carry.iter().sum::<f32>() / carry.len() as f32);
    }
}
