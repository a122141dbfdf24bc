//! The measurement model (paper eq. 8, 10): the link term `log Φ(d/σ_l)` and the sensor term
//! `−½(d/σ_s)²`, in log space end to end.
//!
//! WGSL mirror: `shaders/common/model.wgsl` (written from this file; same constants, same
//! branches, same order of operations). `tests/cpu/model.rs` bounds the error against `libm`.
//!
//! # log Φ without underflow
//! `Φ(x) = ½ erfc(−x/√2)`. erfc follows Numerical Recipes (2nd ed., §6.2, `erfcc`): for `z ≥ 0`,
//! `t = 1/(1 + z/2)` and `erfc(z) = t · exp(−z² + P(t))` with (Horner, highest first)
//! ```text
//! P(t) = −1.26551223 + t(1.00002368 + t(0.37409196 + t(0.09678418 + t(−0.18628806
//!        + t(0.27886807 + t(−1.13520398 + t(1.48851587 + t(−0.82215223 + t·0.17087277))))))))
//! ```
//! fractional error below 1.2e-7 for every `z ≥ 0`. Its logarithm `ln t − z² + P(t)` never
//! underflows, so:
//! - `x < 0`: `log Φ(x) = ln ½ + ln t − z² + P(t)` with `z = −x/√2`;
//! - `x ≥ 0`: `u = ½ erfc(x/√2) ∈ (0, ½]` and `log Φ(x) = ln(1 − u)`, evaluated as
//!   `−2·atanh(s)` with `s = u/(2 − u) ∈ (0, ⅓]` by its odd series up to `s¹³/13`
//!   (truncation below 1e-8 relative), because `ln(1 − u)` in f32 loses all digits when `u`
//!   is tiny and WGSL has no `log1p`.
//!
//! Accuracy in f32 against libm (f64) over x ∈ [−40, 40] (`tests/cpu/model.rs`): relative
//! error ≤ 1e-6 for x < 0 (measured 4.8e-7), ≤ 1e-5 + 1e-12 absolute for x ≥ 0 (measured
//! 4.7e-6: the f32 `exp` of an argument near −87 carries ~|arg|·2⁻²⁴ relative error).

use crate::{Error, Result};

/// The range of every length of [`ModelParams`], metres: from 1 µm (below it a sensor term
/// `½ (d_max/σ)²` could overflow) to 1 m (a hand's size).
pub const MODEL_LENGTH_RANGE: (f32, f32) = (1e-6, 1.0);

/// Parameters of the measurement model, metres. Fields missing from a serialised model take
/// their defaults.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// σ_l of the link term (paper eq. 8): how much a link may seem to penetrate the object.
    pub sigma_link: f32,
    /// σ_s of the sensor term (paper eq. 10): how far an active sensor may seem from the surface.
    pub sigma_sensor: f32,
    /// Pair distances are clamped here; beyond it the link term is exactly 0 in f32.
    pub d_max: f32,
    /// ε: the probability that an active tactile reading is a misfire (beyond the paper). The
    /// sensor term becomes `log((1 − ε)·exp(−½(d/σ_s)²) + ε)`, which never falls below `log ε`:
    /// one misfiring sensor costs every pose the same bounded amount instead of vetoing the
    /// true one. 0 is the paper's term. Default 0.01, chosen on `inhand evaluate` cells
    /// (both hands x bottle and box, 1 run each): with 5 % flipped readings 0 gives ADD-S up
    /// to 4x the no-filter baseline and false alarms, 0.01-0.05 remove both; 0.05 weakens
    /// the pull of a far sensor so much that a 10 mm / 10° start converges worse (ratio
    /// 0.14 -> 0.92 on the bundled bottle), 0.01 does not (0.15).
    pub sensor_outlier: f32,
}

