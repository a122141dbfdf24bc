//! The true motion of a simulated run: palm (arm) pose, object pose and what the fingers do,
//! as functions of time.
//!
//! Within-grasp motion (paper IV.A, Fig. 11), relative to the palm and about the object
//! centroid, with period `T` ([`MotionSpec::period_s`], 30 s by default, whatever the run's
//! length, so a shorter run sees the same speeds, only less of the motion):
//! tilt about the palm normal `θ(t) = tilt · sin(2πt/T)`, slide along the finger direction
//! `s(t) = slide · (1 − cos(2πt/T))/2`, lift away from the palm `h(t) = lift · sin(πt/T)`:
//! smooth, slow and zero at t = 0. Default: a ±10° tilt and a 5 mm slide over 30 s, no lift
//! (until 2026-12 a ±1° tilt only). The
//! bundled hand's power grasp follows it with every wrapped phalanx on the bottle's surface
//! (touch error 0.2 mm, links at most 0.17 mm inside the bottle), but not with fixed
//! contacts: its contact points slip up to 8.9 mm over the bottle (`max_contact_slip_mm`,
//! [`super::measure::ContactSlipMeter`]; see [`super::ik::follow_object`]), which no grasp
//! model that moves the object with its contacts can follow. A wrap cannot do better: a
//! proximal phalanx has two joints for its contact's three conditions; holding one fingertip
//! contact per digit instead (measured, 2026-12-18), the thumb still cannot follow the ±10°
//! tilt (7.3 mm with the tilt alone, its middle phalanx against the bottle). Fixed contacts
//! come only at small motions (a precision pinch under a 4° tilt and a 3 mm slide: < 1 mm), so
//! the in-hand motion with sticking contacts is judged on the physics `hold` scenario.
//! Larger motions are flags away
//! (`--tilt-deg`, `--slide-mm`, `--lift-mm`); the fingers then keep touching but the contacts
//! slip further, and the summary prints the slip, the touch error and the penetration they
//! cost.
//!
//! Pick-place phases (fractions of `T`): approach 0-15 % (the palm comes 8 cm along its
//! normal towards the resting object, fingers open), close 15-30 % (fingers go from open to
//! the grasp), carry 30-75 % (the arm lifts 10 cm and moves 15 cm sideways while the object
//! tilts in the grasp), release 75-90 % (fingers open, the object stays), retreat 90-100 %.

use glam::{Quat, Vec3};

use super::config::SimConfig;
use super::grasp::Grasp;
use super::scenario::{MotionSpec, Scenario};
use crate::pose::Pose;

/// What the fingers do at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FingerMode {
    /// Follow the contact points on the moving object by IK.
    FollowContacts,
    /// Interpolate from the open configuration (0) to the grasp (1).
    Blend(f32),
    /// Keep closing every closing joint towards its limit, for this many seconds so far
    /// (the object is gone: grasp failure).
    CloseOnNothing(f32),
}

/// The true state at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueState {
    /// Palm pose in the world.
    pub palm_world: Pose,
    /// Object pose in the world.
    pub object_world: Pose,
    /// What the fingers do.
    pub fingers: FingerMode,
    /// Whether the object is in the hand (errors are evaluated; anomaly flags are false alarms).
    pub held: bool,
}

/// The true motion of one scenario.
#[derive(Clone, Debug)]
pub struct Script {
    scenario: Scenario,
    seconds: f32,
    motion: MotionSpec,
    removal_time: f32,
    grasp_palm_world: Pose,
    object_in_palm: Pose,
    centroid_palm: Vec3,
    normal: Vec3,
    finger_dir: Vec3,
    width_dir: Vec3,
}

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn phase(t: f32, start: f32, end: f32) -> f32 {
    smoothstep((t - start) / (end - start))
}

impl Script {
    /// The script of `config.scenario` for a grasp (the palm at the world origin when it grasps).
    pub fn new(config: &SimConfig, grasp: &Grasp, object_centroid: Vec3) -> Self {
        Self {
            scenario: config.scenario,
            seconds: config.seconds,
            motion: config.motion,
            removal_time: config.removal_fraction * config.seconds,
            grasp_palm_world: Pose::IDENTITY,
            object_in_palm: grasp.object_in_palm,
            centroid_palm: grasp.object_in_palm.transform_point(object_centroid),
            normal: grasp.layout.normal,
            finger_dir: grasp.layout.finger_dir,
            width_dir: grasp.layout.width_dir,
        }
    }

    /// The time the object leaves the hand (grasp-failure), seconds.
    pub fn removal_time(&self) -> Option<f32> {
        (self.scenario == Scenario::GraspFailure).then_some(self.removal_time)
    }

