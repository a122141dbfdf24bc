//! Bounds from the cloud's coherence: every sample's signed distance at one reference
//! placement of the cloud bounds that sample at every particle.
//!
//! The particles of a tracked cloud are close to each other, so a link's samples land at
//! nearly the same object-frame points for all of them. [`ReferenceBounds::update`] places
//! every set once per weighing at a reference object pose `P_ref` (the cloud's mean) and
//! computes each sample's exact signed distance there, `sd_ref(s)` (a bounded search where
//! the grid says the sample may come within reach, the grid's lower bound elsewhere). For a
//! particle `P_i` the same sample lies within
//!
//! ```text
//! δ = |T_i c − T_ref c| + 2·|sin(θ/2)|·r
//! ```
//!
//! of its reference point (`T = P⁻¹·T_WL`, `c` and `r` the set's bounding sphere, `θ` the
//! angle of `R_i·R_ref⁻¹`: `T_i s − T_ref s = (T_i c − T_ref c) + (R_i⁻¹ − R_ref⁻¹)(w − w_c)`
//! and `‖R_i⁻¹ − R_ref⁻¹‖ = 2|sin(θ/2)|`), so, the signed distance being 1-Lipschitz,
//! `sd_ref(s) − δ <= sd_i(s) <= sd_ref(s) + δ`. With `δ` of a millimetre or two in a
//! converged cloud these bounds rule out most samples with one subtraction each, before any
//! transform or grid lookup (`super::fast`), and the cluster minima rule out whole clusters.
//! They are only bounds: the distances found are the same as without them.
//!
//! The reference also shortens the searches themselves: a sample placed within
//! [`CANDIDATE_OFFSET`] of its reference point `q` has its nearest triangle among those
//! within `|sd_ref| + 2·CANDIDATE_OFFSET` of `q` (`|sd(p)| <= |sd_ref| + e`, and the nearest
//! triangle lies within `|sd(p)| + e` of `q`, `e = |p − q|`). That list, nearest to `q` first,
//! is built the first time a search of that sample needs it (shared by every particle of the
//! weighing), and the search scans it instead of descending the BVH
//! ([`DistanceField::closest_or_stop_listed`]), stopping at the first candidate that cannot
//! come closer than the best so far: a handful of triangle tests instead of a root-to-leaf
//! traversal.

use std::sync::OnceLock;

use glam::{Quat, Vec3A};
use rayon::prelude::*;

use super::query::{QueryStats, BOUNDS_EPS, LIST_SLACK};
use super::samples::SampleSet;
use super::DistanceField;
use crate::pose::Pose;

/// Relative and absolute slack on `δ`: covers the f32 rounding of the two placements.
const DELTA_REL: f32 = 1e-5;
const DELTA_ABS: f32 = 2e-6;

/// Beyond this reference distance (metres above the cutoff) no sample is searched exactly:
/// its grid lower bound is kept (a particle that far from the reference gains nothing).
const EXACT_REACH: f32 = 0.02;

/// How far (metres) a sample may lie from its reference point for its search to scan the
/// sample's candidate list: larger lists serve more particles but cost more to scan.
pub const CANDIDATE_OFFSET: f32 = 0.003;

/// Samples whose reference distance is larger than this (metres, in magnitude) get no
/// candidate list (it would hold too many triangles): their searches use the BVH.
const CANDIDATE_MAX_DISTANCE: f32 = 0.008;

/// The candidate triangles of one sample: `(distance from its reference point, index)`,
/// nearest first.
pub type Candidates = Box<[(f32, u32)]>;

/// Outside points are placed exactly only within this distance (metres) above the cutoff;
/// beyond it they get the search radius as lower bound, which rules them out for every
/// particle whose δ is below it (a search of a far point with the grid's radius visits a
/// large part of the BVH, and the exact value there serves only particles far from the
/// reference).
const PLACE_REACH: f32 = 0.008;

/// One set's reference distances, in the set's cluster order.
#[derive(Clone, Debug, Default)]
pub struct SetReference {
    /// Whether this set was placed (inactive sensors and copied sets are not).
    pub placed: bool,
    /// The set's centre at the reference placement, object frame.
    pub centre: Vec3A,
    /// Each sample's point at the reference placement, object frame (cluster order).
    pub points: Vec<Vec3A>,
    /// A lower bound of `sd_ref` per sample (cluster order).
    pub lower: Vec<f32>,
    /// A strict upper bound of `sd_ref` per sample (cluster order; +∞ where not exact).
    pub upper: Vec<f32>,
    /// The smallest `lower` of each cluster.
    pub cluster_lower: Vec<f32>,
    /// The smallest `upper` of the set.
    pub min_upper: f32,
    /// Each sample's candidate triangles (cluster order), built when a search first needs
    /// them (module docs).
    pub candidates: Vec<OnceLock<Candidates>>,
    /// The position in cluster order of each sample index (the inverse of
    /// [`SampleSet::cluster_order`]).
    pub position_of: Vec<u32>,
}