impl Default for ModelParams {
    /// `sigma_link = 0.002 m`, `sigma_sensor = 0.001 m`, `d_max = 6 σ_l = 0.012 m`,
    /// `sensor_outlier = 0.01`.
    ///
    /// σ_s is half σ_l because the two terms pull against each other at every contact: the
    /// link term `log Φ(d/σ_l)` rewards backing away from a touching link, the sensor term
    /// pulls the surface back to the active sensor, and the likelihood of one contact peaks
    /// at `d ≈ 0.5 σ` when both σ are equal (1 mm off per contact at 2 mm, measured as a
    /// 1.6 mm bias of the estimate in the simulated power grasp with perfect measurements),
    /// at `d ≈ 0.34 mm` with σ_s = σ_l / 2 (0.04 mm measured). σ_l stays at 2 mm so that
    /// joint errors of a few degrees (mm at the fingertips) still leave plausible poses.
    ///
    /// At the cutoff `log Φ(6) ≈ −9.9e−10`: not zero by itself, but below half an f32 ulp of
    /// any log-weight of magnitude ≥ 2⁻⁵ (half ulp there is 1.9e−9), so adding it to such a
    /// sum leaves the sum unchanged; clamping at `d_max` therefore changes no log-weight
    /// that is not already within ~2e−8 of 0 (asserted in `tests/cpu/model.rs`).
    fn default() -> Self {
        Self {
            sigma_link: 0.002,
            sigma_sensor: 0.001,
            d_max: 0.012,
            sensor_outlier: 0.01,
        }
    }
}

impl ModelParams {
    /// Checks that every parameter is within [`MODEL_LENGTH_RANGE`] and that `d_max >= 5 σ_l` (below
    /// that the clamp would visibly change the link term: `log Φ(5) ≈ −2.9e−7`).
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("sigma_link", self.sigma_link),
            ("sigma_sensor", self.sigma_sensor),
            ("d_max", self.d_max),
        ] {
            let (lo, hi) = MODEL_LENGTH_RANGE;
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(Error::invalid(
                    field,
                    format!("must be a length in [{lo:e}, {hi}] metres, got {value}"),
                ));
            }
        }
        if !(self.sensor_outlier.is_finite() && (0.0..0.5).contains(&self.sensor_outlier)) {
            return Err(Error::invalid(
                "sensor_outlier",
                format!(
                    "must be a probability in [0, 0.5), got {}",
                    self.sensor_outlier
                ),
            ));
        }
        // Relative slack: `5.0 * 0.002` rounds above `0.01` in f32.
        if self.d_max < 5.0 * self.sigma_link * (1.0 - 1e-6) {
            return Err(Error::invalid(
                "d_max",
                format!(
                    "must be at least 5 * sigma_link = {} m so that the cutoff does not change \
                     the link term, got {} m",
                    5.0 * self.sigma_link,
                    self.d_max
                ),
            ));
        }
        Ok(())
    }
}

/// `ln ½`.
const LN_HALF: f32 = -std::f32::consts::LN_2;

/// `1/√2`.
const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// Numerical Recipes `erfcc` coefficients, constant term first (`P(t) = Σ c_k t^k`).
#[allow(clippy::excessive_precision)] // the published digits, so the WGSL mirror copies them as is
pub const ERFC_COEFFS: [f32; 10] = [
    -1.26551223,
    1.00002368,
    0.37409196,
    0.09678418,
    -0.18628806,
    0.27886807,
    -1.13520398,
    1.48851587,
    -0.82215223,
    0.17087277,
];

/// `ln erfc(z)` for `z >= 0` without underflow: `ln t − z² + P(t)`, `t = 1/(1 + z/2)`.
/// Absolute error below ~1.3e-7 plus f32 rounding of the sum.
pub fn log_erfc_nonneg(z: f32) -> f32 {
    let t = 1.0 / (1.0 + 0.5 * z);
    // Horner from the highest coefficient, exactly as the WGSL mirror does.
    let mut poly = ERFC_COEFFS[9];
    for &c in ERFC_COEFFS[..9].iter().rev() {
        poly = c + t * poly;
    }
    t.ln() - z * z + poly
}

