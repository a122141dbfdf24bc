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
//! The CPU path ([`pair_distance_counted`]) adds pure speed-ups that return the same
//! distance (tests/cpu/distance/speed.rs checks equality with [`pair_distance_reference`],
//! the literal loop above, on real and bundled models):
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
//!   stops at the first triangle within `|m|` (that sample cannot lower the minimum).
//!
//! On 1,000 particles the fast path runs 2.5-3.6x faster than the reference loop (same
//! distances), with half to a third of its searches. The shader keeps the reference loop.

use std::cell::RefCell;

use glam::{Vec3, Vec3A};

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
    pair_distance_warm(
        field,
        link_to_object,
        set,
        d_max,
        None,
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
    pair_distance_warm(field, link_to_object, set, d_max, None, stats)
}

/// A pose that places link points in the object frame as SIMD vectors (the same bits as
/// [`Pose::transform_point`]).
#[derive(Clone, Copy)]
struct Placement {
    rotation: glam::Quat,
    translation: Vec3A,
}

impl Placement {
    #[inline(always)]
    fn new(pose: &Pose) -> Self {
        Self {
            rotation: pose.rotation,
            translation: pose.translation.into(),
        }
    }

    #[inline(always)]
    fn apply(&self, p: Vec3) -> Vec3A {
        self.rotation.mul_vec3a(p.into()) + self.translation
    }
}

/// A key that sorts like `f32::total_cmp` on `x`, then by `index`.
#[inline(always)]
fn sort_key(x: f32, index: u32) -> u64 {
    let bits = x.to_bits();
    let ordered = if bits & 0x8000_0000 != 0 {
        !bits
    } else {
        bits | 0x8000_0000
    };
    (u64::from(ordered) << 32) | u64::from(index)
}

