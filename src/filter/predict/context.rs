//! What a predictor sees of one step ([`PredictContext`]) and the contacts it reads from it:
//! each set's contact point in the previous weighing's pairs, carried by its link, and the
//! unilateral test (the folder's docs, [`super`]).
//!
//! The floor of the prediction: [`super::groups`], [`super::predictor`] and the predictors
//! build on it; it depends on none of them.

use glam::Vec3;

use crate::distance::DistanceField;
use crate::filter::grasp::{contact_information, ContactMotion};
use crate::pose::Pose;
use crate::weigh::{PairDistance, SampleSet, SetKind};
use crate::{Error, Result};

/// A link contact is separating when its displacement's component along the outward normal
/// exceeds this fraction of its length (about 6° out of the tangent plane).
pub const SEPARATION_SLOPE: f32 = 0.1;

/// Everything a predictor may use for one step.
#[derive(Clone, Copy, Debug)]
pub struct PredictContext<'a> {
    /// The scene's sample sets (links first, then sensors).
    pub sets: &'a [SampleSet],
    /// The object's distance field (surface normals for the separation test).
    pub field: &'a DistanceField,
    /// Drop separating link contacts (module docs).
    pub unilateral: bool,
    /// Give each contact the object's surface normal, so that the solver may let it slide
    /// ([`GraspSolver::tangential_weight`] < 1).
    ///
    /// [`GraspSolver::tangential_weight`]: crate::filter::GraspSolver::tangential_weight
    pub sliding: bool,
    /// Link poses in the world at the previous step, `T_WL(t−1)`.
    pub link_poses_before: &'a [Pose],
    /// Link poses in the world now, `T_WL(t)`.
    pub link_poses_now: &'a [Pose],
    /// The previous weighing's pairs, in rows of `sets` pair distances; empty when unknown
    /// (then no particle has contacts).
    pub pairs: &'a [PairDistance],
    /// The row of `pairs` of each particle (a resampled cloud carries its ancestors' rows);
    /// empty: particle `i` has row `i`.
    pub rows: &'a [u32],
    /// Active flag per sensor set (in set order), this step's reading: a sensor active now is
    /// a contact that moved with its link.
    pub active_sensors: &'a [bool],
    /// δ_contact, metres.
    pub contact_distance: f32,
    /// The point twists are applied about, object frame (the volume centroid).
    pub centroid_object: Vec3,
    /// Per set, the position σ of its points this step (metres; empty: none), which sets how
    /// much its contacts count ([`contact_information`]).
    pub set_sigmas: &'a [f32],
    /// Previous measurement time, seconds.
    pub t_before: f64,
    /// This measurement time, seconds.
    pub t_now: f64,
    /// Particles from this index on are solved on their own, never sharing a solve with
    /// others ([`GraspMatrixPredictor`](super::GraspMatrixPredictor)): the tracker's kept
    /// estimate (the reported pose).
    /// `usize::MAX`: every particle may share.
    pub solo_from: usize,
}

