//! The pair distance: the minimum signed distance over one sample set placed by one
//! link-to-object transform, clamped at `d_max`. This is the unit of GPU work (one
//! invocation per (particle, set)); the WGSL twin in `shaders/pair_distance.wgsl` follows the
//! reference steps:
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
//! The CPU adds two shortcuts (pure speed-ups, same result). A pair is also culled when
//! the grid's lower bound at the sphere centre, less the radius, reaches `d_max` (every
//! sample is then at least that far). And it adds one pass in front (a pure speed-up, same result): it computes every
//! sample's bounds first and starts the loop from `m = min(d_max, min_k hi_k)` instead of
//! `d_max`. The sample `k*` with the true minimum has `sd* <= sd(k') < hi_k' = m` (the EPS
//! slack makes that strict), so it is still searched and still wins; samples with
//! `lo >= m` are skipped earlier. The distance is the exact minimum either way, and the
//! index is the first sample attaining it in both versions. (On the Allegro × mustard
//! timing set it cuts searches by ~30%; the shader may keep the reference loop.)

use std::cell::RefCell;

use super::query::QueryStats;
use super::{box_distance_squared, DistanceField};
use crate::pose::Pose;
use crate::weigh::{PairDistance, SampleSet};

/// The pair distance of `set` placed in the object frame by `link_to_object`
/// (`T_OL = T_WO⁻¹ · T_WL`), clamped at `d_max` metres.
pub fn pair_distance(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
) -> PairDistance {
    pair_distance_counted(
        field,
        link_to_object,
        set,
        d_max,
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
    let culled = PairDistance {
        distance: d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    let centre = link_to_object.transform_point(set.centre);
    let centre_to_box = box_distance_squared(centre, field.aabb_min, field.aabb_max).sqrt();
    if centre_to_box - set.radius > d_max {
        stats.pairs_culled += 1;
        return culled;
    }
    // The grid bound at the centre is tighter than the box: sd(s) >= lo(c) − |s − c|.
    let (centre_lo, _) = field.bounds(centre);
    if centre_lo - set.radius >= d_max {
        stats.pairs_culled += 1;
        return culled;
    }
    stats.pairs_evaluated += 1;
    BOUNDS.with(|cell| {
        let mut bounds = cell.borrow_mut();
        bounds.clear();
        // Pass 1: every sample's bounds; the smallest upper bound caps the pair's minimum
        // (strictly below it: hi carries EPS slack), so pass 2 skips more samples.
        let (mut lowest, mut m) = (f32::INFINITY, d_max);
        for &point in &set.points {
            let (lo, hi) = field.bounds(link_to_object.transform_point(point));
            lowest = lowest.min(lo);
            m = m.min(hi);
            bounds.push((lo, hi));
        }
        stats.samples += set.points.len() as u64;
        if lowest >= m {
            // Only possible with m == d_max: no sample can come below the cutoff.
            stats.samples_skipped += set.points.len() as u64;
            return culled;
        }
        // Pass 2: the reference loop in sample order, from that cap.
        let mut best = PairDistance::NO_SAMPLE;
        for (k, (&point, &(lo, hi))) in set.points.iter().zip(bounds.iter()).enumerate() {
            if lo >= m {
                stats.samples_skipped += 1;
                continue;
            }
            let p = link_to_object.transform_point(point);
            let radius = if lo >= 0.0 { m.min(hi) } else { (-lo).max(hi) };
            if let Some((sd, _)) = field.closest_counted(p, radius, stats) {
                if sd < m {
                    stats.improvements += 1;
                    m = sd;
                    best = k as u32;
                }
            }
        }
        PairDistance {
            distance: m,
            sample_index: best,
        }
    })
}

thread_local! {
    /// Per-thread scratch of sample bounds: grows to the largest set once, then is reused.
    static BOUNDS: RefCell<Vec<(f32, f32)>> = const { RefCell::new(Vec::new()) };
}
