//! The joint stream as the tracker sees it: a Kalman filter per actuated joint (beyond the
//! paper), so that encoder noise does not move the object while real finger motion does.
//!
//! # Why
//! The grasp-matrix prediction moves the object by the displacement of its contacts from one
//! measurement to the next. White encoder noise of σ per joint gives every contact a
//! displacement of about `√2 σ ·` its lever arm per step (0.5° at 10 cm: 1.2 mm), which the
//! prediction takes for object motion. Worse than a random walk, it is biased: a link counts
//! as a contact when its last reading put it within δ_contact of the object, i.e. when its
//! noise happened to push it inwards, and its next reading is then outward on average, so the
//! object is dragged after the noise. Along the directions no contact constrains (a bottle's
//! axis) nothing pulls it back. Measured on the bundled power grasp with 0.5° noise: ADD-S
//! 2.98 mm against 0.72 mm for holding the initial guess (see the noise table of docs/RESULTS.md).
//!
//! # How
//! Each actuated joint has a constant-velocity model `x = [q, q̇]` with white acceleration
//! noise of spectral density `s` (rad² s⁻³) and a measurement `z = q + v`, `v ~ N(0, σ²)`:
//! predict with `F = [[1, dt], [0, 1]]`, `Q = s·[[dt³/3, dt²/2], [dt²/2, dt]]`, update with the
//! gain `K = P Hᵀ / (P₀₀ + σ²)`. Still fingers are averaged over many readings; a finger
//! moving at constant speed is followed without lag. A sudden change of motion (fingers
//! that start closing) gives innovations far beyond their predicted spread: the filter then
//! scales its process noise by the normalised innovation (a maneuver factor `m ≥ 1`, which
//! decays back by [`JointNoiseConfig::maneuver_decay`] per step), so it opens within a step
//! or two instead of lagging for a second.
//!
//! The filtered joints are what the tracker uses everywhere (prediction, weighing, joint
//! offsets); their posterior σ (`√P₀₀`, per joint) is what the weighing's link uncertainty
//! is made from (see [`super::uncertainty`]). With σ = 0 (the default: perfect encoders, the
//! paper's assumption) the filter passes every reading through unchanged, bit for bit.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The tracker's model of its joint readings ([`super::TrackerConfig::joint_noise`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointNoiseConfig {
    /// σ of the white noise of every actuated joint's reading, radians (metres for a
    /// prismatic joint). Default 0: readings taken as exact (the paper). A real encoder
    /// chain is rarely better than 0.1-0.5°; say what yours is.
    pub sigma: f32,
    /// Per-joint σ overriding [`Self::sigma`], in the hand's documented joint order; empty:
    /// every joint has `sigma`.
    pub per_joint: Vec<f32>,
    /// Spectral density of the fingers' acceleration, rad² s⁻³ (how fast real finger motion
    /// may change). Default 0.01: a finger may change its speed by ~0.1 rad/s within a
    /// second without lag; faster changes open the filter by its maneuver factor.
    pub acceleration_density: f32,
    /// An innovation beyond this many of its predicted σ counts as a maneuver. Default 3.
    pub maneuver_gate: f32,
    /// Per step the maneuver factor decays by this factor towards 1. Default 0.8.
    pub maneuver_decay: f32,
}

impl Default for JointNoiseConfig {
    fn default() -> Self {
        Self {
            sigma: 0.0,
            per_joint: Vec::new(),
            acceleration_density: 0.01,
            maneuver_gate: 3.0,
            maneuver_decay: 0.8,
        }
    }
}

impl JointNoiseConfig {
    /// Checks every field; the error names it (prefixed `joint_noise.`).
    pub fn validate(&self) -> Result<()> {
        for (k, &s) in std::iter::once(&self.sigma)
            .chain(&self.per_joint)
            .enumerate()
        {
            if !(s.is_finite() && (0.0..=1.0).contains(&s)) {
                let field = if k == 0 {
                    "joint_noise.sigma".to_string()
                } else {
                    format!("joint_noise.per_joint[{}]", k - 1)
                };
                return Err(Error::invalid(
                    field,
                    format!("{s} must be a finite σ in [0, 1] (radians or metres)"),
                ));
            }
        }
        if !(self.acceleration_density.is_finite() && self.acceleration_density > 0.0) {
            return Err(Error::invalid(
                "joint_noise.acceleration_density",
                format!(
                    "{} must be a positive finite density (rad² s⁻³)",
                    self.acceleration_density
                ),
            ));
        }
        if !(self.maneuver_gate.is_finite() && self.maneuver_gate >= 1.0) {
            return Err(Error::invalid(
                "joint_noise.maneuver_gate",
                format!(
                    "{} must be finite and >= 1 (innovation σ)",
                    self.maneuver_gate
                ),
            ));
        }
        if !(self.maneuver_decay.is_finite() && (0.0..1.0).contains(&self.maneuver_decay)) {
            return Err(Error::invalid(
                "joint_noise.maneuver_decay",
                format!("{} must be in [0, 1)", self.maneuver_decay),
            ));
        }
        Ok(())
    }