/// [`pair_distance_counted`] that searches sample `warm` first, when given: the pair's
/// closest sample at the previous weighing (the tracker's cloud is temporally coherent, so
/// it is usually still the closest, or nearly). Its exact distance then caps the minimum
/// before any other bound is looked at, which rules out more clusters and samples and
/// shrinks the remaining searches. The result is the same distance as without it (the
/// warm sample is one more sample searched first; ties go to the lower index as always).
pub fn pair_distance_warm(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
    warm: Option<u32>,
    stats: &mut QueryStats,
) -> PairDistance {
    let culled = PairDistance {
        distance: d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    let placement = Placement::new(link_to_object);
    let centre = placement.apply(set.centre);
    let centre_to_box = box_distance_squared(centre.into(), field.aabb_min, field.aabb_max).sqrt();
    if centre_to_box - set.radius > d_max {
        stats.pairs_culled += 1;
        return culled;
    }
    // The grid bound at the centre is tighter than the box: sd(s) >= lo(c) − |s − c|.
    let (centre_lo, _) = field.bounds_a(centre);
    if centre_lo - set.radius >= d_max {
        stats.pairs_culled += 1;
        return culled;
    }
    stats.pairs_evaluated += 1;
    stats.samples += set.points.len() as u64;
    let mut m = d_max;
    let mut best = PairDistance::NO_SAMPLE;
    // Pass 0: the warm sample, searched like any other sample (same bounds, same radius
    // rule), so its distance is exact and the cap below it is valid.
    let warm = warm.filter(|&k| (k as usize) < set.points.len());
    if let Some(k) = warm {
        let p = placement.apply(set.points[k as usize]);
        let (lo, hi) = field.bounds_a(p);
        if lo < m {
            m = m.min(hi);
            let stop_d2 = if m <= 0.0 { m * m } else { -1.0 };
            if let Some((sd, _)) =
                field.closest_or_stop_a(p, search_radius(lo, hi, m), stop_d2, stats)
            {
                if sd < m {
                    stats.improvements += 1;
                    m = sd;
                    best = k;
                }
            }
        }
    }
    SCRATCH.with(|cell| {
        let mut scratch = cell.borrow_mut();
        let Scratch { clusters, order } = &mut *scratch;
        // Pass 1a: one bound per cluster (centre c, radius r): lo(c) − r <= sd(s) < hi(c) + r
        // for every member s. The smallest upper bound caps the pair's minimum.
        clusters.clear();
        for (index, cluster) in set.clusters.iter().enumerate() {
            let (lo, hi) = field.bounds_a(placement.apply(cluster.centre));
            m = m.min(hi + cluster.radius);
            let cluster_lo = lo - cluster.radius;
            if cluster_lo < m {
                clusters.push(sort_key(cluster_lo, index as u32));
            }
        }
        // Pass 1b: the samples of the clusters that may hold a sample below the cap, most
        // promising cluster first; each sample's own bound lowers the cap further (strictly
        // above the true minimum: hi carries EPS slack).
        clusters.sort_unstable();
        order.clear();
        for &key in clusters.iter() {
            if f32_of_key(key) >= m {
                break;
            }
            let cluster = &set.clusters[key as u32 as usize];
            for &k in &set.cluster_order[cluster.start as usize..cluster.end as usize] {
                if Some(k) == warm {
                    continue;
                }
                let p = placement.apply(set.points[k as usize]);
                let (lo, hi) = field.bounds_a(p);
                m = m.min(hi);
                if lo < m {
                    order.push((sort_key(lo, k), hi));
                }
            }
        }
        if order.is_empty() {
            // Nothing left that can come below the minimum: the warm sample's, or the cutoff.
            stats.samples_skipped += set.points.len() as u64 - u64::from(warm.is_some());
            return PairDistance {
                distance: if best == PairDistance::NO_SAMPLE {
                    d_max
                } else {
                    m
                },
                sample_index: best,
            };
        }
        // Pass 2: the samples that may lower the cap, lowest bound first, so the running
        // minimum reaches its final value early and the rest are skipped or searched with a
        // small radius.
        order.sort_unstable_by_key(|e| e.0);
        stats.samples_skipped +=
            (set.points.len() - order.len()) as u64 - u64::from(warm.is_some());
        for (i, &(key, hi)) in order.iter().enumerate() {
            let lo = f32_of_key(key);
            if lo >= m {
                // Sorted by lo: no later sample can lower the minimum either.
                stats.samples_skipped += (order.len() - i) as u64;
                break;
            }
            let k = key as u32;
            let p = placement.apply(set.points[k as usize]);
            let radius = search_radius(lo, hi, m);
            // With m <= 0 only a point deeper than −m can lower the minimum: a triangle
            // within |m| rules the sample out (whatever its sign), so stop at the first one.
            let stop_d2 = if m <= 0.0 { m * m } else { -1.0 };
            if let Some((sd, _)) = field.closest_or_stop_a(p, radius, stop_d2, stats) {
                // Ties go to the lower index, as in the reference's fixed order.
                if sd < m || (sd == m && k < best) {
                    stats.improvements += 1;
                    m = sd;
                    best = k;
                }
            }
        }
        PairDistance {
            distance: if best == PairDistance::NO_SAMPLE {
                d_max
            } else {
                m
            },
            sample_index: best,
        }
    })
}

/// The `f32` whose [`sort_key`] heads `key`.
#[inline(always)]
fn f32_of_key(key: u64) -> f32 {
    let ordered = (key >> 32) as u32;
    let bits = if ordered & 0x8000_0000 != 0 {
        ordered & 0x7fff_ffff
    } else {
        !ordered
    };
    f32::from_bits(bits)
}

/// The search radius of a sample with bounds `lo <= sd <= hi` (hi strict) under a running
/// minimum `m`: `max(−lo, min(hi, m))`, never above the reference's (`min(m, hi)` outside,
/// `max(−lo, hi)` maybe inside) and enough to decide whether the sample lowers `m`.
///
/// A search finds the nearest triangle exactly when it lies within the radius. If nothing
/// lies within: `dist >= −lo` rules out the inside (an inside point has `dist = −sd <= −lo`,
/// strictly thanks to EPS), so `sd = dist >= min(hi, m)`; `sd >= hi` is impossible (hi is
/// strict), so `sd >= m`: the sample cannot lower the minimum, as the reference concludes.
/// With `m <= 0` that is just `−lo`: only a point deeper than `−m` can lower the minimum.
#[inline]
fn search_radius(lo: f32, hi: f32, m: f32) -> f32 {
    (-lo).max(hi.min(m))
}

/// The shader's steps literally (`shaders/pair_distance.wgsl`): the box cull, then every
/// sample in fixed order from `m = d_max`, counting work into `stats`. The fast path,
/// [`pair_distance_counted`], must return the same distances; tests and benches compare the
/// two, and this one is the yardstick of its speed-ups.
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

/// Per-thread scratch of one pair: grows to the largest set once, then is reused.
#[derive(Default)]
struct Scratch {
    /// [`sort_key`]`(lower bound, cluster index)` of the clusters that may hold the minimum.
    clusters: Vec<u64>,
    /// [`sort_key`]`(lo, sample index)` and `hi` of the samples that may lower the minimum.
    order: Vec<(u64, f32)>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}
