//! slip's grip controller: how the torque cap of the closing joints weakens until the object
//! slides in the hand, and closes again once it has slid (see [`SlipControl`]).

use glam::Vec3;

use super::config::Phases;

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// slip's grip controller: from the event on, the closing joints' torque cap ramps from the
/// grip torque down to zero over `slip_ramp_s`; once the object has moved [`SLIP_ONSET_M`]
/// in the hand (the slide has begun) the cap holds, and once it has slid `slip_distance_m`
/// the cap returns to the grip torque over [`REGRIP_S`], so the grip holds it there.
#[derive(Clone, Debug)]
pub struct SlipControl {
    start: f32,
    ramp_s: f32,
    distance_m: f32,
    grip_torque: f32,
    stage: SlipStage,
    held_cap: f32,
    regrip_from: f32,
    /// The object position in the palm frame when the grip started to weaken.
    origin: Option<Vec3>,
    /// How far the object has slid in the palm frame, metres.
    pub slid_m: f32,
    /// When the object started to slide, seconds.
    pub slide_start: Option<f32>,
    /// When the grip closed again, seconds.
    pub regrip_start: Option<f32>,
}

/// How far the object must have moved in the palm frame since the grip began to weaken to
/// count as sliding, metres.
pub const SLIP_ONSET_M: f32 = 0.0005;
/// How long the grip takes to close again after the slide, seconds.
pub const REGRIP_S: f32 = 0.15;

#[derive(Clone, Copy, Debug, PartialEq)]
enum SlipStage {
    Waiting,
    Ramping,
    Sliding,
    Regripping,
}

impl SlipControl {
    /// A controller whose weakening starts at `start` seconds.
    pub fn new(start: f32, phases: &Phases, grip_torque: f32) -> Self {
        Self {
            start,
            ramp_s: phases.slip_ramp_s,
            distance_m: phases.slip_distance_m,
            grip_torque,
            stage: SlipStage::Waiting,
            held_cap: f32::INFINITY,
            regrip_from: 0.0,
            origin: None,
            slid_m: 0.0,
            slide_start: None,
            regrip_start: None,
        }
    }

    /// The closing joints' torque cap at `t` given the object position in the palm frame.
    pub fn cap(&mut self, t: f32, object_in_palm: Vec3) -> f32 {
        if t < self.start {
            return self.grip_torque;
        }
        let origin = *self.origin.get_or_insert(object_in_palm);
        self.slid_m = self.slid_m.max((object_in_palm - origin).length());
        match self.stage {
            SlipStage::Waiting => {
                self.stage = SlipStage::Ramping;
                self.grip_torque
            }
            SlipStage::Ramping => {
                let cap = self.grip_torque * (1.0 - (t - self.start) / self.ramp_s).max(0.0);
                if self.slid_m > SLIP_ONSET_M {
                    self.stage = SlipStage::Sliding;
                    self.held_cap = cap;
                    self.slide_start = Some(t);
                }
                cap
            }
            SlipStage::Sliding => {
                if self.slid_m >= self.distance_m {
                    self.stage = SlipStage::Regripping;
                    self.regrip_start = Some(t);
                    self.regrip_from = self.held_cap;
                }
                self.held_cap
            }
            SlipStage::Regripping => {
                let s = (t - self.regrip_start.unwrap_or(t)) / REGRIP_S;
                if s >= 1.0 {
                    self.grip_torque
                } else {
                    self.regrip_from + smoothstep(s) * (self.grip_torque - self.regrip_from)
                }
            }
        }
    }
}
