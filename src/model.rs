//! The measurement model (paper eq. 8, 10): the link term `log Φ(d/σ_l)` and the sensor term
//! `−½(d/σ_s)²`, in log space end to end.

/// Parameters of the measurement model, metres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModelParams {
    /// σ_l of the link term (paper eq. 8): how much a link may seem to penetrate the object.
    pub sigma_link: f32,
    /// σ_s of the sensor term (paper eq. 10): how far an active sensor may seem from the surface.
    pub sigma_sensor: f32,
    /// Pair distances are clamped here; beyond it the link term is exactly 0 in f32.
    pub d_max: f32,
}
