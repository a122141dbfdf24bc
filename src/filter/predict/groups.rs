//! Particles with equal contact lists, for [`super::GraspMatrixPredictor`] to solve once.
//!
//! A particle's contact list is, per sample set, whether the set is a contact at the last
//! weighing and through which link point (the pair's closest sample, or a sensor's patch
//! centre): exactly what [`super::PredictContext::contacts_of`] turns into contact points. Two
//! particles with equal lists have the same contact points in the world before and after the
//! step, since those are link points carried by the link poses, and the same information
//! weights, since those are the sets' (`PredictContext::set_sigmas`); only the object's
//! surface normal at them and the centre of the twist come from the particle's own pose.
//!
//! A converged cloud holds few distinct lists (the bundled hand on the bottle: ~60 among
//! 1,000 particles, ~130 among 10,000, 16 contacts each): resampling copies particles, and
//! neighbouring poses share their closest samples. So the lists are hashed (in parallel),
//! the particles sorted by hash, each run of equal hashes is a group whose representative
//! is its first (lowest) particle index, and then every particle's list is compared with its
//! representative's (in parallel); a hash collision between different lists, never seen
//! but possible, makes the grouping start again with exact comparisons only.

use rayon::prelude::*;

use super::context::PredictContext;

/// The groups of one prediction, reused between steps.
#[derive(Clone, Debug, Default)]
pub struct ContactGroups {
    /// Group of each particle.
    group_of: Vec<u32>,
    /// Representative (lowest particle index) of each group.
    representatives: Vec<u32>,
    /// (hash, particle) sorted; scratch.
    order: Vec<(u64, u32)>,
}

/// What a set contributes to a contact list: nothing, or the link point's sample index
/// (`PairDistance::NO_SAMPLE`: the sensor's patch centre).
#[inline]
fn contact_of(ctx: &PredictContext<'_>, i: usize, j: usize, sensor_active: bool) -> Option<u32> {
    let pair = ctx.pair(i, j);
    ctx.contact_point_index(j, pair, sensor_active)
}

/// The contact list of particle `i` as a sequence of `(set, sample)` entries.
fn contact_list<'a>(
    ctx: &'a PredictContext<'a>,
    i: usize,
) -> impl Iterator<Item = (usize, u32)> + 'a {
    ctx.set_activity()
        .enumerate()
        .filter_map(move |(j, active)| contact_of(ctx, i, j, active).map(|k| (j, k)))
}

/// A 64-bit hash of the contact list of particle `i` (FxHash-style mixing of the entries).
fn list_hash(ctx: &PredictContext<'_>, i: usize) -> u64 {
    const K: u64 = 0x517c_c1b7_2722_0a95;
    let mut h = 0u64;
    for (j, k) in contact_list(ctx, i) {
        let entry = ((j as u64) << 32) | u64::from(k);
        h = (h.rotate_left(5) ^ entry).wrapping_mul(K);
    }
    // Finalise (SplitMix64) so that the sort spreads similar lists apart.
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

/// Whether particles `a` and `b` have equal contact lists.
fn same_list(ctx: &PredictContext<'_>, a: usize, b: usize) -> bool {
    contact_list(ctx, a).eq(contact_list(ctx, b))
}

impl ContactGroups {
    /// Groups the `particles` of `ctx` (which has pairs) by contact list; particles from
    /// `ctx.solo_from` on get a group each.
    pub fn assign(&mut self, ctx: &PredictContext<'_>, particles: usize) {
        let shared = particles.min(ctx.solo_from);
        self.order.clear();
        self.order.par_extend(
            (0..shared)
                .into_par_iter()
                .map(|i| (list_hash(ctx, i), i as u32)),
        );
        self.order.par_sort_unstable();
        self.group_of.clear();
        self.group_of.resize(particles, 0);
        self.representatives.clear();
        let mut last_hash = None;
        for &(hash, i) in &self.order {
            if last_hash != Some(hash) {
                last_hash = Some(hash);
                self.representatives.push(i);
            }
            self.group_of[i as usize] = (self.representatives.len() - 1) as u32;
        }
        let reps = &self.representatives;
        let verified = self.group_of[..shared]
            .par_iter()
            .enumerate()
            .all(|(i, &g)| same_list(ctx, i, reps[g as usize] as usize));
        if !verified {
            self.assign_exactly(ctx, shared);
        }
        for i in shared..particles {
            self.group_of[i] = self.representatives.len() as u32;
            self.representatives.push(i as u32);
        }
    }

    /// The slow grouping without hashes: each of the first `shared` particles joins the
    /// first group whose representative has its list (particles × groups comparisons; only
    /// after a hash collision).
    fn assign_exactly(&mut self, ctx: &PredictContext<'_>, shared: usize) {
        self.representatives.clear();
        for i in 0..shared {
            let found = self
                .representatives
                .iter()
                .position(|&r| same_list(ctx, i, r as usize));
            let g = found.unwrap_or_else(|| {
                self.representatives.push(i as u32);
                self.representatives.len() - 1
            });
            self.group_of[i] = g as u32;
        }
    }

    /// The group of each particle.
    pub fn group_of(&self) -> &[u32] {
        &self.group_of
    }

    /// The representative (lowest particle index) of each group.
    pub fn representatives(&self) -> &[u32] {
        &self.representatives
    }
}
