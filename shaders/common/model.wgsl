// The measurement model in log space (paper eq. 8, 10), mirroring src/model.rs:
// log Φ(x) from the Numerical Recipes erfc (fractional error < 1.2e-7), never log(0.5(1+erf)).

const LN_HALF: f32 = -0.6931471805599453;
const INV_SQRT2: f32 = 0.7071067811865476;

// log erfc(z) for z >= 0: ln t - z² + poly(t), no underflow for large z.
fn log_erfc_nonneg(z: f32) -> f32 {
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418
        + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587
        + t * (-0.82215223 + t * 0.17087277))))))));
    return log(t) - z * z + poly;
}

// ln(1 - u) for u in [0, 1/2] as -2 atanh(u / (2 - u)) by the odd series to s^13/13
// (src/model.rs ln_one_minus): accurate where 1 - u would round away u.
fn ln_one_minus(u: f32) -> f32 {
    let s = u / (2.0 - u);
    let s2 = s * s;
    let series = 1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0
        + s2 * (1.0 / 9.0 + s2 * (1.0 / 11.0 + s2 * (1.0 / 13.0))))));
    return -2.0 * s * series;
}

// log Φ(x), the log of the standard normal CDF (src/model.rs log_phi).
fn log_phi(x: f32) -> f32 {
    if (x < 0.0) {
        return LN_HALF + log_erfc_nonneg(-x * INV_SQRT2);
    }
    return ln_one_minus(0.5 * exp(log_erfc_nonneg(x * INV_SQRT2)));
}

// Link term log Φ(d/σ_l) (paper eq. 8).
fn link_term(d: f32, sigma_link: f32) -> f32 {
    return log_phi(d / sigma_link);
}

// Sensor term of an active sensor (paper eq. 10) made robust to misfires (src/model.rs
// sensor_term_sigma): log((1 − ε) exp(−½(d/σ_s)²) + ε) = hi + log(1 + exp(lo − hi)) of the
// two logs; with log_outlier = f32::MIN (ε = 0) exactly −½(d/σ_s)² + 0.
fn sensor_term(d: f32, sigma_sensor: f32, log_inlier: f32, log_outlier: f32) -> f32 {
    let x = d / sigma_sensor;
    let a = -0.5 * x * x + log_inlier;
    let hi = max(a, log_outlier);
    let lo = min(a, log_outlier);
    return hi + log(1.0 + exp(lo - hi));
}
