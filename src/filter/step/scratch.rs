//! [`Scratch`]: the buffers a step fills and reads again, reused from step to step so that
//! a step does not allocate the buffers whose size N decides ([`reserve`] sizes them once).

use super::cloud_state::CloudState;
use crate::filter::memory::try_reserve;
use crate::filter::particles::ParticleCloud;
use crate::pose::Pose;
use crate::weigh::WeighOutput;
use crate::Result;

/// The step's working memory.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    /// The poses being predicted and weighed: the N particles, then the kept estimate.
    pub poses: Vec<Pose>,
    /// Rows of the cloud's pairs for the prediction (the particles' and the kept
    /// estimate's).
    pub prediction_rows: Vec<u32>,
    /// The prediction's contact count of each pose.
    pub contacts: Vec<u32>,
    /// This step's active flag per tactile sensor (in set order).
    pub active: Vec<bool>,
    /// The weighing's log-weights and pairs (its pairs are swapped into the cloud's).
    pub output: WeighOutput,
    /// The particles' accumulated log-weights: this step's plus those carried
    /// ([`super::statistics`]), which the resampling draws from.
    pub total_log_weights: Vec<f32>,
    /// Normalised weights of the particles.
    pub weights: Vec<f64>,
    /// The mode mean's weights.
    pub mode_weights: Vec<f64>,
    /// This step's centred noise draws, one per particle.
    pub noise_deltas: Vec<[f64; 6]>,
    /// The resampling's ancestor of each particle.
    pub ancestors: Vec<usize>,
    /// The cloud the resampling copies into (swapped with the state's).
    pub spare: ParticleCloud,
}

/// Reserves every buffer whose size N decides (`n` particles, `sets` sample sets), so that a
/// failed allocation is an error of the tracker's construction and the steps do not allocate
/// them again.
pub(crate) fn reserve(
    n: usize,
    sets: usize,
    state: &mut CloudState,
    scratch: &mut Scratch,
) -> Result<()> {
    for cloud in [&mut state.cloud, &mut scratch.spare] {
        try_reserve(&mut cloud.poses, n, "particles")?;
        try_reserve(&mut cloud.rows, n, "particles")?;
    }
    // The cloud's pairs and the weighing's are swapped every step: both hold n + 1 rows
    // (row n: the kept estimate's).
    try_reserve(&mut state.cloud.pairs, (n + 1) * sets, "particles")?;
    try_reserve(&mut scratch.poses, n + 1, "particles")?;
    try_reserve(&mut scratch.prediction_rows, n + 1, "particles")?;
    try_reserve(&mut scratch.contacts, n + 1, "particles")?;
    try_reserve(&mut scratch.output.log_weights, n + 1, "particles")?;
    try_reserve(&mut scratch.output.pairs, (n + 1) * sets, "particles")?;
    try_reserve(&mut scratch.total_log_weights, n, "particles")?;
    try_reserve(&mut scratch.weights, n, "particles")?;
    try_reserve(&mut scratch.ancestors, n, "particles")?;
    try_reserve(&mut state.carried_log_weights, n, "particles")?;
    try_reserve(&mut state.kept_pairs, sets, "particles")?;
    try_reserve(&mut state.weighed, n, "particles")?;
    Ok(())
}
