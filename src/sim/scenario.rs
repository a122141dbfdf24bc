//! The simulated experiments of paper IV.A in words: which [`Scenario`], which tactile
//! sensors ([`TactileMode`]), the object's placement ([`PlacementOverride`]) and motion
//! ([`MotionSpec`]), the faults of the measurement stream ([`MeasurementFaults`]).
//!
//! The configuration that gathers them with the numbers of a run is
//! [`super::config::SimConfig`], one floor up: the grasp and the physics plan read these
//! words, the configuration reads the physics plan's timeline.

use serde::Serialize;

/// Which experiment to simulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// The paper's simulation (Fig. 10, 11): the object lies against the palm, every digit
    /// closes on it, then it tilts slowly within the grasp (and slides or lifts, by flag) while
    /// the fingers follow.
    PowerGrasp,
    /// The object is held away from the palm, pinched between the fingertips (Fig. 14).
    PrecisionGrasp,
    /// The paper's video: approach, close, lift and carry by arm motion, release.
    PickPlace,
    /// A power grasp whose object is taken out of the hand at a known time; the fingers keep
    /// closing on nothing, which the tracker must flag.
    GraspFailure,
    /// Physics truth ([`crate::sim::physics`]): the object stands on the table where vision
    /// got it wrong (`--vision-error-mm`, `--vision-error-deg`); the open hand approaches the
    /// guess, closes with a grasp planned for it, the object tilts and slides until the
    /// grasp settles, and the arm lifts it 10 cm.
    Acquire,
    /// Physics truth: acquire, carry 20 cm, lower onto the table, open, retreat; the object
    /// stays where it was put.
    PickPlacePhysics,
    /// Physics truth: acquire and carry; mid-carry the grip force drops until the object
    /// slides down in the hand, then the grip holds it again.
    Slip,
    /// Physics truth: acquire and carry; mid-carry the fingers open, the object falls out of
    /// the hand, and the fingers close again on nothing, which the tracker must flag.
    Drop,
    /// Physics truth: acquire (lifted, the grasp settled); then an external push, a torque
    /// about the palm normal and a force along the object's long axis scaled with its weight
    /// and size ([`crate::sim::physics::hold`]), turns and slides the object in the grasp
    /// while the compliant fingers follow; the grasp holds it where it ends up.
    Hold,
}

impl Scenario {
    /// The name used on the command line and in JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Scenario::PowerGrasp => "power-grasp",
            Scenario::PrecisionGrasp => "precision-grasp",
            Scenario::PickPlace => "pick-place",
            Scenario::GraspFailure => "grasp-failure",
            Scenario::Acquire => "acquire",
            Scenario::PickPlacePhysics => "pick-place-physics",
            Scenario::Slip => "slip",
            Scenario::Drop => "drop",
            Scenario::Hold => "hold",
        }
    }

    /// Whether the truth of this scenario is simulated by physics ([`crate::sim::physics`]),
    /// one truth per run (each run's vision error points its own way), rather than scripted.
    pub fn is_physics(&self) -> bool {
        matches!(
            self,
            Scenario::Acquire
                | Scenario::PickPlacePhysics
                | Scenario::Slip
                | Scenario::Drop
                | Scenario::Hold
        )
    }

    /// Whether the object is held in the hand for the whole run (the nominal scenarios, in
    /// which any anomaly flag is a false alarm).
    pub fn always_held(&self) -> bool {
        matches!(self, Scenario::PowerGrasp | Scenario::PrecisionGrasp)
    }
}

/// Where the simulated hand senses touch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum TactileMode {
    /// A tactile skin on every phalanx: one sensor per digit link, its patch all of the link's
    /// surface samples, named `skin:<link>` (like the phalanx sensors of the DLR hands). A
    /// phalanx that touches the object reports it wherever the contact is.
    Skin,
    /// The hand's own sensors (by default its fingertip pads): a contact outside a pad is
    /// not reported, so a grasp touching with the sides of the fingers tells the tracker
    /// only where the object is not.
    Hand,
}

/// Overrides of the automatic object placement (see [`crate::sim::grasp`]); every field is
/// optional and in the palm frame the placement computes (metres, degrees).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PlacementOverride {
    /// Extra offset of the object centre along the palm normal, metres (positive: away from
    /// the palm).
    pub normal_offset_m: f32,
    /// Extra offset along the finger direction, metres (positive: towards the fingertips).
    pub finger_offset_m: f32,
    /// Extra offset along the palm width (normal × finger direction), metres.
    pub width_offset_m: f32,
    /// Extra rotation of the object about the palm normal, degrees.
    pub yaw_deg: f32,
    /// A full object pose in the palm frame that replaces the automatic placement.
    pub object_in_palm: Option<crate::Pose>,
}

/// The within-grasp object motion (paper IV.A: "an object motion is given"), relative to the
/// palm: a tilt about the palm normal and a slide along the finger direction and the normal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MotionSpec {
    /// Peak tilt about the palm normal, degrees.
    pub tilt_deg: f32,
    /// Peak slide along the finger direction, millimetres.
    pub slide_mm: f32,
    /// Peak lift away from the palm (along its normal), millimetres.
    pub lift_mm: f32,
    /// Period of the motion, seconds (the tilt's full sine; the slide peaks at half of it).
    /// Default 30.
    pub period_s: f32,
}

impl Default for MotionSpec {
    /// A 10° tilt and a 5 mm slide: enough motion that holding the initial guess is 3.3 mm
    /// off (ADD-S) on the bundled power grasp, so that a run shows whether tracking helps.
    /// (Until 2026-12 the default was the paper's gentle ±1° tilt, under which the guess held
    /// still was only 0.3 mm off: `--tilt-deg 1 --slide-mm 0`.)
    fn default() -> Self {
        Self {
            tilt_deg: 10.0,
            slide_mm: 5.0,
            lift_mm: 0.0,
            period_s: 30.0,
        }
    }
}

/// What a real hand's measurement stream does wrong besides joint bias and noise (beyond the
/// paper, for `inhand evaluate`'s `tactile-faults` and `dropouts` conditions). All zero by
/// default: every measurement arrives, on time, with the true tactile readings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MeasurementFaults {
    /// Probability that a tactile sensor's reading is flipped (contact reported as none, or
    /// none as contact), drawn per sensor and step.
    pub tactile_flip_probability: f32,
    /// Fraction of the measurements that never arrive (dropped at random; the first one
    /// always arrives).
    pub dropout_fraction: f32,
    /// Timing jitter of the measurements that arrive, as a fraction of the nominal period:
    /// measurement k is taken at `(k + u) / rate` with `u ~ U(−jitter, jitter)` (k > 0), and
    /// the truth is simulated at those times.
    pub timing_jitter: f32,
}
