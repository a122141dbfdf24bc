//! The tracker: one [`Tracker::step`] per measurement runs the paper's loop (Fig. 6).
//!
//! 1. Forward kinematics: link poses in the world `T_WL = T_WP · FK(q)`.
//! 2. Prediction (not on the first step): every particle and the kept estimate move by the
//!    predictor (default: their own contacts through the grasp matrix); then process noise on
//!    the particles (the kept estimate is predicted without noise: it is a tracked pose).
//! 3. Joint offsets (when [`TrackerConfig::joint_offsets`] is set; [`super::offsets`]): if
//!    every cloud so far (the initial one included) had converged on a plausible estimate,
//!    a Kalman update of the offsets with the predicted kept estimate taken as the object
//!    pose; the weighing and the next step's prediction use the corrected joints, and the
//!    prediction runs before the update (on the offsets of the previous step on both of its
//!    sides), so a change of the offsets does not move the object.
//! 4. Weighing of the N particles plus the kept estimate in slot N, with pairs.
//! 5. Estimate: the best particle replaces the kept estimate only if it beats it by
//!    `hysteresis_margin`; weighted mean, tangent covariance, ESS; plausibility.
//! 6. Recovery after `implausible_steps` implausible steps (the cloud re-drawn around the
//!    estimate with the initial spread × `recovery_inflation`, then re-weighed so it has
//!    contacts for the next prediction), otherwise systematic resampling (each copy keeps its
//!    ancestor's pairs). With [`ResamplePolicy::BelowEss`] the log-weights of steps without
//!    resampling accumulate, as importance sampling requires.
//!
//! A step validates its whole input before changing any state, and a failed main weighing
//! leaves the tracker as it was, so an `Err` can be followed by a corrected measurement.
//! All randomness comes from one seeded generator used sequentially: the same seed and a
//! deterministic backend give bit-identical estimates.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::backend::BackendChoice;
use super::config::EstimateMode;
use super::config::TrackerConfig;
use super::estimate::{
    best_index, mode_mean, reportable, should_switch, tangent_covariance, weighted_mean, Estimate,
};
use super::joints::JointFilter;
use super::measurement::Measurement;
use super::memory::{try_reserve, MemoryEstimate};
use super::offsets::{spread_covariance, JointOffsetEstimator, OffsetEvidence};
use super::particles::{
    check_world_pose, perturb_about, pull_towards, sample_initial, ParticleCloud, SpreadSampler,
};
use super::predict::{GraspMatrixPredictor, PredictContext, Predictor};
use super::resample::{
    effective_sample_size, normalize_log_weights, resample_systematic, ResamplePolicy,
};
use super::timing::{Phase, PhaseClock, StepTimes};
use super::uncertainty::set_position_sigmas;
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::{PairDistance, PairHints, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::{Error, Result};

/// The previous step, which the prediction starts from.
#[derive(Clone, Debug)]
struct Previous {
    t: f64,
    /// From the joints corrected by the offsets as they are now (the step's update included).
    link_poses_world: Vec<Pose>,
}

/// An active sensor farther than this many σ_s from the estimate's surface counts as a
/// misfit for [`Tracker`]'s plausibility (see `sensors_mostly_misfiring`).
const MISFIT_SENSOR_SIGMAS: f32 = 3.0;

/// The particle filter for one hand and one object.
pub struct Tracker {
    hand: Arc<HandModel>,
    object: Arc<ObjectModel>,
    scene: Arc<WeighScene>,
    config: TrackerConfig,
    weigher: Box<dyn Weigh + Send>,
    predictor: Box<dyn Predictor>,
    rng: StdRng,
    sensor_names: Vec<String>,
    cloud: ParticleCloud,
    /// Accumulated log-weights of steps without resampling (empty: all zero).
    carried: Vec<f32>,
    kept: Pose,
    kept_pairs: Vec<PairDistance>,
    previous: Option<Previous>,
    /// Consecutive implausible steps since the last recovery: k of them trigger the next.
    implausible_streak: u32,
    /// Consecutive implausible steps up to now, recoveries or not: what `plausible` reports.
    implausible_run: u32,
    /// Whether a step so far was plausible (see [`Estimate::acquired`]).
    acquired: bool,
    offsets: Option<JointOffsetEstimator>,
    /// The joint stream's filter ([`super::joints`]), as of the last committed step.
    joint_filter: JointFilter,
    /// The filter after this step's reading, committed with the weighing.
    pending_joint_filter: Option<JointFilter>,
    /// Posterior σ of every filtered joint at this step.
    joint_sigmas: Vec<f32>,
    /// Position σ of every sample set at this step ([`super::uncertainty`]).
    set_sigmas: Vec<f32>,
    /// Whether the next step updates the offsets: every cloud so far, the initial one
    /// included, converged and plausible.
    calibrate_next: bool,
    /// Where the last step's time went.
    times: StepTimes,
    // Scratch, reused every step.
    poses: Vec<Pose>,
    /// Rows of the cloud's pairs for the prediction (the particles' and the kept
    /// estimate's).
    prediction_rows: Vec<u32>,
    contacts: Vec<u32>,
    active: Vec<bool>,
    output: WeighOutput,
    weights: Vec<f64>,
    scratch_weights: Vec<f64>,
    /// This step's centred process-noise draws, one per particle (reused).
    noise_deltas: Vec<[f64; 6]>,
    ancestors: Vec<usize>,
    spare: ParticleCloud,
}

impl std::fmt::Debug for Tracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracker")
            .field("hand", &self.hand.name)
            .field("object", &self.object.name)
            .field("backend", &self.weigher.name())
            .field("predictor", &self.predictor.name())
            .field("particles", &self.config.particles)
            .finish()
    }
}

