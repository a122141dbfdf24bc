//! Phase 9 of a step, the plausibility of the chosen estimate over the last
//! `implausible_steps` steps, which decides between resampling and recovery, and the kept
//! estimate's links that contradict the measurement.
//!
//! A step is plausible when its best log-likelihood (the kept estimate's or the best
//! particle's) reaches `implausible_threshold` and the estimate does not leave most active
//! sensors far from its surface ([`MISFIT_SENSOR_SIGMAS`]).

use super::choose::Choice;
use super::cloud_state::CloudState;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::weigh::{PairDistance, SetKind};

/// An active sensor farther than this many σ_s from the estimate's surface counts as a
/// misfit for the plausibility (see `sensors_mostly_misfiring`).
const MISFIT_SENSOR_SIGMAS: f32 = 3.0;

/// The counts of implausible steps, carried from step to step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Plausibility {
    /// Consecutive implausible steps since the last recovery: k of them trigger the next.
    streak: u32,
    /// Consecutive implausible steps up to now, recoveries or not: what `plausible` reports.
    run: u32,
    /// Whether a step so far was plausible (see [`crate::filter::Estimate::acquired`]).
    acquired: bool,
}

/// This step's plausibility, for the report and the choice of recovery.
#[derive(Clone, Debug)]
pub(crate) struct Verdict {
    /// Whether this step alone is plausible.
    pub plausible_now: bool,
    /// Whether fewer than `implausible_steps` steps in a row were implausible.
    pub plausible: bool,
    /// Whether a step so far was plausible.
    pub acquired: bool,
    /// Whether the cloud is re-drawn: `implausible_steps` implausible steps since the last
    /// recovery.
    pub recover: bool,
    /// The kept estimate's penetrating links, worst first (at most `reported_links`).
    pub contradicting_links: Vec<(String, f32)>,
}

impl Plausibility {
    /// Judges the step from the choice and the kept estimate's pairs and counts it.
    pub fn judge(
        &mut self,
        setup: &Setup,
        state: &CloudState,
        scratch: &Scratch,
        choice: &Choice,
    ) -> Verdict {
        let config = &setup.config;
        let (best_ll, kept_ll) = (choice.best_ll, choice.kept_ll);
        let top = if best_ll.is_finite() && (!kept_ll.is_finite() || best_ll > kept_ll) {
            best_ll
        } else {
            kept_ll
        };
        let plausible_now = top.is_finite()
            && top >= config.implausible_threshold
            && !sensors_mostly_misfiring(setup, &state.kept_pairs, &scratch.active);
        let (streak, run) = if plausible_now {
            (0, 0)
        } else {
            (self.streak.saturating_add(1), self.run.saturating_add(1))
        };
        self.streak = streak;
        self.run = run;
        // A recovery restarts the count towards the next one, not what is reported: a cloud
        // re-spread around a wrong estimate is still lost until a step is plausible again.
        self.acquired |= plausible_now;
        Verdict {
            plausible_now,
            plausible: run < config.implausible_steps,
            acquired: self.acquired,
            recover: streak >= config.implausible_steps,
            contradicting_links: contradicting_links(setup, &state.kept_pairs),
        }
    }

    /// Whether the last step was plausible (true before the first): whether the cloud may
    /// gate a camera frame ([`super::facts`]).
    pub fn last_plausible(&self) -> bool {
        self.run == 0
    }

    /// After a recovery: the count towards the next one starts again.
    pub fn restart_streak(&mut self) {
        self.streak = 0;
    }
}

/// The kept estimate's penetrating links, worst first.
fn contradicting_links(setup: &Setup, kept_pairs: &[PairDistance]) -> Vec<(String, f32)> {
    let scene = &setup.scene;
    let mut links: Vec<(usize, f32)> = scene
        .sets
        .iter()
        .zip(kept_pairs)
        .enumerate()
        .filter(|(_, (set, p))| set.kind == SetKind::Link && p.distance < 0.0)
        .map(|(j, (_, p))| (j, p.distance))
        .collect();
    links.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    links
        .into_iter()
        .take(setup.config.reported_links)
        .map(|(j, d)| (scene.sets[j].name.clone(), d))
        .collect()
}

/// With misfires in the model (`model.sensor_outlier` ε > 0) a far sensor costs at most
/// `log ε`, so a few active sensors that the estimate does not explain can no longer reach
/// the implausibility threshold (4 fingertips, ε = 0.01: −18.4 > −20) and a pose 10 m away
/// would pass as "every reading misfired". A pose that leaves more than half of the
/// active sensors farther than 3 σ_s from its surface does not fit the measurement,
/// whatever ε. With ε = 0 the paper's threshold alone decides.
fn sensors_mostly_misfiring(
    setup: &Setup,
    kept_pairs: &[PairDistance],
    active_sensors: &[bool],
) -> bool {
    let scene = &setup.scene;
    let params = &scene.params;
    if params.sensor_outlier <= 0.0 {
        return false;
    }
    let limit = MISFIT_SENSOR_SIGMAS * params.sigma_sensor;
    let (mut active, mut misfits) = (0usize, 0usize);
    // The sensor sets are the scene's last ones (`WeighScene::sensor_sets`).
    let first_sensor = scene.sets.len() - scene.sensor_count();
    let sensor_pairs = kept_pairs.get(first_sensor..).unwrap_or(&[]);
    for (pair, _) in sensor_pairs.iter().zip(active_sensors).filter(|(_, &a)| a) {
        active += 1;
        if pair.distance.abs() > limit {
            misfits += 1;
        }
    }
    2 * misfits > active
}
