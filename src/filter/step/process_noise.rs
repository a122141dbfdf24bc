//! Phase 3 of a step, the process noise: every predicted particle pulled towards the
//! predicted kept estimate by [`ProcessNoise::reversion`] and perturbed by a centred draw of
//! the noise spread over the step's `dt`; the kept estimate is predicted without noise (it is
//! a tracked pose).
//!
//! [`ProcessNoise::reversion`]: crate::filter::ProcessNoise::reversion

use rand::rngs::StdRng;

use super::scratch::Scratch;
use super::setup::Setup;
use crate::filter::particles::{perturb_about, pull_towards, SpreadSampler};
use crate::Result;

/// Perturbs the N particles of `scratch.poses` (slot N, the kept estimate, stays) with one
/// draw per particle from `rng`, in particle order.
pub(crate) fn add_process_noise(
    setup: &Setup,
    rng: &mut StdRng,
    scratch: &mut Scratch,
    dt: f64,
) -> Result<()> {
    let n = setup.particles();
    let noise = SpreadSampler::new(&setup.config.process_noise.spread(dt), "process_noise")?;
    let reversion = setup.config.process_noise.reversion;
    noise.draw_centred(n, rng, &mut scratch.noise_deltas);
    let centroid = setup.object.centroid;
    let (particles, kept) = scratch.poses.split_at_mut(n);
    for (pose, delta) in particles.iter_mut().zip(&scratch.noise_deltas) {
        if reversion > 0.0 {
            *pose = pull_towards(pose, &kept[0], centroid, reversion);
        }
        *pose = perturb_about(pose, centroid, *delta);
    }
    Ok(())
}
