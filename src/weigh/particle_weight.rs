//! The second pass on the CPU: a particle's log-weight from its pair distances, the
//! line-by-line port of `shaders/particle_weight.wgsl` (one invocation per particle there,
//! one call of [`WeighScene::log_weight_with`] here).
//!
//! With this step's σ of every set ([`WeighScene::step_sigmas`]: σ_l for a link set, σ_s for
//! an active sensor set, each widened by the set's position uncertainty, 0 for an inactive
//! sensor), the log-weight is the f32 sum, in set order, of `log Φ(d/σ)` over the link sets
//! and the robust sensor term over the active sensor sets ([`WeighScene::pair_term`]; the
//! terms themselves are `crate::model`, ported in `shaders/common/model.wgsl`). Every backend
//! weighs with these σ and these terms: the fast CPU backend adds the same terms in the same
//! order as it goes, the parry reference calls [`WeighScene::log_weight_with`].

use super::{WeighInput, WeighScene};
use crate::distance::{PairDistance, SetKind};
use crate::model::{link_term_sigma, sensor_term_sigma, widened_sigma, SensorMixture};

impl WeighScene {
    /// The σ of every set's term this step, into `out` (set order): σ_l for a link set, σ_s
    /// for an active sensor set, each widened by the set's position uncertainty
    /// (`input.set_sigmas`, if given), and 0 for an inactive sensor (its term is skipped).
    /// Every backend weighs with these values, so they agree bit for bit on them.
    pub fn step_sigmas(&self, input: &WeighInput<'_>, out: &mut Vec<f32>) {
        out.clear();
        let mut sensor = 0;
        for (j, set) in self.sets.iter().enumerate() {
            let extra = input.set_sigmas.get(j).copied().unwrap_or(0.0);
            let sigma = match set.kind {
                SetKind::Link => widened_sigma(self.params.sigma_link, extra),
                SetKind::Sensor => {
                    sensor += 1;
                    if input.active_sensors[sensor - 1] {
                        widened_sigma(self.params.sigma_sensor, extra)
                    } else {
                        0.0
                    }
                }
            };
            out.push(sigma);
        }
    }

    /// The sensor term's mixture constants ([`SensorMixture`]) of this scene's model.
    pub fn mixture(&self) -> SensorMixture {
        SensorMixture::new(&self.params)
    }

    /// The term of one pair of set `j` with this step's σ (`sigmas` from
    /// [`WeighScene::step_sigmas`]) and the scene's [`WeighScene::mixture`]; 0 for an
    /// inactive sensor.
    #[inline]
    pub fn pair_term(&self, j: usize, distance: f32, sigma: f32, mixture: &SensorMixture) -> f32 {
        if sigma <= 0.0 {
            return 0.0;
        }
        match self.sets[j].kind {
            SetKind::Link => link_term_sigma(distance, sigma),
            SetKind::Sensor => sensor_term_sigma(distance, sigma, mixture),
        }
    }

    /// The log-weight of one particle from its pair distances (one per set, in set order)
    /// and this step's σ ([`WeighScene::step_sigmas`]): `Σ_link sets log Φ(d/σ_l) +
    /// Σ_active sensor sets` the sensor term, summed in f32 in set order.
    pub fn log_weight_with(&self, pairs: &[PairDistance], sigmas: &[f32]) -> f32 {
        let mixture = self.mixture();
        let mut sum = 0.0f32;
        for (j, (pair, &sigma)) in pairs.iter().zip(sigmas).enumerate() {
            if sigma > 0.0 {
                sum += self.pair_term(j, pair.distance, sigma, &mixture);
            }
        }
        sum
    }

    /// [`WeighScene::log_weight_with`] without position uncertainty: the model's σ_l, σ_s.
    pub fn log_weight(&self, pairs: &[PairDistance], active_sensors: &[bool]) -> f32 {
        let mut sigmas = Vec::with_capacity(self.sets.len());
        self.step_sigmas(
            &WeighInput {
                particles: &[],
                link_poses_world: &[],
                active_sensors,
                set_sigmas: &[],
            },
            &mut sigmas,
        );
        self.log_weight_with(pairs, &sigmas)
    }
}
