//! Ground-truth distances between the simulated hand and the TRUE object pose.
//!
//! The simulator needs the same pair distances the filter weighs (the auto-grasp closes a
//! finger until its pair distance reaches zero, tactile readings come from the sensor sets'
//! distances), evaluated at one pose: the truth. It uses the fast CPU backend on one particle,
//! so truth and filter agree on what "touching" means (the same surface samples).

use std::sync::Arc;

use crate::pose::Pose;
use crate::weigh::fast_cpu::FastCpuWeigher;
use crate::weigh::{PairDistance, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::Result;

/// Evaluates true pair distances of every sample set of a scene.
pub struct TruthProbe {
    scene: Arc<WeighScene>,
    weigher: FastCpuWeigher,
    out: WeighOutput,
    all_sensors: Vec<bool>,
    no_sensors: Vec<bool>,
}

impl TruthProbe {
    /// A probe over `scene` (the same scene the tracker weighs).
    pub fn new(scene: Arc<WeighScene>) -> Self {
        let sensors = scene
            .sets
            .iter()
            .filter(|s| s.kind == SetKind::Sensor)
            .count();
        Self {
            weigher: FastCpuWeigher::new(scene.clone()),
            scene,
            out: WeighOutput::default(),
            all_sensors: vec![true; sensors],
            no_sensors: vec![false; sensors],
        }
    }

    /// The scene probed.
    pub fn scene(&self) -> &WeighScene {
        &self.scene
    }

    /// The scene probed, shared.
    pub fn scene_arc(&self) -> Arc<WeighScene> {
        self.scene.clone()
    }

    /// Pair distances of every set (scene order) for the object at `object_world` and the hand
    /// links at `link_poses_world` (metres, clamped to `d_max` like the filter's).
    pub fn pairs(
        &mut self,
        object_world: &Pose,
        link_poses_world: &[Pose],
    ) -> Result<&[PairDistance]> {
        self.weigh_one(object_world, link_poses_world, true)
    }

    /// Like [`TruthProbe::pairs`], but only the link sets' distances are meaningful (every
    /// sensor set inactive, so backends may skip them: the IK needs the links only).
    pub fn link_pairs(
        &mut self,
        object_world: &Pose,
        link_poses_world: &[Pose],
    ) -> Result<&[PairDistance]> {
        self.weigh_one(object_world, link_poses_world, false)
    }

    /// Weighs the one pose; `sensors` makes every sensor set active (else every one inactive).
    fn weigh_one(
        &mut self,
        object_world: &Pose,
        link_poses_world: &[Pose],
        sensors: bool,
    ) -> Result<&[PairDistance]> {
        let particles = [*object_world];
        let input = WeighInput {
            particles: &particles,
            link_poses_world,
            // Every sensor set "active" for the truth's tactile readings: backends may skip the
            // distances of inactive ones, which the IK does not need.
            active_sensors: if sensors {
                &self.all_sensors
            } else {
                &self.no_sensors
            },
            set_sigmas: &[],
        };
        self.weigher.weigh(&input, true, &mut self.out)?;
        Ok(&self.out.pairs)
    }

    /// The smallest true pair distance over the link sets whose link is in `links`
    /// (`d_max` when none of them has geometry or all are far).
    pub fn min_link_distance(
        &mut self,
        object_world: &Pose,
        link_poses_world: &[Pose],
        links: &[usize],
    ) -> Result<f32> {
        let d_max = self.scene.params.d_max;
        let scene = self.scene.clone();
        let pairs = self.pairs(object_world, link_poses_world)?;
        Ok(scene
            .sets
            .iter()
            .zip(pairs)
            .filter(|(set, _)| set.kind == SetKind::Link && links.contains(&set.link))
            .map(|(_, p)| p.distance)
            .fold(d_max, f32::min))
    }
}