impl Tracker {
    /// A tracker with the default grasp-matrix predictor; builds the weighing scene (the
    /// object's distance field and the hand's sample sets) for `config.model`.
    /// Errors: an invalid config (naming the field), an object unusable for signed distances,
    /// a backend that cannot be created or cannot hold N.
    pub fn new(
        hand: Arc<HandModel>,
        object: Arc<ObjectModel>,
        config: TrackerConfig,
        backend: BackendChoice,
    ) -> Result<Tracker> {
        config.validate()?;
        let scene = Arc::new(WeighScene::new(&hand, &object, config.model)?);
        Self::with_scene(hand, object, scene, config, backend)
    }

    /// Like [`Tracker::new`] over a scene built beforehand (shared between trackers or
    /// backends). `scene.params` must equal `config.model`.
    pub fn with_scene(
        hand: Arc<HandModel>,
        object: Arc<ObjectModel>,
        scene: Arc<WeighScene>,
        config: TrackerConfig,
        backend: BackendChoice,
    ) -> Result<Tracker> {
        config.validate()?;
        if scene.params != config.model {
            return Err(Error::invalid(
                "model",
                "the scene was built for other measurement-model parameters",
            ));
        }
        if scene.link_count != hand.links.len() {
            return Err(Error::invalid(
                "scene",
                format!(
                    "built for {} links, hand '{}' has {}",
                    scene.link_count,
                    hand.name,
                    hand.links.len()
                ),
            ));
        }
        let pair_count = (config.particles + 1).checked_mul(scene.sets.len());
        if pair_count.is_none_or(|p| p > u32::MAX as usize) {
            return Err(Error::invalid(
                "particles",
                format!(
                    "{} particles x {} sample sets exceed the backends' 32-bit pair indices",
                    config.particles,
                    scene.sets.len()
                ),
            ));
        }
        let sets = scene.sets.len();
        let (gpu, max_buffer) = match &backend {
            BackendChoice::Gpu { device, .. } => (true, Some(device.limits().max_buffer_size)),
            BackendChoice::GpuDefault => (true, None),
            _ => (false, None),
        };
        MemoryEstimate::tracker(config.particles, sets, gpu).check(
            &format!("{} particles x {sets} sample sets", config.particles),
            config.memory_budget_bytes,
            max_buffer,
        )?;
        let weigher = backend.build(scene.clone(), &object)?;
        let mut rng = StdRng::seed_from_u64(config.seed);
        let mut cloud = ParticleCloud::default();
        // Every buffer whose size N decides, reserved now: a failed allocation is an error
        // here, and the steps do not allocate them again.
        let n = config.particles;
        let (mut poses, mut prediction_rows, mut contacts) = (Vec::new(), Vec::new(), Vec::new());
        let (mut output, mut weights, mut ancestors) =
            (WeighOutput::default(), Vec::new(), Vec::new());
        let (mut spare, mut carried, mut kept_pairs) =
            (ParticleCloud::default(), Vec::new(), Vec::new());
        for cloud in [&mut cloud, &mut spare] {
            try_reserve(&mut cloud.poses, n, "particles")?;
            try_reserve(&mut cloud.rows, n, "particles")?;
        }
        // The cloud's pairs and the weighing's are swapped every step: both hold n + 1 rows
        // (row n: the kept estimate's).
        try_reserve(&mut cloud.pairs, (n + 1) * sets, "particles")?;
        try_reserve(&mut poses, n + 1, "particles")?;
        try_reserve(&mut prediction_rows, n + 1, "particles")?;
        try_reserve(&mut contacts, n + 1, "particles")?;
        try_reserve(&mut output.log_weights, n + 1, "particles")?;
        try_reserve(&mut output.pairs, (n + 1) * sets, "particles")?;
        try_reserve(&mut weights, n, "particles")?;
        try_reserve(&mut ancestors, n, "particles")?;
        try_reserve(&mut carried, n, "particles")?;
        try_reserve(&mut kept_pairs, sets, "particles")?;
        sample_initial(
            &config.init,
            config.particles,
            object.centroid,
            &mut rng,
            &mut cloud.poses,
        )?;
        let sensor_names = scene.sensor_sets().iter().map(|s| s.name.clone()).collect();
        let predictor = Box::new(GraspMatrixPredictor::new(config.grasp));
        let offsets = config
            .joint_offsets
            .map(|c| JointOffsetEstimator::new(c, hand.dof()));
        let calibrate_next = offsets.as_ref().is_some_and(|o| {
            config.init.hypotheses.len() == 1
                && o.cloud_converged(&spread_covariance(&config.init.spread))
        });
        Ok(Tracker {
            joint_filter: JointFilter::new(config.joint_noise.clone(), hand.dof()),
            pending_joint_filter: None,
            joint_sigmas: Vec::new(),
            set_sigmas: Vec::new(),
            offsets,
            calibrate_next,
            times: StepTimes::default(),
            kept: config.init.heaviest(),
            hand,
            object,
            scene,
            weigher,
            predictor,
            rng,
            sensor_names,
            cloud,
            carried,
            kept_pairs,
            previous: None,
            implausible_streak: 0,
            implausible_run: 0,
            acquired: false,
            poses,
            prediction_rows,
            contacts,
            active: Vec::new(),
            output,
            weights,
            scratch_weights: Vec::new(),
            noise_deltas: Vec::new(),
            ancestors,
            spare,
            config,
        })
    }

