//! [`GivenMotionPredictor`]: a planner's expected object trajectory.

use super::context::PredictContext;
use super::predictor::Predictor;
use crate::pose::Pose;
use crate::{Error, Result};

/// A planner's expectation: the object follows a planned world trajectory, given as
/// waypoints `(t, T_WO)`; each step applies the planned motion `T(t_now) · T(t_before)⁻¹`
/// (world frame) to every particle. Between waypoints the plan is interpolated (position
/// linearly, rotation by slerp); outside them it is held at the first or last waypoint.
#[derive(Clone, Debug)]
pub struct GivenMotionPredictor {
    waypoints: Vec<(f64, Pose)>,
}

impl GivenMotionPredictor {
    /// From waypoints with strictly increasing, finite times and finite poses.
    pub fn new(waypoints: Vec<(f64, Pose)>) -> Result<Self> {
        if waypoints.is_empty() {
            return Err(Error::invalid("waypoints", "give at least one (t, pose)"));
        }
        for (k, (t, pose)) in waypoints.iter().enumerate() {
            if !t.is_finite() || !pose.is_finite() {
                return Err(Error::invalid(format!("waypoints[{k}]"), "not finite"));
            }
            if k > 0 && *t <= waypoints[k - 1].0 {
                return Err(Error::invalid(
                    format!("waypoints[{k}]"),
                    "times must increase strictly",
                ));
            }
        }
        Ok(Self { waypoints })
    }

    /// The planned object pose at `t`.
    pub fn planned_pose(&self, t: f64) -> Pose {
        let w = &self.waypoints;
        let k = w.partition_point(|(tk, _)| *tk <= t);
        if k == 0 {
            return w[0].1;
        }
        if k == w.len() {
            return w[k - 1].1;
        }
        let (t0, p0) = w[k - 1];
        let (t1, p1) = w[k];
        let s = ((t - t0) / (t1 - t0)) as f32;
        Pose::new(
            p0.rotation.slerp(p1.rotation, s),
            p0.translation.lerp(p1.translation, s),
        )
    }
}

impl Predictor for GivenMotionPredictor {
    fn name(&self) -> &str {
        "given-motion"
    }

    fn predict(
        &mut self,
        ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()> {
        contacts.clear();
        contacts.resize(particles.len(), 0);
        let motion = self.planned_pose(ctx.t_now) * self.planned_pose(ctx.t_before).inverse();
        for pose in particles.iter_mut() {
            *pose = motion * *pose;
        }
        Ok(())
    }
}
