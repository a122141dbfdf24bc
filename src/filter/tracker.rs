//! The tracker: one [`Tracker::step`] per measurement runs the paper's loop (Fig. 6), as a
//! flat list of phases, each a function in a file of its own under `src/filter/step/`:
//!
//! 1. `measure.rs`: the whole input validated before any state changes; the joint readings
//!    filtered, forward kinematics `T_WL = T_WP · FK(q)`, each sample set's σ.
//! 2. `prediction.rs` (not on the first step): every particle and the kept estimate move by
//!    the predictor (default: their own contacts through the grasp matrix); then
//!    `process_noise.rs` on the particles (the kept estimate is predicted without noise: it
//!    is a tracked pose).
//! 3. `calibration.rs` (when [`TrackerConfig::joint_offsets`] is set; [`super::offsets`]):
//!    if every cloud so far (the initial one included) had converged on a plausible
//!    estimate, a Kalman update of the offsets with the predicted kept estimate taken as the
//!    object pose; the weighing and the next step's prediction use the corrected joints, and
//!    the prediction runs before the update (on the offsets of the previous step on both of
//!    its sides), so a change of the offsets does not move the object.
//! 4. `weighing.rs`: the N particles plus the kept estimate in slot N, with pairs.
//! 5. `commit.rs`: the one place where the step's results become the tracker's state;
//!    then `facts.rs` adds the standing facts' and the camera frames' terms to the weighed
//!    log-weights ([`super::fact`]).
//! 6. Estimate: `statistics.rs` (weighted mean, tangent covariance, ESS), `choose.rs` (the
//!    best particle replaces the kept estimate only if it beats it by `hysteresis_margin`),
//!    `plausibility.rs`.
//! 7. `recovery.rs` after `implausible_steps` implausible steps (the cloud re-drawn around
//!    the estimate with the initial spread × `recovery_inflation`, then re-weighed so it has
//!    contacts for the next prediction), otherwise `resampling.rs` (systematic, each copy
//!    keeping its ancestor's pairs); the cloud history of the late camera frames records
//!    the step (`facts.rs`). With [`ResamplePolicy::BelowEss`] the log-weights of
//!    steps without resampling accumulate, as importance sampling requires.
//!
//! The tracker holds the backend, the predictor, the generator and the state structs of the
//! phases (`step/mod.rs` lists them); new state goes into those, not into new fields here.
//!
//! A step validates its whole input before changing any state, and a failed main weighing
//! leaves the tracker as it was (its generator included: the process noise draws from a copy
//! that the commit adopts), so an `Err` can be followed by a
//! corrected measurement. All randomness comes from one seeded generator used sequentially:
//! the same seed and a deterministic backend give bit-identical estimates.
//!
//! [`ResamplePolicy::BelowEss`]: super::ResamplePolicy::BelowEss

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::SeedableRng;

use super::backend::BackendChoice;
use super::config::TrackerConfig;
use super::estimate::{reportable, Estimate};
use super::fact::{Fact, FrameVerdict, PoseObservation};
use super::measurement::Measurement;
use super::memory::MemoryEstimate;
use super::offsets::JointOffsetEstimator;
use super::particles::sample_initial;
use super::predict::{GraspMatrixPredictor, Predictor};
use super::step::calibration::{calibrate, plan_next};
use super::step::choose::choose;
use super::step::cloud_state::{CloudState, Previous};
use super::step::commit::commit;
use super::step::facts::Facts;
use super::step::joint_model::JointModel;
use super::step::measure::measure;
use super::step::plausibility::Plausibility;
use super::step::prediction::predict;
use super::step::process_noise::add_process_noise;
use super::step::recovery::recover;
use super::step::resampling::resample;
use super::step::scratch::{reserve, Scratch};
use super::step::setup::Setup;
use super::step::statistics::cloud_statistics;
use super::step::weighing::weigh_predicted;
use super::timing::{Phase, PhaseClock, StepTimes};
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::{Weigh, WeighScene};
use crate::{Error, Result};

/// The particle filter for one hand and one object.
pub struct Tracker {
    /// The hand, the object, the scene and the configuration, fixed.
    setup: Setup,
    /// The weighing backend.
    weigher: Box<dyn Weigh + Send>,
    /// The motion model of the prediction.
    predictor: Box<dyn Predictor>,
    /// The one generator every draw comes from, in sequence.
    rng: StdRng,
    /// The joint filter, the offsets and this step's σ.
    joints: JointModel,
    /// The counts of implausible steps.
    plausibility: Plausibility,
    /// The particles, the kept estimate and the previous step.
    state: CloudState,
    /// The buffers each step reuses.
    scratch: Scratch,
    /// Where the last step's time went.
    times: StepTimes,
    /// The standing facts, the queued camera frames and the cloud history.
    facts: Facts,
}

