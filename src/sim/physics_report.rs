//! The physics part of `inhand simulate`'s report: each run's truth facts
//! ([`super::physics::PhysicsFacts`]) and tracker phase figures ([`super::phases`]), their
//! aggregates over the runs, and the lines of the readable summary.

use serde::Serialize;

use super::phases::{PhaseFigures, Triple};
use super::physics::PhysicsFacts;
use super::run::{RunResult, SimSetup};

/// One run's physics figures.
#[derive(Clone, Debug, Serialize)]
pub struct PhysicsRunFigures {
    /// Run index.
    pub run: usize,
    /// What its truth did.
    pub truth: PhysicsFacts,
    /// How the tracker did over its phases.
    pub tracker: PhaseFigures,
}

/// Aggregates over the runs (means unless named otherwise) and the per-run figures.
#[derive(Clone, Debug, Serialize)]
pub struct PhysicsReport {
    /// Object mass, kg.
    pub object_mass_kg: f32,
    /// Convex parts of the object's collider.
    pub object_parts: usize,
    /// Smallest tilt relative to the palm between first contact and lift-off over the runs,
    /// degrees (issue 13: at least 5 in every run).
    pub min_acquisition_tilt_deg: Option<f32>,
    /// Mean of that tilt, degrees.
    pub acquisition_tilt_deg: Option<f32>,
    /// Smallest translation relative to the palm over the same span, mm (at least 5).
    pub min_acquisition_translation_mm: Option<f32>,
    /// Mean of that translation, mm.
    pub acquisition_translation_mm: Option<f32>,
    /// Largest speed of the object alone on the table at the end of the settle phase, mm/s.
    pub max_settled_speed_mm_s: f32,
    /// Largest speed of the object in the palm when the grasp has settled, mm/s.
    pub max_grasp_settled_speed_mm_s: f32,
    /// Deepest hand-object collider penetration, mm (see
    /// [`super::physics::PhysicsFacts::max_hand_penetration_mm`]).
    pub max_hand_penetration_mm: f32,
    /// Largest over the runs of the 99th percentile of the collider penetration, mm.
    pub p99_hand_penetration_mm: f32,
    /// Deepest object-table collider penetration, mm.
    pub max_table_penetration_mm: f32,
    /// Largest over the runs of the 99th percentile, over the steps in contact, of the
    /// deepest link surface sample inside the object mesh, mm (see
    /// [`super::physics::Fidelity::p99_mesh_penetration_mm`]; the target <= 0.5).
    pub max_p99_mesh_penetration_mm: f32,
    /// Deepest link surface sample inside the object mesh over the runs, mm (<= 1.5).
    pub max_mesh_penetration_mm: f32,
    /// Deepest object mesh vertex inside a link mesh over the runs, mm (<= 1.5).
    pub max_object_in_link_mm: f32,
    /// Largest over the runs of the fraction of firing pads whose patch is more than 1 mm
    /// from the object mesh.
    pub max_tactile_false_fire_fraction: f32,
    /// Largest over the runs of the fraction of pads touching the object mesh that do not
    /// fire.
    pub max_tactile_missed_touch_fraction: f32,
    /// RMS joint tracking error in free motion, degrees (mean over runs).
    pub free_joint_error_rms_deg: f32,
    /// Largest free-motion joint error, degrees.
    pub free_joint_error_max_deg: f32,
    /// Slowest physics run, simulated seconds per wall-clock second.
    pub min_real_time_factor: f32,
    /// Tracker and baselines at lift-off.
    pub lift_off: Option<Triple>,
    /// Over the carry.
    pub carry: Option<Triple>,
    /// After the release (pick-place-physics).
    pub after_release: Option<Triple>,
    /// Largest tracker ADD-S after the release over the runs, mm.
    pub after_release_max_mm: Option<f32>,
    /// After the slide settled (slip).
    pub after_slide: Option<Triple>,
    /// Mean slide in the hand, mm (slip).
    pub slid_mm: Option<f32>,
    /// hold: smallest turn of the object in the grasp over the runs, degrees (issue 22: at
    /// least 5 in every run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_hold_turn_deg: Option<f32>,
    /// hold: smallest slide in the grasp over the runs, mm (at least 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_hold_slide_mm: Option<f32>,
    /// hold: largest fraction of a push's physics steps without a link touching the object.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_hold_untouched_fraction: Option<f32>,
    /// hold: tracker and baselines over the push (mean over the runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<Triple>,
    /// Flags before the object left the hand, summed over the runs (drop).
    pub flags_before_removal: Option<usize>,
    /// Runs whose truth never lifted the object off the table.
    pub runs_without_lift_off: usize,
    /// Per run.
    pub per_run: Vec<PhysicsRunFigures>,
}

