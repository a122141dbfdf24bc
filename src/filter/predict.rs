//! Prediction (paper III.E): how each particle moves between two measurements.
//!
//! [`GraspMatrixPredictor`] (the default) moves every particle with its own contacts: its link
//! pairs closer than δ_contact at the previous weighing (the pair's closest link sample, in the
//! link frame) plus the active tactile sensors (the sensor's closest sample, or its patch
//! centre when the pair had none). Each contact point is carried by its link from the
//! previous link pose to the current one, `Δc = T_WL(t)·s − T_WL(t−1)·s`, which covers finger
//! motion and palm (arm) motion alike; [`GraspSolver`] turns the displacements into a motion
//! about the particle's object centre. A particle without contacts stays where it is in the
//! world: after a release the object stays put (paper IV.B).
//!
//! Contacts are unilateral (an addition to the paper, on by default: `unilateral`): a link
//! contact whose point moves away from the object along the surface normal (more than
//! [`SEPARATION_SLOPE`] of its displacement) is separating, not sticking, and is dropped.
//! Without this a palm that backs off after a release, or fingers that open, would drag the
//! object with them, since a sticking contact pulls as well as pushes. The normal is the
//! object's pseudo-normal at the closest surface feature. An active tactile sensor is kept
//! whatever its motion: it still touches the object now, so the object went with it.
//!
//! With [`GraspSolver::tangential_weight`] below 1, every contact (sensors too) also carries
//! that normal, and the solver weighs the contact's slide along the surface less than its push
//! along the normal, as long as it creeps slower than [`GraspSolver::slip_speed_m_per_s`]
//! (see [`super::grasp`]).
//!
//! [`StaticPredictor`] never moves anything; [`GivenMotionPredictor`] applies a planner's
//! expected object trajectory. Process noise is added by the tracker afterwards, to the
//! particles only: the kept estimate is predicted without noise.

use glam::Vec3;
use rayon::prelude::*;

use super::grasp::{contact_information, ContactMotion, GraspSolver};
use super::groups::{contact_index, ContactGroups};
use crate::distance::DistanceField;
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
    /// much its contacts count ([`super::grasp::contact_information`]).
    pub set_sigmas: &'a [f32],
    /// Previous measurement time, seconds.
    pub t_before: f64,
    /// This measurement time, seconds.
    pub t_now: f64,
    /// Particles from this index on are solved on their own, never sharing a solve with
    /// others ([`GraspMatrixPredictor`]): the tracker's kept estimate (the reported pose).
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

/// A prediction model: moves every particle (object pose in the world) from `t_before` to
/// `t_now`. Deterministic; the tracker adds the process noise.
pub trait Predictor: Send {
    /// A short name for logs, e.g. "grasp-matrix".
    fn name(&self) -> &str;

    /// Moves `particles` (particle `i` has pairs `ctx.pairs[i * sets ..]`); returns the number
    /// of contacts of each particle into `contacts` (resized), 0 where none were used.
    fn predict(
        &mut self,
        ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()>;
}

/// The paper's prediction: each particle moves with its contacts through the grasp matrix.
///
/// Particles with equal contact lists ([`super::groups`]) share one solve: the group's
/// representative (its lowest particle index) is solved as the paper says, with its own
/// surface normals and centre, and every particle of the group moves by the same world-frame
/// rigid motion, `T_WO ← M · T_WO`. The representative's result is exactly the per-particle
/// one; another member's differs from its own solve only through its surface normals (the
/// members' poses differ by the cloud's spread, ~1° in a converged cloud, and the normals
/// weigh only the sliding contacts' tangential part and decide the unilateral test) and the
/// second-order effect of the twist's centre (`|ω|²·|Δo|`, ~10⁻⁹ m per step): the
/// least-squares rigid motion of shared contact points does not depend on where the object
/// is. A converged cloud of 10,000 particles has ~130 groups, so the prediction costs about
/// as much as for 130 particles.
#[derive(Clone, Debug, Default)]
pub struct GraspMatrixPredictor {
    /// The least-squares solver.
    pub solver: GraspSolver,
    /// Scratch: the groups of the last prediction.
    groups: ContactGroups,
    /// Scratch: each group's contact count and motion (`None`: no motion).
    motions: Vec<(u32, Option<Pose>)>,
}

impl GraspMatrixPredictor {
    /// With the given solver.
    pub fn new(solver: GraspSolver) -> Self {
        Self {
            solver,
            ..Self::default()
        }
    }
}

impl Predictor for GraspMatrixPredictor {
    fn name(&self) -> &str {
        "grasp-matrix"
    }

    fn predict(
        &mut self,
        ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()> {
        ctx.check(particles.len())?;
        contacts.clear();
        contacts.resize(particles.len(), 0);
        if ctx.pairs.is_empty() {
            // No pairs: no contacts, no motion.
            return Ok(());
        }
        let solver = self.solver;
        let slip_budget_m = solver.slip_speed_m_per_s * (ctx.t_now - ctx.t_before).max(0.0);
        self.groups.assign(ctx, particles.len());
        // Each group and each particle is independent and no randomness is used: the
        // parallel loops give the same bits as sequential ones.
        let poses: &[Pose] = particles;
        self.motions.clear();
        self.motions
            .par_extend(self.groups.representatives().par_iter().map_init(
                Vec::new,
                |buffer, &rep| {
                    let pose = &poses[rep as usize];
                    buffer.clear();
                    ctx.contacts_of(rep as usize, pose, buffer);
                    let count = buffer.len() as u32;
                    if buffer.is_empty() {
                        return (count, None);
                    }
                    let centre_world = pose.transform_point(ctx.centroid_object);
                    let twist = solver.solve_with_slip_budget(buffer, centre_world, slip_budget_m);
                    (
                        count,
                        (!twist.is_zero()).then(|| twist.to_pose(centre_world)),
                    )
                },
            ));
        let motions = &self.motions;
        particles
            .par_iter_mut()
            .zip(contacts.par_iter_mut())
            .zip(self.groups.group_of().par_iter())
            .for_each(|((pose, count), &g)| {
                let (n, motion) = motions[g as usize];
                *count = n;
                if let Some(m) = motion {
                    *pose = m * *pose;
                }
            });
        Ok(())
    }
}

/// No motion: the object is assumed immobile in the world.
#[derive(Clone, Copy, Debug, Default)]
pub struct StaticPredictor;

impl Predictor for StaticPredictor {
    fn name(&self) -> &str {
        "static"
    }

    fn predict(
        &mut self,
        _ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()> {
        contacts.clear();
        contacts.resize(particles.len(), 0);
        Ok(())
    }
}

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