    /// σ of joint `k`.
    pub fn sigma_of(&self, k: usize) -> f32 {
        self.per_joint.get(k).copied().unwrap_or(self.sigma)
    }

    /// Whether any joint has noise (otherwise the filter is the identity).
    pub fn is_noisy(&self, dof: usize) -> bool {
        (0..dof).any(|k| self.sigma_of(k) > 0.0)
    }
}

/// One joint's filter state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct JointState {
    q: f64,
    v: f64,
    /// Covariance `[[p00, p01], [p01, p11]]`.
    p00: f64,
    p01: f64,
    p11: f64,
    maneuver: f64,
}

/// Variance of the initial velocity, (rad/s)²: a hand may be moving when tracking starts.
const INITIAL_VELOCITY_VARIANCE: f64 = 1.0;

/// The filter over all actuated joints.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFilter {
    config: JointNoiseConfig,
    states: Vec<JointState>,
    t: Option<f64>,
}

impl JointFilter {
    /// A filter for `dof` actuated joints (no reading yet).
    pub fn new(config: JointNoiseConfig, dof: usize) -> Self {
        Self {
            config,
            states: Vec::with_capacity(dof),
            t: None,
        }
    }

    /// Takes the reading `z` (actuated joints, checked by the caller) at time `t` and returns
    /// the filtered joints; `sigmas` receives each joint's posterior σ. A joint with σ = 0 is
    /// passed through with σ 0.
    pub fn filter(&mut self, t: f64, z: &[f32], sigmas: &mut Vec<f32>) -> Vec<f32> {
        sigmas.clear();
        let dt = self.t.map_or(0.0, |before| (t - before).max(0.0));
        let first = self.t.is_none() || self.states.len() != z.len();
        self.t = Some(t);
        if first {
            self.states = z
                .iter()
                .enumerate()
                .map(|(k, &zk)| {
                    let r = f64::from(self.config.sigma_of(k)).powi(2);
                    JointState {
                        q: f64::from(zk),
                        v: 0.0,
                        p00: r,
                        p01: 0.0,
                        p11: INITIAL_VELOCITY_VARIANCE,
                        maneuver: 1.0,
                    }
                })
                .collect();
            sigmas.extend((0..z.len()).map(|k| self.config.sigma_of(k)));
            return z.to_vec();
        }
        let s = f64::from(self.config.acceleration_density);
        let gate2 = f64::from(self.config.maneuver_gate).powi(2);
        let decay = f64::from(self.config.maneuver_decay);
        let mut out = Vec::with_capacity(z.len());
        for (k, (state, &zk)) in self.states.iter_mut().zip(z).enumerate() {
            let sigma = self.config.sigma_of(k);
            if sigma <= 0.0 {
                *state = JointState {
                    q: f64::from(zk),
                    v: 0.0,
                    p00: 0.0,
                    p01: 0.0,
                    p11: 0.0,
                    maneuver: 1.0,
                };
                out.push(zk);
                sigmas.push(0.0);
                continue;
            }
            let r = f64::from(sigma).powi(2);
            let predicted = predict(state, dt, s * state.maneuver);
            let innovation = f64::from(zk) - predicted.q;
            let nis = innovation * innovation / (predicted.p00 + r);
            // A maneuver: redo the prediction with the process noise scaled so that this
            // innovation is within the gate, and keep the scale (decaying) for the next steps.
            let (predicted, maneuver) = if nis > gate2 {
                let maneuver = state.maneuver * nis / gate2;
                (predict(state, dt, s * maneuver), maneuver)
            } else {
                (predicted, 1.0 + (state.maneuver - 1.0) * decay)
            };
            *state = update(&predicted, f64::from(zk), r, maneuver);
            out.push(state.q as f32);
            sigmas.push(state.p00.max(0.0).sqrt() as f32);
        }
        out
    }
}

/// The constant-velocity prediction over `dt` with acceleration density `s`.
fn predict(x: &JointState, dt: f64, s: f64) -> JointState {
    let (dt2, dt3) = (dt * dt, dt * dt * dt);
    JointState {
        q: x.q + dt * x.v,
        v: x.v,
        p00: x.p00 + 2.0 * dt * x.p01 + dt2 * x.p11 + s * dt3 / 3.0,
        p01: x.p01 + dt * x.p11 + s * dt2 / 2.0,
        p11: x.p11 + s * dt,
        maneuver: x.maneuver,
    }
}

/// The Kalman update with the reading `z` of variance `r`.
fn update(x: &JointState, z: f64, r: f64, maneuver: f64) -> JointState {
    let s = x.p00 + r;
    let (k0, k1) = (x.p00 / s, x.p01 / s);
    let innovation = z - x.q;
    JointState {
        q: x.q + k0 * innovation,
        v: x.v + k1 * innovation,
        p00: (1.0 - k0) * x.p00,
        p01: (1.0 - k0) * x.p01,
        p11: x.p11 - k1 * x.p01,
        maneuver,
    }
}
