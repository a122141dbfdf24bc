//! The simulated grasp the example tracks: `inhand::sim`'s truth (hand, object, joints,
//! touch) fed step by step to a `Tracker`, as `inhand simulate` does for its first run.

use std::path::Path;

use inhand::filter::{BackendChoice, Estimate, Measurement, Tracker};
use inhand::sim::measure::{JointSensor, SimMeasurement};
use inhand::sim::run::{run_seed, SimSetup};
use inhand::sim::track::{initial_guess, to_measurement, tracker_config};
use inhand::sim::truth_run::TrueStep;
use inhand::sim::SimConfig;
use inhand::{Pose, Result};

/// What a frame needs of the next measurement.
#[derive(Clone)]
pub struct Measured {
    /// Link poses in the world from the measured joints.
    pub link_poses_world: Vec<Pose>,
    /// Sensor flags in the scene's sensor-set order.
    pub active_sensors: Vec<bool>,
    measurement: Measurement,
}

/// A simulated run and its tracker.
pub struct SimulatedGrasp {
    /// Hand, object, scene and the plan of the truth.
    pub setup: SimSetup,
    /// The truth's steps (a short run: kept in memory for random access).
    pub truth: Vec<TrueStep>,
    /// The tracker (its scene is `setup.scene`).
    pub tracker: Tracker,
    sensor: JointSensor,
    next: usize,
    /// The next step's measurement, once read (the joint sensor's noise is drawn once).
    pending: Option<Measured>,
}

impl SimulatedGrasp {
    /// Computes the truth of `config` for the hand and object files and starts run 0's tracker.
    pub fn new(
        hand: &Path,
        object: &Path,
        config: SimConfig,
        backend: BackendChoice,
    ) -> Result<Self> {
        let setup = SimSetup::load(hand, object, config)?;
        let config = &setup.config;
        let seed = run_seed(config.seed, 0);
        let truth = setup.truth.collect()?;
        let first = &truth[0];
        let guess = initial_guess(&first.object_world, setup.object.centroid, config, seed);
        let tracker = Tracker::with_scene(
            setup.hand.clone(),
            setup.object.clone(),
            setup.scene.clone(),
            tracker_config(config, guess, seed),
            backend,
        )?;
        let sensor = JointSensor::new(
            &setup.hand,
            config.joint_bias_deg.to_radians(),
            config.joint_noise_deg.to_radians(),
            seed.wrapping_add(1),
        )?;
        Ok(Self {
            setup,
            truth,
            tracker,
            sensor,
            next: 0,
            pending: None,
        })
    }

    /// Index of the truth step the next measurement comes from (the last one once the run
    /// is over).
    pub fn next_step(&self) -> usize {
        self.next.min(self.truth.len() - 1)
    }

    /// The next measurement (read once, kept for [`step`](Self::step)).
    pub fn measure(&mut self) -> Result<Measured> {
        if let Some(m) = &self.pending {
            return Ok(m.clone());
        }
        let truth = &self.truth[self.next_step()];
        let joints = self.sensor.read(&truth.q);
        let link_poses_world = self
            .setup
            .hand
            .link_poses_world(&truth.palm_world, &joints)?;
        let measurement = to_measurement(&SimMeasurement {
            t: truth.t,
            joints,
            palm_world: truth.palm_world,
            tactile: truth.tactile.clone(),
        });
        let names: Vec<&str> = self
            .setup
            .scene
            .sensor_sets()
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        let mut active_sensors = Vec::new();
        measurement.active_sensors(&names, &mut active_sensors)?;
        let measured = Measured {
            link_poses_world,
            active_sensors,
            measurement,
        };
        self.pending = Some(measured.clone());
        Ok(measured)
    }

    /// Steps the tracker on the next measurement; `None` once the run is over.
    pub fn step(&mut self) -> Result<Option<Estimate>> {
        if self.next >= self.truth.len() {
            return Ok(None);
        }
        let measured = self.measure()?;
        let estimate = self.tracker.step(&measured.measurement)?;
        self.pending = None;
        self.next += 1;
        Ok(Some(estimate))
    }
}
