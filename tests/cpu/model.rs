//! Tests: the measurement model (`src/model.rs`): log Φ against `libm` (f64), its shape, the
//! two terms, the default parameters and their validation.

use inhand::model::{link_term, log_phi, sensor_term, ModelParams};
use inhand::Error;

/// Reference `log Φ(x)` in f64. `libm::erfc` down to x = −30 (erfc(21.2) ~ 1e-197, well
/// inside f64); below, the asymptotic series `−x²/2 − ln(−x) − ½ln 2π + ln(1 − 1/x² + 3/x⁴
/// − 15/x⁶ + 105/x⁸)`, whose first omitted term is 945/x¹⁰ < 2e-12 there.
fn log_phi_ref(x: f64) -> f64 {
    if x >= 0.0 {
        (-0.5 * libm::erfc(x / std::f64::consts::SQRT_2)).ln_1p()
    } else if x >= -30.0 {
        (0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)).ln()
    } else {
        log_phi_asymptotic(x)
    }
}

fn log_phi_asymptotic(x: f64) -> f64 {
    let x2 = x * x;
    let series =
        1.0 - 1.0 / x2 + 3.0 / (x2 * x2) - 15.0 / (x2 * x2 * x2) + 105.0 / (x2 * x2 * x2 * x2);
    -0.5 * x2 - (-x).ln() - 0.5 * (2.0 * std::f64::consts::PI).ln() + series.ln()
}

/// Error bounds of `log_phi` over [−40, 40]. x < 0: relative 1e-6 (measured max 4.8e-7, near
/// x = 0 where the f32 sum `ln t − z² + P(t)` of terms ~1 carries a few 1e-7 absolute). x >= 0:
/// the value is ln(1 − u) ≈ −u, and the f32 `exp` of an argument up to ~−87 carries a relative
/// error up to ~|arg|·2⁻²⁴, so relative 1e-5 (measured max 4.7e-6) plus 1e-12 absolute.
const REL_NEG: f64 = 1e-6;
const REL_POS: f64 = 1e-5;
/// Absolute slack near 0 (x ≥ 0 where the value itself approaches 0).
const ABS_POS: f64 = 1e-12;

fn grid(lo: f64, hi: f64, step: f64) -> impl Iterator<Item = f32> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(move |i| (lo + step * i as f64) as f32)
}

#[test]
fn reference_branches_agree() {
    // The asymptotic series and libm's erfc describe the same function where both apply:
    // a wrong reference would make the accuracy test meaningless.
    for x in [-37.0, -34.0, -31.0, -30.0, -25.0] {
        let a = log_phi_asymptotic(x);
        let b = (0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)).ln();
        assert!(
            ((a - b) / b).abs() < 1e-10,
            "x {x}: asymptotic {a} vs erfc {b}"
        );
    }
}

#[test]
fn log_phi_matches_libm_over_40_sigma() {
    let (mut worst_neg, mut worst_pos) = (0.0f64, 0.0f64);
    for x in grid(-40.0, 40.0, 1e-3) {
        let got = log_phi(x) as f64;
        let want = log_phi_ref(x as f64);
        assert!(got.is_finite(), "log_phi({x}) = {got}");
        let err = (got - want).abs();
        if x < 0.0 {
            let rel = err / want.abs();
            worst_neg = worst_neg.max(rel);
            assert!(rel <= REL_NEG, "x {x}: {got} vs {want} (rel {rel:e})");
        } else {
            if err > ABS_POS {
                worst_pos = worst_pos.max(err / want.abs());
            }
            assert!(
                err <= ABS_POS + REL_POS * want.abs(),
                "x {x}: {got} vs {want} (abs {err:e})"
            );
        }
    }
    println!("log_phi max rel error: x<0 {worst_neg:.3e}, x>=0 {worst_pos:.3e}");
}