fn mean_of(values: impl IntoIterator<Item = f32>) -> Option<f32> {
    let v: Vec<f32> = values.into_iter().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
}

fn mean_triple<'a>(triples: impl IntoIterator<Item = &'a Triple>) -> Option<Triple> {
    let v: Vec<&Triple> = triples.into_iter().collect();
    Some(Triple {
        tracker: mean_of(v.iter().map(|t| t.tracker))?,
        baseline_static: mean_of(v.iter().map(|t| t.baseline_static))?,
        baseline_palm: mean_of(v.iter().map(|t| t.baseline_palm))?,
        vision_mm: v
            .iter()
            .map(|t| t.vision_mm)
            .collect::<Option<Vec<f32>>>()
            .and_then(mean_of),
    })
}

impl PhysicsReport {
    /// The report of a physics simulation's runs; `None` for a scripted one.
    pub fn new(setup: &SimSetup, results: &[RunResult]) -> Option<PhysicsReport> {
        let per_run: Vec<PhysicsRunFigures> = results
            .iter()
            .filter_map(|r| {
                Some(PhysicsRunFigures {
                    run: r.run,
                    truth: setup.truth_of(r.run).physics.as_deref()?.clone(),
                    tracker: r.figures.phases.clone()?,
                })
            })
            .collect();
        let first = per_run.first()?;
        let facts = || per_run.iter().map(|r| &r.truth);
        let tracker = || per_run.iter().map(|r| &r.tracker);
        let fmax = |f: &dyn Fn(&PhysicsFacts) -> f32| facts().map(f).fold(0.0, f32::max);
        Some(PhysicsReport {
            object_mass_kg: first.truth.object_mass_kg,
            object_parts: first.truth.object_parts,
            min_acquisition_tilt_deg: facts()
                .filter_map(|f| f.acquisition_tilt_deg)
                .reduce(f32::min),
            acquisition_tilt_deg: mean_of(facts().filter_map(|f| f.acquisition_tilt_deg)),
            min_acquisition_translation_mm: facts()
                .filter_map(|f| f.acquisition_translation_mm)
                .reduce(f32::min),
            acquisition_translation_mm: mean_of(
                facts().filter_map(|f| f.acquisition_translation_mm),
            ),
            max_settled_speed_mm_s: fmax(&|f| f.settled_speed_mm_s),
            max_grasp_settled_speed_mm_s: fmax(&|f| f.grasp_settled_speed_mm_s),
            max_hand_penetration_mm: fmax(&|f| f.max_hand_penetration_mm),
            p99_hand_penetration_mm: fmax(&|f| f.p99_hand_penetration_mm),
            max_table_penetration_mm: fmax(&|f| f.max_table_penetration_mm),
            max_p99_mesh_penetration_mm: fmax(&|f| f.fidelity.p99_mesh_penetration_mm),
            max_mesh_penetration_mm: fmax(&|f| f.fidelity.max_mesh_penetration_mm),
            max_object_in_link_mm: fmax(&|f| f.fidelity.max_object_in_link_mm),
            max_tactile_false_fire_fraction: fmax(&|f| f.fidelity.tactile_false_fire_fraction),
            max_tactile_missed_touch_fraction: fmax(&|f| f.fidelity.tactile_missed_touch_fraction),
            free_joint_error_rms_deg: mean_of(facts().map(|f| f.free_joint_error_rms_deg))
                .unwrap_or(0.0),
            free_joint_error_max_deg: fmax(&|f| f.free_joint_error_max_deg),
            min_real_time_factor: facts()
                .map(|f| f.real_time_factor)
                .fold(f32::INFINITY, f32::min),
            lift_off: mean_triple(tracker().filter_map(|t| t.lift_off.as_ref())),
            carry: mean_triple(tracker().filter_map(|t| t.carry.as_ref())),
            after_release: mean_triple(tracker().filter_map(|t| t.after_release.as_ref())),
            after_release_max_mm: tracker()
                .filter_map(|t| t.after_release_max_mm)
                .reduce(f32::max),
            after_slide: mean_triple(tracker().filter_map(|t| t.after_slide.as_ref())),
            slid_mm: mean_of(facts().filter_map(|f| f.slid_mm)),
            flags_before_removal: tracker()
                .filter_map(|t| t.flags_before_removal)
                .reduce(|a, b| a + b),
            min_hold_turn_deg: facts()
                .filter_map(|f| f.hold)
                .map(|h| h.hold_turn_deg)
                .reduce(f32::min),
            min_hold_slide_mm: facts()
                .filter_map(|f| f.hold)
                .map(|h| h.hold_slide_mm)
                .reduce(f32::min),
            max_hold_untouched_fraction: facts()
                .filter_map(|f| f.hold)
                .map(|h| h.hold_untouched_fraction)
                .reduce(f32::max),
            hold: mean_triple(tracker().filter_map(|t| t.hold.as_ref())),
            runs_without_lift_off: facts().filter(|f| f.lift_off_s.is_none()).count(),
            per_run,
        })
    }