    /// Replaces the predictor (e.g. [`super::StaticPredictor`] or a planner's
    /// [`super::GivenMotionPredictor`]).
    pub fn with_predictor(mut self, predictor: Box<dyn Predictor>) -> Tracker {
        self.predictor = predictor;
        self
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// The weighing scene (sample sets, distance field).
    pub fn scene(&self) -> &Arc<WeighScene> {
        &self.scene
    }

    /// The backend's description.
    pub fn backend_name(&self) -> String {
        self.weigher.name()
    }

    /// The particles (object poses in the world), after the last step's resampling.
    pub fn particles(&self) -> &[Pose] {
        &self.cloud.poses
    }

    /// The kept estimate: the pose the last [`Estimate`] reported (before the first step, the
    /// heaviest initial hypothesis).
    pub fn estimate_pose(&self) -> Pose {
        self.kept
    }

    /// The wall-clock time of each phase of the last [`Tracker::step`] (of its successful
    /// part, for a step that failed), and how long its weighing waited for a device.
    pub fn last_step_times(&self) -> StepTimes {
        self.times
    }

    /// The estimated joint offsets (documented joint order; subtract them from measured
    /// joints), or `None` without [`TrackerConfig::joint_offsets`].
    pub fn joint_offsets(&self) -> Option<Vec<f32>> {
        self.offsets.as_ref().map(JointOffsetEstimator::offsets)
    }

    /// Runs one filter step on `m` (module docs). Errors (state unchanged): a non-finite or
    /// decreasing time, a non-finite or non-unit palm pose, joint errors from forward
    /// kinematics (count, NaN, limits, unknown names), unknown tactile sensor names, a
    /// failed weighing.
    pub fn step(&mut self, m: &Measurement) -> Result<Estimate> {
        self.times = StepTimes::default();
        let mut clock = PhaseClock::start();
        let (joints_measured, mut link_poses) = self.check_measurement(m)?;
        clock.lap(Phase::Kinematics, &mut self.times);
        let n = self.config.particles;
        let s = self.scene.sets.len();

        // Prediction, on copies: nothing is committed before the weighing succeeded.
        self.poses.clear();
        self.poses.extend_from_slice(&self.cloud.poses);
        self.poses.push(self.kept);
        self.contacts.clear();
        // The kept estimate predicts from its own pairs, written into row n of the cloud's
        // pairs (the row its pose was weighed in, which no particle carries).
        let has_pairs = self.previous.is_some()
            && self.cloud.pairs.len() >= (n + 1) * s
            && self.kept_pairs.len() == s;
        self.prediction_rows.clear();
        if has_pairs {
            self.cloud.pairs[n * s..(n + 1) * s].copy_from_slice(&self.kept_pairs);
            if !self.cloud.rows.is_empty() {
                self.prediction_rows.extend_from_slice(&self.cloud.rows);
                self.prediction_rows.push(n as u32);
            }
        }
        let carried: &[PairDistance] = match has_pairs {
            true => &self.cloud.pairs[..(n + 1) * s],
            false => &[],
        };
        if let Some(prev) = &self.previous {
            let ctx = PredictContext {
                sets: &self.scene.sets,
                field: &self.scene.field,
                unilateral: self.config.unilateral_contacts,
                sliding: self.config.grasp.tangential_weight < 1.0,
                link_poses_before: &prev.link_poses_world,
                link_poses_now: &link_poses,
                pairs: carried,
                rows: &self.prediction_rows,
                active_sensors: &self.active,
                solo_from: n,
                contact_distance: self.config.contact_distance,
                centroid_object: self.object.centroid,
                set_sigmas: &self.set_sigmas,
                t_before: prev.t,
                t_now: m.t,
            };
            self.predictor
                .predict(&ctx, &mut self.poses, &mut self.contacts)?;
            clock.lap(Phase::Prediction, &mut self.times);
            let noise = SpreadSampler::new(
                &self.config.process_noise.spread(m.t - prev.t),
                "process_noise",
            )?;
            let reversion = self.config.process_noise.reversion;
            noise.draw_centred(n, &mut self.rng, &mut self.noise_deltas);
            let (particles, kept) = self.poses.split_at_mut(n);
            for (pose, delta) in particles.iter_mut().zip(&self.noise_deltas) {
                if reversion > 0.0 {
                    *pose = pull_towards(pose, &kept[0], self.object.centroid, reversion);
                }
                *pose = perturb_about(pose, self.object.centroid, *delta);
            }
            clock.lap(Phase::ProcessNoise, &mut self.times);
        }

        // Offsets, on a copy (committed with the weighing): updated at the predicted kept
        // estimate, then the links again. The prediction above used the offsets of the
        // previous step on both sides, so the update does not move the object.
        let mut updated_offsets = None;
        if let Some(estimator) = self.offsets.as_ref().filter(|_| self.calibrate_next) {
            let mut estimator = estimator.clone();
            let rows = estimator.update(&OffsetEvidence {
                hand: &self.hand,
                scene: &self.scene,
                palm_world: &m.palm_world,
                joints_measured: &joints_measured,
                active_sensors: &self.active,
                object_world: &self.poses[n],
            })?;
            if rows > 0 {
                let q = estimator.corrected(&self.hand, &joints_measured);
                link_poses = self.hand.link_poses_world(&m.palm_world, &q)?;
            }
            updated_offsets = Some(estimator);
            clock.lap(Phase::Kinematics, &mut self.times);
        }

        // Each particle's search starts where its ancestor's ended (the same pairs result).
        let hints = PairHints {
            pairs: carried,
            rows: &self.prediction_rows,
        };
        let input = WeighInput {
            particles: &self.poses,
            link_poses_world: &link_poses,
            active_sensors: &self.active,
            set_sigmas: &self.set_sigmas,
        };
        weigh_checked(self.weigher.as_mut(), &input, &hints, s, &mut self.output)?;
        clock.lap(Phase::Weighing, &mut self.times);
        self.times.device_wait += self.weigher.last_device_wait();

        // Commit the joint filter, the offsets, the prediction and the weighing.
        if let Some(filter) = self.pending_joint_filter.take() {
            self.joint_filter = filter;
        }
        if updated_offsets.is_some() {
            self.offsets = updated_offsets;
        }
        let lw = &self.output.log_weights;
        self.kept = self.poses[n];
        self.kept_pairs.clear();
        self.kept_pairs
            .extend_from_slice(&self.output.pairs[n * s..]);
        // The weighing's pairs become the cloud's (by swapping buffers, not copying).
        self.cloud
            .replace_weighed(&self.poses[..n], &mut self.output.pairs);
        let mut kept_ll = lw[n];

        // Estimate with hysteresis.
        let best = best_index(&lw[..n]);
        let best_ll = best.map_or(f32::NEG_INFINITY, |b| lw[b]);
        // Both modes switch by the paper's rule; the mode mean then reports the mean of the
        // best particle's mode instead of the particle itself.
        let switched =
            best.is_some_and(|_| should_switch(kept_ll, best_ll, self.config.hysteresis_margin));
        if let Some(b) = best.filter(|_| switched) {
            self.kept = self.cloud.poses[b];
            self.kept_pairs.clear();
            self.kept_pairs
                .extend_from_slice(&self.cloud.pairs[b * s..(b + 1) * s]);
            kept_ll = best_ll;
        }
        let contacts = if switched {
            best.and_then(|b| self.contacts.get(b))
        } else {
            self.contacts.get(n)
        }
        .copied()
        .unwrap_or(0) as usize;

        // Cloud statistics on the accumulated weights.
        let mut total: Vec<f32> = lw[..n].to_vec();
        if self.carried.len() == n {
            for (t, c) in total.iter_mut().zip(&self.carried) {
                *t += c;
            }
        }
        normalize_log_weights(&total, &mut self.weights);
        let ess = effective_sample_size(&self.weights);
        let mean = weighted_mean(&self.cloud.poses, &self.weights);
        let covariance = tangent_covariance(&self.cloud.poses, &self.weights, &mean);
        if self.config.estimate == EstimateMode::ModeMean && switched {
            // The mean of the chosen pose's mode; it is predicted next step with the chosen
            // pose's pairs (it lies within the mode radius of it).
            self.kept = mode_mean(
                &self.cloud.poses,
                &self.weights,
                &self.kept,
                self.config.mode_radius_m,
                self.config.mode_radius_rad,
                &mut self.scratch_weights,
            );
        }

        // Plausibility over the last k steps.
        let top = if best_ll.is_finite() && (!kept_ll.is_finite() || best_ll > kept_ll) {
            best_ll
        } else {
            kept_ll
        };
        let plausible_now = top.is_finite()
            && top >= self.config.implausible_threshold
            && !self.sensors_mostly_misfiring();
        let (streak, run) = if plausible_now {
            (0, 0)
        } else {
            (
                self.implausible_streak.saturating_add(1),
                self.implausible_run.saturating_add(1),
            )
        };
        self.implausible_streak = streak;
        self.implausible_run = run;
        // A recovery restarts the count towards the next one, not what is reported: a cloud
        // re-spread around a wrong estimate is still lost until a step is plausible again.
        let plausible = run < self.config.implausible_steps;
        self.acquired |= plausible_now;
        let contradicting_links = self.contradicting_links();

        let recovered = streak >= self.config.implausible_steps;
        // Only while the cloud has stayed converged since the initial guess: offsets fitted
        // to a pose the biased joints themselves produced would be circular (the pose
        // and the offsets trade off), so the reference is the guess the tracker started from.
        self.calibrate_next = self.calibrate_next
            && plausible_now
            && !recovered
            && self
                .offsets
                .as_ref()
                .is_some_and(|o| o.cloud_converged(&covariance));
        clock.lap(Phase::Estimate, &mut self.times);
        if recovered {
            self.recover(&link_poses, &mut clock)?;
        } else {
            self.resample(&total, ess);
        }
        clock.lap(Phase::Resampling, &mut self.times);
        self.previous = Some(Previous {
            t: m.t,
            link_poses_world: link_poses,
        });
        Ok(Estimate {
            t: m.t,
            pose: self.kept,
            log_likelihood: reportable(kept_ll),
            switched,
            best_log_likelihood: reportable(best_ll),
            plausible_now,
            plausible,
            acquired: self.acquired,
            contradicting_links,
            mean,
            covariance,
            ess: ess as f32,
            recovered,
            contacts,
        })
    }

    /// Validates `m` completely and returns its joint vector (as filtered by the joint
    /// filter, before the offsets) and the link poses in the world (from the corrected joints
    /// when offsets are estimated); fills `self.active` and the pending joint filter (committed
    /// with the weighing) only on success.
    fn check_measurement(&mut self, m: &Measurement) -> Result<(Vec<f32>, Vec<Pose>)> {
        if !m.t.is_finite() {
            return Err(Error::invalid("t", format!("time {} is not finite", m.t)));
        }
        if let Some(prev) = &self.previous {
            if m.t < prev.t {
                return Err(Error::invalid(
                    "t",
                    format!(
                        "time went backwards: {} s after {} s; measurements must come in order",
                        m.t, prev.t
                    ),
                ));
            }
        }
        check_world_pose(&m.palm_world, "palm_world")?;
        let measured = m.joints.to_vector(&self.hand)?;
        // The measured vector is checked (count, NaN, limits) before it is filtered.
        self.hand.check_joint_vector(&measured)?;
        let mut filter = self.joint_filter.clone();
        let q = self
            .hand
            .clamp_to_limits(&filter.filter(m.t, &measured, &mut self.joint_sigmas));
        let corrected = match &self.offsets {
            Some(offsets) => offsets.corrected(&self.hand, &q),
            None => q.clone(),
        };
        let link_poses = self.hand.link_poses_world(&m.palm_world, &corrected)?;
        set_position_sigmas(
            &self.hand,
            &self.scene.sets,
            &corrected,
            &self.joint_sigmas,
            &mut self.set_sigmas,
        )?;
        self.pending_joint_filter = Some(filter);
        let names: Vec<&str> = self.sensor_names.iter().map(String::as_str).collect();
        let mut active = Vec::new();
        m.active_sensors(&names, &mut active)?;
        self.active = active;
        Ok((q, link_poses))
    }

    /// The kept estimate's penetrating links, worst first.
    fn contradicting_links(&self) -> Vec<(String, f32)> {
        let mut links: Vec<(usize, f32)> = self
            .scene
            .sets
            .iter()
            .zip(&self.kept_pairs)
            .enumerate()
            .filter(|(_, (set, p))| set.kind == SetKind::Link && p.distance < 0.0)
            .map(|(j, (_, p))| (j, p.distance))
            .collect();
        links.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        links
            .into_iter()
            .take(self.config.reported_links)
            .map(|(j, d)| (self.scene.sets[j].name.clone(), d))
            .collect()
    }

    /// With misfires in the model (`model.sensor_outlier` ε > 0) a far sensor costs at most
    /// `log ε`, so a few active sensors that the estimate does not explain can no longer reach
    /// the implausibility threshold (4 fingertips, ε = 0.01: −18.4 > −20) and a pose 10 m away
    /// would pass as "every reading misfired". A pose that leaves more than half of the
    /// active sensors farther than 3 σ_s from its surface does not fit the measurement,
    /// whatever ε. With ε = 0 the paper's threshold alone decides.
    fn sensors_mostly_misfiring(&self) -> bool {
        let params = &self.scene.params;
        if params.sensor_outlier <= 0.0 {
            return false;
        }
        let limit = MISFIT_SENSOR_SIGMAS * params.sigma_sensor;
        let (mut active, mut misfits) = (0usize, 0usize);
        // The sensor sets are the scene's last ones (`WeighScene::sensor_sets`).
        let first_sensor = self.scene.sets.len() - self.scene.sensor_count();
        let sensor_pairs = self.kept_pairs.get(first_sensor..).unwrap_or(&[]);
        for (pair, _) in sensor_pairs.iter().zip(&self.active).filter(|(_, &a)| a) {
            active += 1;
            if pair.distance.abs() > limit {
                misfits += 1;
            }
        }
        2 * misfits > active
    }

    /// Systematic resampling by the configured policy (`total`: accumulated log-weights).
    fn resample(&mut self, total: &[f32], ess: f64) {
        let n = self.config.particles;
        let due = match self.config.resample {
            ResamplePolicy::Always => true,
            ResamplePolicy::BelowEss(f) => ess < f64::from(f) * n as f64,
        };
        if !due {
            self.carried.clear();
            self.carried.extend_from_slice(total);
            return;
        }
        let u: f64 = self.rng.random();
        // All-impossible clouds keep their particles (identity ancestors); the estimate
        // already says so through `plausible_now`.
        resample_systematic(total, u, &mut self.weights, &mut self.ancestors);
        self.cloud.resample_from(&self.ancestors, &mut self.spare);
        self.carried.clear();
    }

    /// Re-draws the cloud around the kept estimate with the inflated initial spread and
    /// weighs it, so the next prediction knows its contacts.
    fn recover(&mut self, link_poses: &[Pose], clock: &mut PhaseClock) -> Result<()> {
        let spread = self
            .config
            .init
            .spread
            .scaled(self.config.recovery_inflation);
        let sampler = SpreadSampler::new(&spread, "init.spread")?;
        let n = self.config.particles;
        self.poses.clear();
        sampler.draw_centred(n, &mut self.rng, &mut self.noise_deltas);
        let (kept, centroid) = (self.kept, self.object.centroid);
        self.poses.extend(
            self.noise_deltas
                .iter()
                .map(|d| perturb_about(&kept, centroid, *d)),
        );
        self.poses.push(self.kept);
        let s = self.scene.sets.len();
        clock.lap(Phase::Resampling, &mut self.times);
        let input = WeighInput {
            particles: &self.poses,
            link_poses_world: link_poses,
            active_sensors: &self.active,
            set_sigmas: &self.set_sigmas,
        };
        let hints = PairHints::default();
        weigh_checked(self.weigher.as_mut(), &input, &hints, s, &mut self.output)?;
        clock.lap(Phase::Weighing, &mut self.times);
        self.times.device_wait += self.weigher.last_device_wait();
        self.cloud
            .replace_weighed(&self.poses[..n], &mut self.output.pairs);
        self.carried.clear();
        self.implausible_streak = 0;
        Ok(())
    }
}

/// One weighing with pairs, checking that the backend returned what was asked.
fn weigh_checked(
    weigher: &mut dyn Weigh,
    input: &WeighInput<'_>,
    hints: &PairHints<'_>,
    sets: usize,
    out: &mut WeighOutput,
) -> Result<()> {
    let poses = input.particles;
    weigher.weigh_hinted(input, hints, true, out)?;
    if out.log_weights.len() != poses.len() || out.pairs.len() != poses.len() * sets {
        return Err(Error::invalid(
            "backend",
            format!(
                "'{}' returned {} log-weights and {} pairs for {} poses x {sets} sets",
                weigher.name(),
                out.log_weights.len(),
                out.pairs.len(),
                poses.len()
            ),
        ));
    }
    Ok(())
}
