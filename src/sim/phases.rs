//! The tracker's figures over the phases of a physics scenario (issue 13's targets), from one
//! tracked run and its truth's events ([`super::physics::Events`]):
//!
//! - at lift-off (the first step the table no longer carries the object) and over the carry
//!   (from lift-off until the carry ends: the end of the run in `acquire`, the start of the
//!   lowering in `pick-place-physics`, the drop in `drop`), the ADD-S of the tracker and of
//!   both baselines;
//! - `pick-place-physics`: after the release, the ADD-S against the object where it was put;
//! - `slip`: the ADD-S once the slide has settled;
//! - `hold`: the mean ADD-S over the push (from its start until it has faded out, see
//!   [`super::physics::hold`]);
//! - `drop`: flags raised before the object left the hand (the detection latency after it is
//!   in [`super::metrics::AnomalySummary`]).

use serde::Serialize;

use super::metrics::StepError;
use super::physics::PhysicsFacts;
use super::step::TrackedStep;

/// ADD-S of the tracker and both baselines, mm: the names of [`super::figures::RunFigures`]
/// (`tracker`, `baseline_static`, `baseline_palm`), serialized under the physics report's keys
/// (`tracker_mm`, `static_mm`, `palm_mm`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Triple {
    /// The tracker.
    #[serde(rename = "tracker_mm")]
    pub tracker: f32,
    /// "No filter": the guess held in the world.
    #[serde(rename = "static_mm")]
    pub baseline_static: f32,
    /// "Attached to the palm" from the closure of the grasp.
    #[serde(rename = "palm_mm")]
    pub baseline_palm: f32,
    /// The camera alone (`simulate --vision-rate-hz`; [`super::vision`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vision_mm: Option<f32>,
}

/// The tracker's figures of one physics run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PhaseFigures {
    /// ADD-S at lift-off.
    pub lift_off: Option<Triple>,
    /// Mean ADD-S over the carry.
    pub carry: Option<Triple>,
    /// pick-place-physics: mean ADD-S after the release (the object at rest where it was put).
    pub after_release: Option<Triple>,
    /// pick-place-physics: largest tracker ADD-S after the release, mm.
    pub after_release_max_mm: Option<f32>,
    /// slip: mean ADD-S from the step the slide settled on.
    pub after_slide: Option<Triple>,
    /// drop: steps flagged implausible before the object left the hand.
    pub flags_before_removal: Option<usize>,
    /// hold: mean ADD-S over the push (the object turning and sliding in the grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<Triple>,
}

fn triple(step: &TrackedStep) -> Triple {
    Triple {
        tracker: step.error.add_s_mm,
        baseline_static: step.baseline_static.add_s_mm,
        baseline_palm: step.baseline_palm.add_s_mm,
        vision_mm: None,
    }
}

fn mean(steps: &[TrackedStep]) -> Option<Triple> {
    if steps.is_empty() {
        return None;
    }
    let n = steps.len() as f32;
    let sum = |f: &dyn Fn(&TrackedStep) -> &StepError| {
        steps.iter().map(|s| f(s).add_s_mm).sum::<f32>() / n
    };
    Some(Triple {
        tracker: sum(&|s| &s.error),
        baseline_static: sum(&|s| &s.baseline_static),
        baseline_palm: sum(&|s| &s.baseline_palm),
        vision_mm: None,
    })
}

/// The figures of one tracked run (`steps`, one per truth step) against its truth's facts
/// (`removal_step`: the first step without the object).
pub fn phase_figures(
    removal_step: Option<usize>,
    facts: &PhysicsFacts,
    steps: &[TrackedStep],
) -> PhaseFigures {
    let e = &facts.events;
    let end = e.carry_end.min(steps.len());
    let after = |k: Option<usize>| k.map(|k| &steps[k.min(steps.len())..]);
    PhaseFigures {
        lift_off: e.lift_off.map(|k| triple(&steps[k])),
        carry: e.lift_off.and_then(|k| mean(&steps[k.min(end)..end])),
        after_release: after(e.release).and_then(mean),
        after_release_max_mm: after(e.release)
            .filter(|s| !s.is_empty())
            .map(|s| s.iter().map(|s| s.error.add_s_mm).fold(0.0, f32::max)),
        after_slide: after(e.slide_settled).and_then(mean),
        hold: facts.hold.and_then(|h| {
            let (a, b) = h.steps;
            mean(&steps[a.min(steps.len())..b.min(steps.len())])
        }),
        flags_before_removal: removal_step.map(|r| {
            steps[..r.min(steps.len())]
                .iter()
                .filter(|s| !s.plausible && s.acquired)
                .count()
        }),
    }
}