    /// The summary's physics lines.
    pub fn summary(&self) -> String {
        let opt =
            |v: Option<f32>, unit: &str| v.map_or("n/a".to_string(), |v| format!("{v:.1} {unit}"));
        let triple = |t: &Option<Triple>| {
            t.map_or("n/a".to_string(), |t| {
                format!(
                    "{:.2} mm (no filter {:.2} mm, attached to the palm {:.2} mm)",
                    t.tracker, t.baseline_static, t.baseline_palm
                )
            })
        };
        let mut s = format!(
            "  physics truth: object {:.3} kg ({} convex part{}); alone on the table {:.2} mm/s; grasp settled {:.2} mm/s in the palm; \
             colliders' penetration hand {:.2} mm (99th percentile; max {:.2} mm), table {:.2} mm; free joints track {:.2}° RMS (max {:.2}°); {:.1}x real time (slowest run)\n",
            self.object_mass_kg,
            self.object_parts,
            if self.object_parts == 1 { "" } else { "s" },
            self.max_settled_speed_mm_s,
            self.max_grasp_settled_speed_mm_s,
            self.p99_hand_penetration_mm,
            self.max_hand_penetration_mm,
            self.max_table_penetration_mm,
            self.free_joint_error_rms_deg,
            self.free_joint_error_max_deg,
            self.min_real_time_factor,
        );
        s += &format!(
            "  on the tracker's meshes: link samples in the object {:.2} mm (99th percentile in contact; max {:.2} mm), object vertices in a link {:.2} mm; \
             pads firing more than 1 mm off the mesh {:.1}%, touching and silent {:.1}% (worst run)\n",
            self.max_p99_mesh_penetration_mm,
            self.max_mesh_penetration_mm,
            self.max_object_in_link_mm,
            self.max_tactile_false_fire_fraction * 100.0,
            self.max_tactile_missed_touch_fraction * 100.0,
        );
        s += &format!(
            "  acquisition, first contact to lift-off, relative to the palm: tilt {} (min {}), translation {} (min {}); {} run(s) never lifted off\n",
            opt(self.acquisition_tilt_deg, "°"),
            opt(self.min_acquisition_tilt_deg, "°"),
            opt(self.acquisition_translation_mm, "mm"),
            opt(self.min_acquisition_translation_mm, "mm"),
            self.runs_without_lift_off
        );
        s += &format!("  ADD-S at lift-off: tracker {}\n", triple(&self.lift_off));
        s += &format!("  ADD-S over the carry: tracker {}\n", triple(&self.carry));
        if self.after_release.is_some() {
            s += &format!(
                "  ADD-S after the release: tracker {}; largest {}\n",
                triple(&self.after_release),
                opt(self.after_release_max_mm, "mm")
            );
        }
        if self.slid_mm.is_some() {
            s += &format!(
                "  slide in the hand {}; ADD-S after it settled: tracker {}\n",
                opt(self.slid_mm, "mm"),
                triple(&self.after_slide)
            );
        }
        if let (Some(turn), Some(slide)) = (self.min_hold_turn_deg, self.min_hold_slide_mm) {
            s += &format!(
                "  hold: the push turned the object {turn:.1}° and slid it {slide:.1} mm in the grasp (least over the runs; untouched {:.1} % of the push at most); ADD-S over the push: tracker {}\n",
                100.0 * self.max_hold_untouched_fraction.unwrap_or(0.0),
                triple(&self.hold)
            );
        }
        if let Some(flags) = self.flags_before_removal {
            s += &format!("  drop: {flags} flagged step(s) before the object left the hand\n");
        }
        s
    }
}