/// `ln(1 − u)` for `u ∈ [0, ½]` as `−2·atanh(u/(2 − u))` by the odd series to `s¹³/13`.
fn ln_one_minus(u: f32) -> f32 {
    let s = u / (2.0 - u);
    let s2 = s * s;
    // s (1 + s²/3 + s⁴/5 + ... + s¹²/13), Horner in s².
    let series = 1.0
        + s2 * (1.0 / 3.0
            + s2 * (1.0 / 5.0
                + s2 * (1.0 / 7.0 + s2 * (1.0 / 9.0 + s2 * (1.0 / 11.0 + s2 * (1.0 / 13.0))))));
    -2.0 * s * series
}

/// `log Φ(x)`, the log of the standard normal CDF, in f32, for any finite `x`.
///
/// Measured against `libm` over `x ∈ [−40, 40]` (see `tests/cpu/model.rs`); never NaN or
/// infinite for finite `|x| < 1.8e19` (where `z²` would overflow), monotone non-decreasing.
pub fn log_phi(x: f32) -> f32 {
    if x < 0.0 {
        LN_HALF + log_erfc_nonneg(-x * FRAC_1_SQRT_2)
    } else {
        let u = 0.5 * log_erfc_nonneg(x * FRAC_1_SQRT_2).exp();
        ln_one_minus(u)
    }
}

/// The link term of a pair distance `d` (metres): `log Φ(d / σ_l)` (paper eq. 8).
pub fn link_term(d: f32, params: &ModelParams) -> f32 {
    link_term_sigma(d, params.sigma_link)
}

/// The link term with a given σ (the model's σ_l widened by the link's own uncertainty).
pub fn link_term_sigma(d: f32, sigma: f32) -> f32 {
    log_phi(d / sigma)
}

/// The sensor term of an active sensor at distance `d` (metres): `−½ (d / σ_s)²` (paper eq. 10),
/// made robust by [`ModelParams::sensor_outlier`].
pub fn sensor_term(d: f32, params: &ModelParams) -> f32 {
    sensor_term_sigma(d, params.sigma_sensor, &SensorMixture::new(params))
}

/// The two logs of the sensor term's mixture, computed once (the GPU receives the same f32
/// values, so both sides add identical constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorMixture {
    /// `ln(1 − ε)`.
    pub log_inlier: f32,
    /// `ln ε` (−∞ when ε = 0: the plain term).
    pub log_outlier: f32,
}

impl SensorMixture {
    /// The logs of `params.sensor_outlier`.
    pub fn new(params: &ModelParams) -> Self {
        let eps = params.sensor_outlier;
        if eps > 0.0 {
            Self {
                log_inlier: (1.0 - eps).ln(),
                log_outlier: eps.ln(),
            }
        } else {
            Self {
                log_inlier: 0.0,
                log_outlier: f32::NEG_INFINITY,
            }
        }
    }

    /// Whether the term is the paper's (ε = 0).
    pub fn is_plain(&self) -> bool {
        self.log_outlier == f32::NEG_INFINITY
    }
}

/// The sensor term with a given σ (the model's σ_s widened by the sensor's own uncertainty):
/// `log((1 − ε) exp(−½(d/σ)²) + ε)` as `hi + ln(1 + exp(lo − hi))` of the two logs, which
/// neither overflows nor loses the inlier part; with ε = 0 exactly `−½(d/σ)²`.
pub fn sensor_term_sigma(d: f32, sigma: f32, mixture: &SensorMixture) -> f32 {
    let x = d / sigma;
    let inlier = -0.5 * x * x;
    if mixture.is_plain() {
        return inlier;
    }
    let a = inlier + mixture.log_inlier;
    let b = mixture.log_outlier;
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    hi + (1.0 + (lo - hi).exp()).ln()
}

/// A model σ widened by an independent position uncertainty `extra` (metres):
/// `√(σ² + extra²)`, and exactly `sigma` when `extra` is 0.
pub fn widened_sigma(sigma: f32, extra: f32) -> f32 {
    if extra > 0.0 {
        (sigma * sigma + extra * extra).sqrt()
    } else {
        sigma
    }
}