    /// The within-grasp displacement at time `t` of the run part that lasts `duration`, as a
    /// pose in the palm frame applied to the grasped object pose.
    fn in_grasp(&self, t: f32, duration: f32) -> Pose {
        let u = t / duration;
        let two_pi = 2.0 * std::f32::consts::PI;
        let tilt = self.motion.tilt_deg.to_radians() * (two_pi * u).sin();
        let slide = 1e-3 * self.motion.slide_mm * 0.5 * (1.0 - (two_pi * u).cos());
        let lift = 1e-3 * self.motion.lift_mm * (std::f32::consts::PI * u).sin();
        let c = self.centroid_palm;
        let rotation = Quat::from_axis_angle(self.normal, tilt);
        let shift = slide * self.finger_dir + lift * self.normal;
        // Rotate about the centroid, then shift: p' = R(p − c) + c + shift.
        Pose::new(rotation, c + shift - rotation * c)
    }

    /// The true state at time `t` (seconds).
    pub fn state(&self, t: f32) -> TrueState {
        let held_pose = |palm: Pose, motion: Pose| palm * motion * self.object_in_palm;
        match self.scenario {
            // The physics scenarios are simulated, not scripted ([`crate::sim::physics`]); a
            // script of one holds the grasp like the power grasp.
            Scenario::PowerGrasp
            | Scenario::PrecisionGrasp
            | Scenario::Acquire
            | Scenario::PickPlacePhysics
            | Scenario::Slip
            | Scenario::Drop
            | Scenario::Hold => TrueState {
                palm_world: self.grasp_palm_world,
                object_world: held_pose(
                    self.grasp_palm_world,
                    self.in_grasp(t, self.motion.period_s),
                ),
                fingers: FingerMode::FollowContacts,
                held: true,
            },
            Scenario::GraspFailure => {
                if t < self.removal_time {
                    TrueState {
                        palm_world: self.grasp_palm_world,
                        object_world: held_pose(
                            self.grasp_palm_world,
                            self.in_grasp(t, self.motion.period_s),
                        ),
                        fingers: FingerMode::FollowContacts,
                        held: true,
                    }
                } else {
                    // Taken out: 30 cm away along the palm normal.
                    let away = Pose::from_translation(0.3 * self.normal);
                    TrueState {
                        palm_world: self.grasp_palm_world,
                        object_world: away * held_pose(self.grasp_palm_world, Pose::IDENTITY),
                        fingers: FingerMode::CloseOnNothing(t - self.removal_time),
                        held: false,
                    }
                }
            }
            Scenario::PickPlace => self.pick_place(t),
        }
    }

    fn pick_place(&self, t: f32) -> TrueState {
        let total = self.seconds;
        let (approach_end, close_end, carry_end, release_end) =
            (0.15 * total, 0.30 * total, 0.75 * total, 0.90 * total);
        let resting = self.grasp_palm_world * self.object_in_palm;
        let approach = |s: f32| Pose::from_translation(-0.08 * (1.0 - s) * self.normal);
        let lift = Vec3::Z * 0.10;
        let side = self.width_dir * 0.15;
        let carry_palm = |s: f32| {
            let up = phase(s, 0.0, 0.4);
            let across = phase(s, 0.3, 1.0);
            Pose::from_translation(up * lift + across * side) * self.grasp_palm_world
        };
        let carried = |s: f32| {
            carry_palm(s)
                * self.in_grasp(s * (carry_end - close_end), carry_end - close_end)
                * self.object_in_palm
        };
        if t < approach_end {
            let s = phase(t, 0.0, approach_end);
            TrueState {
                palm_world: self.grasp_palm_world * approach(s),
                object_world: resting,
                fingers: FingerMode::Blend(0.0),
                held: false,
            }
        } else if t < close_end {
            TrueState {
                palm_world: self.grasp_palm_world,
                object_world: resting,
                fingers: FingerMode::Blend(phase(t, approach_end, close_end)),
                held: true,
            }
        } else if t < carry_end {
            let s = (t - close_end) / (carry_end - close_end);
            TrueState {
                palm_world: carry_palm(s),
                object_world: carried(s),
                fingers: FingerMode::FollowContacts,
                held: true,
            }
        } else {
            let placed = carried(1.0);
            let palm_end = carry_palm(1.0);
            if t < release_end {
                TrueState {
                    palm_world: palm_end,
                    object_world: placed,
                    fingers: FingerMode::Blend(1.0 - phase(t, carry_end, release_end)),
                    held: false,
                }
            } else {
                let s = phase(t, release_end, total);
                TrueState {
                    palm_world: palm_end * approach(1.0 - s),
                    object_world: placed,
                    fingers: FingerMode::Blend(0.0),
                    held: false,
                }
            }
        }
    }
}