impl PredictContext<'_> {
    /// Checks the sizes, the rows and every contact sample index, so that predictors can
    /// index freely.
    pub fn check(&self, particles: usize) -> Result<()> {
        let s = self.sets.len();
        if !self.pairs.is_empty() {
            let weighed = self.pairs.len() / s.max(1);
            if self.pairs.len() % s.max(1) != 0 {
                return Err(Error::invalid(
                    "pairs",
                    format!("{} pairs are not rows of {s} sets", self.pairs.len()),
                ));
            }
            if self.rows.is_empty() && weighed != particles {
                return Err(Error::invalid(
                    "pairs",
                    format!("{weighed} rows of pairs for {particles} particles x {s} sets"),
                ));
            }
            if !self.rows.is_empty() && self.rows.len() != particles {
                return Err(Error::invalid(
                    "rows",
                    format!("{} rows for {particles} particles", self.rows.len()),
                ));
            }
            if let Some(k) = self.rows.iter().position(|&r| r as usize >= weighed) {
                return Err(Error::invalid(
                    format!("rows[{k}]"),
                    format!("row {} beyond the {weighed} rows of pairs", self.rows[k]),
                ));
            }
        }
        if self.link_poses_before.len() != self.link_poses_now.len() {
            return Err(Error::invalid(
                "link_poses_world",
                "previous and current steps have different link counts",
            ));
        }
        let sensors = self
            .sets
            .iter()
            .filter(|x| x.kind == SetKind::Sensor)
            .count();
        if self.active_sensors.len() != sensors {
            return Err(Error::invalid(
                "active_sensors",
                format!("{} flags for {sensors} sensors", self.active_sensors.len()),
            ));
        }
        for set in self.sets {
            if set.link >= self.link_poses_now.len() {
                return Err(Error::invalid(
                    format!("set '{}'", set.name),
                    format!("link {} out of range", set.link),
                ));
            }
        }
        for (r, row) in self.pairs.chunks(s.max(1)).enumerate() {
            for (j, (p, set)) in row.iter().zip(self.sets).enumerate() {
                if p.sample_index != PairDistance::NO_SAMPLE
                    && p.sample_index as usize >= set.points.len()
                {
                    return Err(Error::invalid(
                        format!("pairs[{}]", r * s + j),
                        format!(
                            "sample index {} beyond the {} points of '{}'",
                            p.sample_index,
                            set.points.len(),
                            set.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The pair of particle `i` and set `j` (`pairs` must not be empty).
    #[inline]
    pub fn pair(&self, i: usize, j: usize) -> PairDistance {
        let row = self.rows.get(i).map_or(i, |&r| r as usize);
        self.pairs[row * self.sets.len() + j]
    }

    /// For each set in order: whether it can be a contact this step (link sets always; a
    /// sensor set while its sensor is active).
    pub(crate) fn set_activity(&self) -> impl Iterator<Item = bool> + '_ {
        let mut sensor = 0usize;
        self.sets.iter().map(move |set| match set.kind {
            SetKind::Link => true,
            SetKind::Sensor => {
                sensor += 1;
                self.active_sensors[sensor - 1]
            }
        })
    }

    /// The contact of set `j` in `pair`: `Some(sample index)` (`NO_SAMPLE`: an active
    /// sensor's patch centre) or `None` (see the module docs).
    #[inline]
    pub(crate) fn contact_point_index(
        &self,
        j: usize,
        pair: PairDistance,
        active: bool,
    ) -> Option<u32> {
        contact_index(
            self.sets[j].kind == SetKind::Link,
            pair,
            self.contact_distance,
            active,
        )
    }

    /// The contacts of particle `i`, whose pose (the weighed one) is `pose`, appended to `out`.
    pub fn contacts_of(&self, i: usize, pose: &Pose, out: &mut Vec<ContactMotion>) {
        if self.pairs.is_empty() {
            return;
        }
        for (j, (set, active)) in self.sets.iter().zip(self.set_activity()).enumerate() {
            let pair = self.pair(i, j);
            let point_link = self.contact_point_index(j, pair, active).map(|k| match k {
                PairDistance::NO_SAMPLE => set.centre,
                k => set.points[k as usize],
            });
            if let Some(p) = point_link {
                let before = self.link_poses_before[set.link].transform_point(p);
                let after = self.link_poses_now[set.link].transform_point(p);
                let mut contact = ContactMotion::sticking(before, after);
                if let Some(&sigma) = self.set_sigmas.get(j) {
                    contact.information = contact_information(sigma);
                }
                if self.unilateral || self.sliding {
                    let normal = self.surface_normal(pose, before, pair.distance);
                    let separating = set.kind == SetKind::Link
                        && self.unilateral
                        && normal.is_some_and(|n| is_separating(&contact, n));
                    if separating {
                        continue;
                    }
                    if self.sliding {
                        contact.normal_world = normal.unwrap_or(Vec3::ZERO);
                    }
                }
                out.push(contact);
            }
        }
    }

    /// The object's outward pseudo-normal (world frame) at the surface feature closest to
    /// `point_world`, for the object at `pose`; `distance` (the pair's) bounds the search.
    fn surface_normal(&self, pose: &Pose, point_world: Vec3, distance: f32) -> Option<Vec3> {
        let point_object = pose.inverse().transform_point(point_world);
        // The closest feature lies within |d| (+ slack); a far or unknown distance (an active
        // sensor without a sample) falls back to a search of a few millimetres.
        let reach = if distance.is_finite() {
            distance.abs().min(0.01)
        } else {
            0.0
        };
        let radius = reach + self.contact_distance.max(1e-4) + 1e-3;
        let (_, triangle) = self.field.closest(point_object, radius)?;
        let record = self.field.triangles.get(triangle as usize)?;
        let (_, feature) = record.closest_point(point_object);
        Some(pose.transform_vector(record.feature_normal(feature)))
    }
}

/// Whether a link contact moves out along the surface normal `normal_world` (module docs).
fn is_separating(contact: &ContactMotion, normal_world: Vec3) -> bool {
    let motion = contact.point_after_world - contact.point_before_world;
    let length = motion.length();
    length > 0.0 && motion.dot(normal_world) > SEPARATION_SLOPE * length
}

/// A set's contact in a pair: `Some(sample index)` (`NO_SAMPLE`: a sensor's patch centre)
/// or `None`; shared by the contact lists and [`PredictContext::contacts_of`].
fn contact_index(
    is_link: bool,
    pair: PairDistance,
    contact_distance: f32,
    sensor_active: bool,
) -> Option<u32> {
    let has_sample = pair.sample_index != PairDistance::NO_SAMPLE;
    if is_link {
        // NaN distances fail the comparison: no contact.
        (has_sample && pair.distance < contact_distance).then_some(pair.sample_index)
    } else {
        sensor_active.then_some(pair.sample_index)
    }
}