#[test]
fn log_phi_is_monotone_and_finite_far_out() {
    let mut previous = f32::NEG_INFINITY;
    for x in grid(-40.0, 40.0, 1e-2) {
        let v = log_phi(x);
        assert!(v >= previous, "log_phi decreases at {x}: {previous} -> {v}");
        assert!(v <= 0.0, "log_phi({x}) = {v} > 0");
        previous = v;
    }
    // Far beyond the tested range: finite, and the right magnitude (−x²/2 dominates).
    for x in [-1e4f32, -1e3, -200.0] {
        let v = log_phi(x);
        let want = log_phi_asymptotic(x as f64);
        assert!(
            v.is_finite() && ((v as f64 - want) / want).abs() < 1e-5,
            "{x}: {v} vs {want}"
        );
    }
    assert_eq!(log_phi(1e4), 0.0);
    assert_eq!(log_phi(40.0), 0.0);
    // The two branches meet at 0: ln ½.
    assert!((log_phi(0.0) - (-std::f32::consts::LN_2)).abs() < 2e-7);
    assert!((log_phi(-1e-6) - log_phi(1e-6)).abs() < 2e-6);
}

#[test]
fn default_params_and_cutoff() {
    let p = ModelParams::default();
    assert_eq!(
        (p.sigma_link, p.sigma_sensor, p.d_max),
        (0.002, 0.001, 0.012)
    );
    p.validate().unwrap();
    // The link term at the cutoff: about −9.9e−10 (libm), absorbed by any sum of
    // magnitude >= 2⁻⁵ in f32.
    let at_cutoff = link_term(p.d_max, &p);
    let want = log_phi_ref(6.0);
    assert!(
        (at_cutoff as f64 - want).abs() < 1e-14,
        "{at_cutoff} vs {want}"
    );
    assert!(at_cutoff < 0.0 && at_cutoff > -1e-9);
    for sum in [-0.03125f32, -0.05, -1.0, -250.0] {
        assert_eq!(sum + at_cutoff, sum, "log Φ(6) changes a sum of {sum}");
    }
}

#[test]
fn terms_follow_their_formulas() {
    let p = ModelParams {
        sigma_link: 0.004,
        sigma_sensor: 0.001,
        d_max: 0.03,
        sensor_outlier: 0.0,
    };
    for d in [-0.05f32, -0.004, 0.0, 0.001, 0.02] {
        assert_eq!(link_term(d, &p), log_phi(d / 0.004));
        let x = d as f64 / 0.001;
        assert!((sensor_term(d, &p) as f64 + 0.5 * x * x).abs() <= 1e-6 * (1.0 + x * x));
        assert_eq!(sensor_term(d, &p), sensor_term(-d, &p));
    }
    assert_eq!(sensor_term(0.0, &p), 0.0);
    // One σ of penetration costs more than one σ of clearance gains.
    assert!(link_term(-0.004, &p) < link_term(0.0, &p));
    assert!(link_term(0.0, &p) < link_term(0.004, &p));
}

#[test]
fn validate_names_the_bad_field() {
    let good = ModelParams::default();
    let cases: [(&str, ModelParams); 8] = [
        (
            "sigma_link",
            ModelParams {
                sigma_link: 0.0,
                ..good
            },
        ),
        (
            "sigma_link",
            ModelParams {
                sigma_link: f32::NAN,
                ..good
            },
        ),
        (
            "sigma_sensor",
            ModelParams {
                sigma_sensor: -0.001,
                ..good
            },
        ),
        (
            "sigma_sensor",
            ModelParams {
                sigma_sensor: f32::INFINITY,
                ..good
            },
        ),
        ("d_max", ModelParams { d_max: 0.0, ..good }),
        (
            "d_max",
            ModelParams {
                d_max: f32::NAN,
                ..good
            },
        ),
        // d_max below 5 σ_l.
        (
            "d_max",
            ModelParams {
                d_max: 0.0099,
                ..good
            },
        ),
        (
            "d_max",
            ModelParams {
                sigma_link: 0.01,
                ..good
            },
        ),
    ];
    for (field, params) in cases {
        match params.validate() {
            Err(Error::InvalidInput { field: f, reason }) => {
                assert_eq!(f, field, "{params:?}: {reason}");
            }
            other => panic!("{params:?} accepted or wrong error: {other:?}"),
        }
    }
    // Exactly 5 σ_l is accepted.
    ModelParams {
        d_max: 0.01,
        ..good
    }
    .validate()
    .unwrap();
}