impl std::fmt::Debug for Tracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracker")
            .field("hand", &self.setup.hand.name)
            .field("object", &self.setup.object.name)
            .field("backend", &self.weigher.name())
            .field("predictor", &self.predictor.name())
            .field("particles", &self.setup.config.particles)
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
        check_scene(&hand, &scene, &config)?;
        check_memory(&scene, &config, &backend)?;
        let weigher = backend.build(scene.clone(), &object)?;
        let mut rng = StdRng::seed_from_u64(config.seed);
        let (mut state, mut scratch) = (CloudState::default(), Scratch::default());
        // Every buffer whose size N decides, reserved now: a failed allocation is an error
        // here, and the steps do not allocate them again.
        reserve(config.particles, scene.sets.len(), &mut state, &mut scratch)?;
        sample_initial(
            &config.init,
            config.particles,
            object.centroid,
            &mut rng,
            &mut state.cloud.poses,
        )?;
        state.kept = config.init.heaviest();
        let sensor_names = scene.sensor_sets().iter().map(|s| s.name.clone()).collect();
        let predictor = Box::new(GraspMatrixPredictor::new(config.grasp));
        Ok(Tracker {
            joints: JointModel::new(&config, &hand),
            setup: Setup {
                hand,
                object,
                scene,
                config,
                sensor_names,
            },
            weigher,
            predictor,
            rng,
            plausibility: Plausibility::default(),
            state,
            scratch,
            times: StepTimes::default(),
            facts: Facts::default(),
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
        &self.setup.config
    }

    /// The weighing scene (sample sets, distance field).
    pub fn scene(&self) -> &Arc<WeighScene> {
        &self.setup.scene
    }

    /// The backend's description.
    pub fn backend_name(&self) -> String {
        self.weigher.name()
    }

    /// The particles (object poses in the world), after the last step's resampling.
    pub fn particles(&self) -> &[Pose] {
        &self.state.cloud.poses
    }

    /// The cloud as the last step weighed it, before its resampling (or recovery): the
    /// particles (object poses in the world) and their accumulated log-weights, row by row;
    /// the step's estimate has the mean, covariance and ESS of these weights. Before the
    /// first step: the initial cloud and no log-weights (an empty slice: all equal).
    pub fn weighed_cloud(&self) -> (&[Pose], &[f32]) {
        if self.state.weighed.is_empty() {
            return (&self.state.cloud.poses, &[]);
        }
        (&self.state.weighed, &self.scratch.total_log_weights)
    }

    /// The kept estimate: the pose the last [`Estimate`] reported (before the first step, the
    /// heaviest initial hypothesis).
    pub fn estimate_pose(&self) -> Pose {
        self.state.kept
    }

    /// The wall-clock time of each phase of the last [`Tracker::step`] (of its successful
    /// part, for a step that failed), and how long its weighing waited for a device.
    pub fn last_step_times(&self) -> StepTimes {
        self.times
    }

    /// The estimated joint offsets (documented joint order; subtract them from measured
    /// joints), or `None` without [`TrackerConfig::joint_offsets`].
    pub fn joint_offsets(&self) -> Option<Vec<f32>> {
        self.joints
            .offsets
            .as_ref()
            .map(JointOffsetEstimator::offsets)
    }

    /// Adds a standing fact ([`super::fact`]): from the next step on, every step adds its
    /// term to each particle's and the kept estimate's log-weight.
    pub fn add_fact(&mut self, fact: Box<dyn Fact>) {
        self.facts.standing.push(fact);
    }

    /// Gives a camera frame to the next step, which applies it at its stamp (on the cloud
    /// history) unless it is rejected ([`super::fact`]); the first frame starts the history.
    /// Errors (nothing queued): a non-finite stamp or pose, a covariance that is not
    /// symmetric positive definite.
    pub fn observe_pose(&mut self, frame: PoseObservation) -> Result<()> {
        self.facts.observe(frame)
    }

    /// Keeps the cloud history over `seconds` from now on (before any frame is given, so that
    /// the first late frame finds it); errors: not finite or negative.
    pub fn set_fact_history(&mut self, seconds: f64) -> Result<()> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(Error::invalid("fact history", format!("{seconds} s")));
        }
        self.facts.history_s = Some(seconds);
        Ok(())
    }

    /// What became of the last step's camera frames, in stamp order.
    pub fn last_frames(&self) -> &[FrameVerdict] {
        &self.facts.verdicts
    }

    /// Runs one filter step on `m` (module docs). Errors (state unchanged): a non-finite or
    /// decreasing time, a non-finite or non-unit palm pose, joint errors from forward
    /// kinematics (count, NaN, limits, unknown names), unknown tactile sensor names, a
    /// failed weighing.
    pub fn step(&mut self, m: &Measurement) -> Result<Estimate> {
        let mut clock = PhaseClock::start(&mut self.times);
        let setup = &self.setup;
        let (joints, state, scratch) = (&mut self.joints, &mut self.state, &mut self.scratch);
        let mut pending = measure(setup, m, state, &self.rng, joints, scratch)?;
        clock.lap(Phase::Kinematics);
        let predictor = self.predictor.as_mut();
        if let Some(t_before) = predict(setup, predictor, state, joints, scratch, &pending, m.t)? {
            clock.lap(Phase::Prediction);
            add_process_noise(setup, &mut pending.rng, scratch, m.t - t_before)?;
            clock.lap(Phase::ProcessNoise);
        }
        if calibrate(setup, m, joints, scratch, &mut pending)? {
            clock.lap(Phase::Kinematics);
        }
        let weigher = self.weigher.as_mut();
        weigh_predicted(setup, weigher, state, joints, scratch, &pending)?;
        clock.lap(Phase::Weighing);
        clock.add_device_wait(weigher.last_device_wait());
        // Nothing has changed before this line.
        let link_poses = commit(setup, pending, &mut self.rng, joints, state, scratch);
        let gate = self.plausibility.last_plausible();
        let vision_rejected = self
            .facts
            .apply(setup, state, scratch, &link_poses, m.t, gate);
        let stats = cloud_statistics(setup, state, scratch);
        let choice = choose(setup, state, scratch);
        let verdict = self.plausibility.judge(setup, state, scratch, &choice);
        plan_next(joints, &verdict, &stats.covariance);
        clock.lap(Phase::Estimate);
        if verdict.recover {
            recover(
                setup,
                &mut self.rng,
                weigher,
                state,
                joints,
                scratch,
                &link_poses,
                &mut clock,
            )?;
            self.plausibility.restart_streak();
        } else {
            resample(setup, &mut self.rng, state, scratch, &stats);
        }
        clock.lap(Phase::Resampling);
        let recovered = verdict.recover;
        self.facts
            .record(m.t, state, scratch, &link_poses, recovered);
        state.previous = Some(Previous {
            t: m.t,
            link_poses_world: link_poses,
        });
        Ok(Estimate {
            t: m.t,
            pose: state.kept,
            log_likelihood: reportable(choice.kept_ll),
            switched: choice.switched,
            best_log_likelihood: reportable(choice.best_ll),
            plausible_now: verdict.plausible_now,
            plausible: verdict.plausible,
            acquired: verdict.acquired,
            contradicting_links: verdict.contradicting_links,
            mean: stats.mean,
            covariance: stats.covariance,
            ess: stats.ess as f32,
            recovered: verdict.recover,
            contacts: choice.contacts,
            vision_rejected,
        })
    }
}

/// The scene must be built for the config's model parameters and the hand's links, and N
/// particles' pairs must fit the backends' 32-bit pair indices.
fn check_scene(hand: &HandModel, scene: &WeighScene, config: &TrackerConfig) -> Result<()> {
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
    Ok(())
}

/// The memory N particles need on the chosen backend, within the config's budget and the
/// device's largest buffer.
fn check_memory(scene: &WeighScene, config: &TrackerConfig, backend: &BackendChoice) -> Result<()> {
    let sets = scene.sets.len();
    let (gpu, max_buffer) = match backend {
        BackendChoice::Gpu { device, .. } => (true, Some(device.limits().max_buffer_size)),
        BackendChoice::GpuDefault => (true, None),
        _ => (false, None),
    };
    MemoryEstimate::tracker(config.particles, sets, gpu).check(
        &format!("{} particles x {sets} sample sets", config.particles),
        config.memory_budget_bytes,
        max_buffer,
    )
}