/// The reference placement of one weighing and every set's distances there.
#[derive(Clone, Debug, Default)]
pub struct ReferenceBounds {
    /// The reference object pose `P_ref` (world), or `None` before the first update.
    pose: Option<Pose>,
    /// Per scene set.
    sets: Vec<SetReference>,
}

/// The reference of one set as one particle sees it: its distances and that particle's
/// rotation term `2|sin(θ/2)|`.
#[derive(Clone, Copy, Debug)]
pub struct ReferenceView<'a> {
    /// The set's reference distances.
    pub set: &'a SetReference,
    /// `2|sin(θ/2)|` of the particle's rotation against the reference.
    pub spin: f32,
}

impl ReferenceView<'_> {
    /// `δ` (module docs) for a set of radius `radius` whose centre this particle places at
    /// `centre` (object frame), with the rounding slack.
    #[inline]
    pub fn delta(&self, centre: Vec3A, radius: f32) -> f32 {
        let d = (centre - self.set.centre).length() + self.spin * radius;
        d * (1.0 + DELTA_REL) + DELTA_ABS
    }

    /// The offset of one sample, with the same slack: `point` is where this particle places
    /// the sample at `position` (cluster order), and its reference point is that far away.
    /// Never more than [`ReferenceView::delta`], and usually much less.
    #[inline(always)]
    pub fn sample_delta(&self, position: usize, point: Vec3A) -> f32 {
        (point - self.set.points[position]).length() * (1.0 + DELTA_REL) + DELTA_ABS
    }
}

impl<'a> ReferenceView<'a> {
    /// The candidate triangles of the sample at `position` and its offset `e`
    /// ([`ReferenceView::sample_delta`] at `point`, where this particle places it), when its
    /// reference distance is exact and small and `e <= CANDIDATE_OFFSET` (module docs);
    /// the list is built now if no search has needed it yet.
    #[inline]
    pub(crate) fn candidates(
        &self,
        field: &DistanceField,
        position: usize,
        point: Vec3A,
    ) -> Option<(&'a [(f32, u32)], f32)> {
        let set = self.set;
        let reach = (-set.lower[position]).max(set.upper[position]);
        if reach > CANDIDATE_MAX_DISTANCE {
            return None;
        }
        let offset = self.sample_delta(position, point);
        if offset > CANDIDATE_OFFSET {
            return None;
        }
        let list = set.candidates[position].get_or_init(|| {
            let reach = reach + 2.0 * CANDIDATE_OFFSET + LIST_SLACK;
            field.triangles_within(set.points[position], reach)
        });
        Some((list, offset))
    }
}

/// The mean pose of `poses`: mean translation, and the normalised sum of the quaternions,
/// each taken with the sign of the first (a reference only needs to be central, not exact).
fn mean_pose(poses: &[Pose]) -> Pose {
    let first = poses[0].rotation;
    let (t, q) = poses
        .par_chunks(4096)
        .map(|chunk| {
            chunk
                .iter()
                .fold(([0.0f64; 3], [0.0f64; 4]), |(mut t, mut q), p| {
                    for (a, b) in t.iter_mut().zip(p.translation.to_array()) {
                        *a += f64::from(b);
                    }
                    let sign = if p.rotation.dot(first) < 0.0 {
                        -1.0
                    } else {
                        1.0
                    };
                    for (a, b) in q.iter_mut().zip(p.rotation.to_array()) {
                        *a += sign * f64::from(b);
                    }
                    (t, q)
                })
        })
        .reduce(
            || ([0.0; 3], [0.0; 4]),
            |(mut t, mut q), (t2, q2)| {
                for (a, b) in t.iter_mut().zip(t2) {
                    *a += b;
                }
                for (a, b) in q.iter_mut().zip(q2) {
                    *a += b;
                }
                (t, q)
            },
        );
    let n = poses.len() as f64;
    let rotation = Quat::from_xyzw(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32);
    let rotation = if rotation.length() > 1e-3 {
        rotation.normalize()
    } else {
        first
    };
    Pose {
        rotation,
        translation: glam::Vec3::new((t[0] / n) as f32, (t[1] / n) as f32, (t[2] / n) as f32),
    }
}

