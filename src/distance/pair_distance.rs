//! The pair distance: the minimum signed distance over one sample set placed by one
//! link-to-object transform, clamped at `d_max`. This is the unit of GPU work (one
//! invocation per (particle, set) of `shaders/pair_distance.wgsl`), and
//! [`pair_distance_reference`] is that shader's line-by-line CPU port: the same steps in the
//! same order (the shader drives the sample loop and the BVH traversal from one flat loop,
//! see `shaders/common/bvh.wgsl`, which visits the same nodes in the same order):
//!
//! ```text
//! c = T * set.centre
//! if distance(c, object box) - set.radius > d_max: return {d_max, NO_SAMPLE}   // culled
//! m = d_max; best = NO_SAMPLE
//! for k in 0..points.len():                      // fixed order
//!     p = T * points[k]; (lo, hi) = bounds(p)
//!     if lo >= m: continue                       // cannot lower the minimum
//!     r = if lo >= 0 { min(m, hi) } else { max(-lo, hi) }
//!     if let Some((sd, _)) = closest(p, r): if sd < m { m = sd; best = k }
//! return {m, best}
//! ```
//! With `lo >= 0` the point is surely outside and only distances below `m` matter; with
//! `lo < 0` it may be inside and `max(−lo, hi) >= |sd(p)|`, so the search surely finds the
//! surface and the sign is never lost, however deep the point.
//!
//! The fast CPU path (`fast.rs`, behind [`pair_distance()`], [`pair_distance_counted`] and
//! [`pair_distance_coherent`]: what the fast CPU backend runs) is no port: it adds pure
//! speed-ups that return the same distance (`tests/cpu/distance/speed.rs` checks equality
//! with [`pair_distance_reference`], the port, on real and bundled models):
//! - a second cull: the grid's lower bound at the sphere centre, less the radius, >= `d_max`;
//! - clusters ([`SampleSet::clusters`], ~12 samples each): one bound at a cluster centre
//!   (`lo(c) − r <= sd(s) < hi(c) + r`) caps the minimum and rules out whole clusters, so
//!   only the samples of promising clusters get their own bound;
//! - a cap `m = min(d_max, min hi)` before the loop: the sample `k*` with the true minimum has
//!   `sd* <= sd(k') < hi_k' = m` (the EPS slack makes that strict), so it is still searched
//!   and still wins;
//! - the remaining samples are searched lowest bound first, so `m` reaches its final value
//!   early and the rest stop at `lo >= m`; ties go to the lower index (the reference's
//!   "first sample attaining it", up to bit-equal distances the bounded search cannot see);
//! - radius `max(−lo, min(hi, m))` (see `search_radius`), and with `m <= 0` the search
//!   stops at the first triangle within `|m|` (that sample cannot lower the minimum);
//! - in a tracker's weighing ([`pair_distance_coherent`]): the pair's closest sample at the
//!   last weighing is searched first (a warm start: its exact distance caps the minimum at
//!   once), and the cloud's reference bounds ([`super::coherent`]) rule out samples and
//!   clusters with one subtraction each; a sample that lies near its reference point is
//!   searched in its candidate list (the triangles that can be its nearest, nearest to the
//!   reference point first) instead of the BVH: the same answer, without the descent.
//!
//! On 1,000 particles the fast path runs 2.5-3.6x faster than the reference loop (same
//! distances), with half to a third of its searches. The shader keeps the loop above. The
//! independent reference of both is the parry3d backend (`src/weigh/parry_ref.rs`), which
//! shares nothing with this module but the sample sets.

use super::box_distance_squared;
use super::fast::{pair_distance_fast, Coherence};
use super::layout::PairDistance;
use super::query::QueryStats;
use super::samples::SampleSet;
use super::DistanceField;
use crate::pose::Pose;

/// The pair distance of `set` placed in the object frame by `link_to_object`
/// (`T_OL = T_WO⁻¹ · T_WL`), clamped at `d_max` metres.
pub fn pair_distance(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
) -> PairDistance {
    pair_distance_fast(
        field,
        link_to_object,
        set,
        d_max,
        &Coherence::default(),
        &mut QueryStats::default(),
    )
}

/// [`pair_distance`], counting its work into `stats`.
pub fn pair_distance_counted(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
    stats: &mut QueryStats,
) -> PairDistance {
    pair_distance_fast(
        field,
        link_to_object,
        set,
        d_max,
        &Coherence::default(),
        stats,
    )
}

/// [`pair_distance_counted`] with what a tracker knows of the pair (module docs): the
/// same distance, found with less work.
pub fn pair_distance_coherent(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
    coherence: &Coherence<'_>,
    stats: &mut QueryStats,
) -> PairDistance {
    pair_distance_fast(field, link_to_object, set, d_max, coherence, stats)
}

/// The CPU port of `shaders/pair_distance.wgsl`'s `pair_distance`, line by line: the box
/// cull, then every sample in fixed order from `m = d_max`, counting work into `stats`. The
/// fast path, [`pair_distance_counted`], must return the same distances; tests and benches
/// compare the two, and this one is the yardstick of its speed-ups.
pub fn pair_distance_reference(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
    stats: &mut QueryStats,
) -> PairDistance {
    let centre = link_to_object.transform_point(set.centre);
    let centre_to_box = box_distance_squared(centre, field.aabb_min, field.aabb_max).sqrt();
    let mut result = PairDistance {
        distance: d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    if centre_to_box - set.radius > d_max {
        stats.pairs_culled += 1;
        return result;
    }
    stats.pairs_evaluated += 1;
    for (k, &point) in set.points.iter().enumerate() {
        stats.samples += 1;
        let p = link_to_object.transform_point(point);
        let (lo, hi) = field.bounds(p);
        let m = result.distance;
        if lo >= m {
            stats.samples_skipped += 1;
            continue;
        }
        let radius = if lo >= 0.0 { m.min(hi) } else { (-lo).max(hi) };
        if let Some((sd, _)) = field.closest_counted(p, radius, stats) {
            if sd < m {
                stats.improvements += 1;
                result = PairDistance {
                    distance: sd,
                    sample_index: k as u32,
                };
            }
        }
    }
    result
}
