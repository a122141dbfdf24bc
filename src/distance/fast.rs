//! The fast pair loop of the CPU backend (the contract and the speed-ups are documented in
//! `pair_distance.rs`): culls, a warm-start sample, reference and grid bounds per cluster and
//! per sample, then the promising samples searched lowest bound first. Not a port of the
//! shader: the same distances as its port ([`super::pair_distance_reference`]), found with
//! less work.

use std::cell::RefCell;

use glam::{Quat, Vec3, Vec3A};

use super::box_distance_squared;
use super::coherent::ReferenceView;
use super::fine::FineGrid;
use super::layout::PairDistance;
use super::query::QueryStats;
use super::samples::SampleSet;
use super::DistanceField;
use crate::pose::Pose;

/// What a tracker knows of a pair beyond its placement; none of it changes the distance.
#[derive(Clone, Copy, Debug, Default)]
pub struct Coherence<'a> {
    /// A sample to search first: the pair's closest sample at the last weighing.
    pub warm: Option<u32>,
    /// The cloud's reference bounds of this set, as this particle sees them.
    pub reference: Option<ReferenceView<'a>>,
    /// The lazily filled fine bounds grid of the field (`super::fine`).
    pub fine: Option<&'a FineGrid>,
}

/// A pose that places link points in the object frame as SIMD vectors (the same bits as
/// [`Pose::transform_point`]).
#[derive(Clone, Copy)]
struct Placement {
    rotation: Quat,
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

/// The running minimum of one pair and the sample attaining it.
struct Minimum {
    m: f32,
    best: u32,
}

impl Minimum {
    /// Searches sample `k` at `p` with bounds `lo..hi`; keeps it if it lowers the minimum
    /// (ties go to the lower index, as in the reference's fixed order).
    #[inline(always)]
    fn search(
        &mut self,
        field: &DistanceField,
        p: Vec3A,
        (lo, hi): (f32, f32),
        k: u32,
        stats: &mut QueryStats,
    ) {
        let m = self.m;
        // With m <= 0 only a point deeper than −m can lower the minimum: a triangle within
        // |m| rules the sample out (whatever its sign), so the search stops at the first one.
        let stop_d2 = if m <= 0.0 { m * m } else { -1.0 };
        let radius = search_radius(lo, hi, m);
        if let Some((sd, _)) = field.closest_or_stop_a(p, radius, stop_d2, stats) {
            if sd < m || (sd == m && k < self.best) {
                stats.improvements += 1;
                self.m = sd;
                self.best = k;
            }
        }
    }
}

/// The fast pair loop (module docs of `pair_distance.rs`): the culls, then pass 0 (the warm sample),
/// pass 1a (a bound per cluster), pass 1b (a bound per sample of the promising clusters) and
/// pass 2 (the searches, lowest bound first).
pub(crate) fn pair_distance_fast(
    field: &DistanceField,
    link_to_object: &Pose,
    set: &SampleSet,
    d_max: f32,
    coherence: &Coherence<'_>,
    stats: &mut QueryStats,
) -> PairDistance {
    let culled = PairDistance {
        distance: d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    let placement = Placement::new(link_to_object);
    let centre = placement.apply(set.centre);
    if box_culls(field, set, centre, d_max) {
        stats.pairs_culled += 1;
        return culled;
    }
    // The reference bounds (δ: how far this particle's samples are from their reference
    // points), then the grid bound at the centre: sd(s) >= lo(c) − |s − c|.
    let reference = coherence
        .reference
        .filter(|r| r.set.lower.len() == set.points.len())
        .map(|r| (r, r.delta(centre, set.radius)));
    if reference.is_some_and(|(r, delta)| reference_culls(r, delta, d_max))
        || grid_culls(field, set, centre, d_max)
    {
        stats.pairs_culled += 1;
        return culled;
    }
    stats.pairs_evaluated += 1;
    stats.samples += set.points.len() as u64;
    let pair = Pair {
        field,
        set,
        placement,
        reference,
        warm: coherence.warm.filter(|&k| (k as usize) < set.points.len()),
        fine: coherence.fine,
    };
    let mut min = Minimum {
        m: d_max,
        best: PairDistance::NO_SAMPLE,
    };
    if let Some((r, delta)) = reference {
        // Every sample has sd < upper + δ: the smallest caps the minimum.
        min.m = min.m.min(r.set.min_upper + delta);
    }
    pair.search_warm(&mut min, stats);
    SCRATCH.with(|cell| {
        let mut scratch = cell.borrow_mut();
        let Scratch { clusters, order } = &mut *scratch;
        pair.bound_clusters(&mut min, clusters);
        pair.bound_samples(&mut min, clusters, order);
        let searched = pair.search_in_order(&mut min, order, stats);
        stats.samples_skipped +=
            (set.points.len() - searched) as u64 - u64::from(pair.warm.is_some());
        if min.best == PairDistance::NO_SAMPLE {
            // No sample came below the cutoff (the caps are strictly above the true minimum).
            culled
        } else {
            PairDistance {
                distance: min.m,
                sample_index: min.best,
            }
        }
    })
}

/// The first cull: the set's bounding sphere (centre `centre`, object frame) lies farther
/// than `d_max` from the object's box.
#[inline(always)]
fn box_culls(field: &DistanceField, set: &SampleSet, centre: Vec3A, d_max: f32) -> bool {
    let centre_to_box = box_distance_squared(centre.into(), field.aabb_min, field.aabb_max).sqrt();
    centre_to_box - set.radius > d_max
}

/// The reference cull: every cluster's reference minimum, less `delta`, reaches `d_max`.
#[inline(always)]
fn reference_culls(reference: ReferenceView<'_>, delta: f32, d_max: f32) -> bool {
    reference
        .set
        .cluster_lower
        .iter()
        .copied()
        .fold(f32::INFINITY, f32::min)
        - delta
        >= d_max
}

/// The grid cull: the grid's lower bound at the sphere's centre, less its radius, reaches
/// `d_max`.
#[inline(always)]
fn grid_culls(field: &DistanceField, set: &SampleSet, centre: Vec3A, d_max: f32) -> bool {
    let (centre_lo, _) = field.bounds_a(centre);
    centre_lo - set.radius >= d_max
}

/// What the passes of one pair that survived the culls share.
struct Pair<'a> {
    field: &'a DistanceField,
    set: &'a SampleSet,
    placement: Placement,
    /// The cloud's reference bounds of the set and this particle's δ from them.
    reference: Option<(ReferenceView<'a>, f32)>,
    /// The warm-start sample (an index into the set's points), if valid.
    warm: Option<u32>,
    /// The fine bounds grid, if the caller keeps one.
    fine: Option<&'a FineGrid>,
}

impl Pair<'_> {
    /// Pass 0: the warm sample, searched like any other sample (same bounds, same radius
    /// rule), so its distance is exact and the cap below it is valid.
    #[inline(always)]
    fn search_warm(&self, min: &mut Minimum, stats: &mut QueryStats) {
        if let Some(k) = self.warm {
            let p = self.placement.apply(self.set.points[k as usize]);
            let (lo, hi) = self.field.bounds_a(p);
            if lo < min.m {
                let (fine_lo, fine_hi) = self.refine(p, (lo, hi));
                min.m = min.m.min(fine_hi);
                if fine_lo < min.m {
                    min.search(self.field, p, (lo, hi), k, stats);
                }
            }
        }
    }

    /// Pass 1a: one bound per cluster (centre c, radius r): lo(c) − r <= sd(s) < hi(c) + r
    /// for every member s, and the reference's cluster minimum less δ. The smallest upper
    /// bound caps the pair's minimum; the clusters that may hold a sample below the cap go
    /// into `clusters` as [`sort_key`]`(lower bound, cluster index)`.
    #[inline(always)]
    fn bound_clusters(&self, min: &mut Minimum, clusters: &mut Vec<u64>) {
        clusters.clear();
        for (index, cluster) in self.set.clusters.iter().enumerate() {
            let reference_lo = self.reference.map_or(f32::NEG_INFINITY, |(r, delta)| {
                r.set.cluster_lower[index] - delta
            });
            if reference_lo >= min.m {
                continue;
            }
            let (lo, hi) = self.field.bounds_a(self.placement.apply(cluster.centre));
            min.m = min.m.min(hi + cluster.radius);
            let cluster_lo = (lo - cluster.radius).max(reference_lo);
            if cluster_lo < min.m {
                clusters.push(sort_key(cluster_lo, index as u32));
            }
        }
    }

    /// Pass 1b: the samples of the clusters that may hold a sample below the cap, most
    /// promising cluster first; a sample whose reference bound already reaches the cap is
    /// skipped untransformed, the others get their grid bound, which lowers the cap further
    /// (strictly above the true minimum: hi carries EPS slack). The samples that may still
    /// lower it go into `order` as ([`sort_key`]`(lo, sample index)`, hi).
    #[inline(always)]
    fn bound_samples(&self, min: &mut Minimum, clusters: &mut [u64], order: &mut Vec<(u64, f32)>) {
        let set = self.set;
        clusters.sort_unstable();
        order.clear();
        for &key in clusters.iter() {
            if f32_of_key(key) >= min.m {
                break;
            }
            let cluster = &set.clusters[key as u32 as usize];
            for position in cluster.start as usize..cluster.end as usize {
                let k = set.cluster_order[position];
                if Some(k) == self.warm {
                    continue;
                }
                if self
                    .reference
                    .is_some_and(|(r, delta)| r.set.lower[position] - delta >= min.m)
                {
                    continue;
                }
                let p = self.placement.apply(set.points[k as usize]);
                let (lo, hi) = self.field.bounds_a(p);
                // The reference bounds with this sample's own offset (tighter than δ).
                let (lo, hi) = match self.reference {
                    Some((r, _)) => {
                        let delta = r.sample_delta(position, p);
                        (
                            lo.max(r.set.lower[position] - delta),
                            hi.min(r.set.upper[position] + delta),
                        )
                    }
                    None => (lo, hi),
                };
                min.m = min.m.min(hi);
                if lo < min.m {
                    order.push((sort_key(lo, k), hi));
                }
            }
        }
    }

    /// Pass 2: the samples that may lower the cap, lowest bound first, so the running
    /// minimum reaches its final value early and the rest are skipped or searched with a
    /// small radius. Returns how many were searched.
    #[inline(always)]
    fn search_in_order(
        &self,
        min: &mut Minimum,
        order: &mut [(u64, f32)],
        stats: &mut QueryStats,
    ) -> usize {
        order.sort_unstable_by_key(|e| e.0);
        let mut searched = 0;
        for &(key, hi) in order.iter() {
            let lo = f32_of_key(key);
            if lo >= min.m {
                // Sorted by lo: no later sample can lower the minimum either.
                break;
            }
            let k = key as u32;
            let p = self.placement.apply(self.set.points[k as usize]);
            let (fine_lo, fine_hi) = self.refine(p, (lo, hi));
            min.m = min.m.min(fine_hi);
            if fine_lo >= min.m {
                continue;
            }
            searched += 1;
            min.search(self.field, p, (lo, hi), k, stats);
        }
        searched
    }

    /// Bounds `lo..hi` of the sample at `p`, tightened by the fine grid where there is one
    /// (a sample that reaches this point is one its other bounds could not rule out).
    ///
    /// They only skip samples and cap the minimum; the search radius stays the one of the
    /// other bounds. Which of two samples at bit-equal distances wins depends on whether the
    /// later one's search sees the tie (a triangle at exactly the running minimum lies
    /// within its radius only when `−lo` exceeds it), so a radius from tighter bounds would
    /// change the sample index of such ties (common on flat faces: the box) and with it the
    /// prediction's contact points. A skipped sample cannot tie (`lo` is strictly below the
    /// distance), and a cap stays strictly above the minimum, so the samples that reach the
    /// minimum are searched in the same order with the same radii as without the fine grid.
    #[inline(always)]
    fn refine(&self, p: Vec3A, (lo, hi): (f32, f32)) -> (f32, f32) {
        match self.fine.and_then(|f| f.bounds_a(self.field, p)) {
            Some((fine_lo, fine_hi)) => (lo.max(fine_lo), hi.min(fine_hi)),
            None => (lo, hi),
        }
    }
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