impl ReferenceBounds {
    /// Places every set `j` with `placed(j)` at the mean of `particles` and computes its
    /// samples' reference distances (parallel over sets).
    pub fn update(
        &mut self,
        field: &DistanceField,
        sets: &[SampleSet],
        particles: &[Pose],
        link_poses_world: &[Pose],
        d_max: f32,
        placed: impl Fn(usize) -> bool + Sync,
    ) {
        if particles.is_empty() {
            self.pose = None;
            return;
        }
        let reference = mean_pose(particles);
        let object_from_world = reference.inverse();
        self.sets.resize_with(sets.len(), SetReference::default);
        self.sets
            .par_iter_mut()
            .zip(sets)
            .enumerate()
            .for_each(|(j, (out, set))| {
                out.placed = placed(j);
                if out.placed {
                    let t = object_from_world * link_poses_world[set.link];
                    place_set(field, set, &t, d_max, out);
                }
            });
        self.pose = Some(reference);
    }

    /// The view of set `j` for a particle at `pose`, when that set was placed.
    #[inline]
    pub fn view(&self, j: usize, spin: f32) -> Option<ReferenceView<'_>> {
        self.sets
            .get(j)
            .filter(|s| s.placed)
            .map(|set| ReferenceView { set, spin })
    }

    /// The reference object pose of the last update (`None` before one): the GPU backend
    /// uploads its rotation to evaluate the same bounds there.
    pub(crate) fn pose(&self) -> Option<Pose> {
        self.pose
    }

    /// `2|sin(θ/2)|` of `pose`'s rotation against the reference (`None` before an update).
    #[inline]
    pub fn spin(&self, pose: &Pose) -> Option<f32> {
        let reference = self.pose?;
        let relative = pose.rotation * reference.rotation.conjugate();
        Some(2.0 * relative.xyz().length())
    }
}

/// The reference distances of `set` placed by `t` (link to object) into `out`.
fn place_set(field: &DistanceField, set: &SampleSet, t: &Pose, d_max: f32, out: &mut SetReference) {
    let rotation = t.rotation;
    let translation = Vec3A::from(t.translation);
    let place = |p: glam::Vec3| rotation.mul_vec3a(p.into()) + translation;
    out.centre = place(set.centre);
    out.points.clear();
    out.lower.clear();
    out.upper.clear();
    let mut stats = QueryStats::default();
    for &k in &set.cluster_order {
        let p = place(set.points[k as usize]);
        out.points.push(p);
        let (lo, hi) = field.bounds_a(p);
        let (lower, upper) = if lo >= d_max + EXACT_REACH {
            (lo, f32::INFINITY)
        } else if lo > 0.0 && hi > d_max + PLACE_REACH {
            // Outside (lo > 0): a search within d_max + PLACE_REACH finds the nearest
            // triangle if it lies within, and otherwise bounds sd from below by the radius.
            let radius = d_max + PLACE_REACH;
            match field.closest_or_stop_a(p, radius, -1.0, &mut stats) {
                Some((sd, _)) => (sd - BOUNDS_EPS, sd + BOUNDS_EPS),
                None => (lo.max(radius - BOUNDS_EPS), f32::INFINITY),
            }
        } else {
            // The grid guarantees a triangle within max(−lo, hi): the search is exact.
            match field.closest_or_stop_a(p, (-lo).max(hi), -1.0, &mut stats) {
                Some((sd, _)) => (sd - BOUNDS_EPS, sd + BOUNDS_EPS),
                None => (lo, hi),
            }
        };
        out.lower.push(lower);
        out.upper.push(upper);
    }
    out.cluster_lower.clear();
    out.cluster_lower.extend(set.clusters.iter().map(|c| {
        out.lower[c.start as usize..c.end as usize]
            .iter()
            .copied()
            .fold(f32::INFINITY, f32::min)
    }));
    out.min_upper = out.upper.iter().copied().fold(f32::INFINITY, f32::min);
    out.candidates.clear();
    out.candidates.resize_with(out.points.len(), OnceLock::new);
    out.position_of.clear();
    out.position_of.resize(set.cluster_order.len(), 0);
    for (position, &k) in set.cluster_order.iter().enumerate() {
        out.position_of[k as usize] = position as u32;
    }
}
