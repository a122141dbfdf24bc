//! The host side of pass 1's culling (`shaders/common/cull.wgsl`): per weighing, the cloud's
//! reference bounds placed on the host by the fast CPU path's own code
//! ([`ReferenceBounds::update`], for clouds of at least [`REFERENCE_MIN_PARTICLES`]), the
//! warm-start hints of the particles' last weighing, and the switches; all written into the
//! `set_cull` and `cull_params` uniforms and the `cull` storage buffer by
//! [`super::GpuWeigher::upload_hinted`].
//!
//! The shader turns them into bounds that skip only samples that cannot change a pair's
//! result and caps strictly above its minimum (the argument is in the header of
//! `shaders/pair_distance.wgsl`), so a culled weighing returns the unculled one's pairs bit for
//! bit (`tests/gpu/cull.rs`).

use super::layout::{CullParams, SetCull, CULL_BOUNDS, CULL_REFERENCE, CULL_WARM, MAX_SETS};
use crate::distance::ReferenceBounds;
use crate::weigh::{PairDistance, PairHints, WeighInput, WeighScene};

/// Fewest particles for which a weighing places the cloud's reference (as the fast CPU
/// backend does: it costs about as much as weighing a dozen particles on the host).
pub const REFERENCE_MIN_PARTICLES: usize = 64;

/// Stands for +∞ in the uniforms (WGSL `FAR` of `common/bounds.wgsl`).
const FAR: f32 = 1e30;

/// What the host keeps between weighings to feed the culling.
pub(super) struct CullState {
    /// The reference of the last weighing that placed one.
    reference: ReferenceBounds,
    /// Per set, the static part of its record (cluster range), the rest zero.
    clusters: Vec<SetCull>,
    /// Per set, its first sample in the points buffer.
    point_first: Vec<u32>,
    /// Samples of the scene: the length of the per-sample part of `words`.
    total_points: u32,
    /// The `cull` words of this weighing: per-sample reference lower bounds (f32 bits),
    /// then one hint per pair.
    pub words: Vec<u32>,
    /// This weighing's `set_cull` table (`MAX_SETS` records).
    pub table: Vec<SetCull>,
    /// This weighing's switches.
    pub params: CullParams,
}

impl CullState {
    /// The state of `scene`, whose points buffer holds `total_points` samples first and
    /// the cluster spheres from there, set after set.
    pub fn new(scene: &WeighScene, total_points: u32) -> Self {
        let mut clusters = vec![SetCull::default(); MAX_SETS];
        let mut point_first = Vec::with_capacity(scene.sets.len());
        let (mut sphere, mut point) = (total_points, 0u32);
        for (record, set) in clusters.iter_mut().zip(&scene.sets) {
            record.cluster_first = sphere;
            record.cluster_count = set.clusters.len() as u32;
            sphere += set.clusters.len() as u32;
            point_first.push(point);
            point += set.points.len() as u32;
        }
        Self {
            reference: ReferenceBounds::default(),
            words: vec![0; total_points as usize],
            table: clusters.clone(),
            clusters,
            point_first,
            total_points,
            params: CullParams::default(),
        }
    }

    /// Prepares one weighing of `input` with `hints` (`sigmas`: this step's σ per set, 0 for
    /// an inactive sensor); `enabled` false switches every cull off.
    pub fn prepare(
        &mut self,
        scene: &WeighScene,
        input: &WeighInput<'_>,
        sigmas: &[f32],
        hints: &PairHints<'_>,
        enabled: bool,
    ) {
        let total_points = self.total_points;
        let sets = scene.sets.len();
        let n = input.particles.len();
        self.table.copy_from_slice(&self.clusters);
        self.words.truncate(total_points as usize);
        self.params = CullParams {
            hint_first: total_points,
            ..CullParams::default()
        };
        if !enabled {
            return;
        }
        self.params.flags = CULL_BOUNDS;
        if n >= REFERENCE_MIN_PARTICLES {
            self.place_reference(scene, input, sigmas);
        }
        if !hints.pairs.is_empty() {
            self.params.flags |= CULL_WARM;
            self.words.extend((0..n).flat_map(|i| {
                (0..sets).map(move |j| hints.sample(i, j, sets).unwrap_or(PairDistance::NO_SAMPLE))
            }));
        }
    }

    /// Places the cloud's reference on the host and writes its bounds: the per-set records
    /// and each sample's lower bound (in the sample order of the points buffer).
    fn place_reference(&mut self, scene: &WeighScene, input: &WeighInput<'_>, sigmas: &[f32]) {
        self.reference.update(
            &scene.field,
            &scene.sets,
            input.particles,
            input.link_poses_world,
            scene.params.d_max,
            |j| sigmas[j] > 0.0,
        );
        let Some(pose) = self.reference.pose() else {
            return;
        };
        self.params.flags |= CULL_REFERENCE;
        self.params.reference_rotation = pose.rotation.to_array();
        for (j, set) in scene.sets.iter().enumerate() {
            let Some(view) = self.reference.view(j, 0.0) else {
                continue;
            };
            let reference = view.set;
            if reference.lower.len() != set.points.len() {
                continue;
            }
            let record = &mut self.table[j];
            record.placed = 1;
            record.centre = reference.centre.to_array();
            record.lower_min = reference.lower.iter().copied().fold(FAR, f32::min);
            record.upper_min = reference.min_upper.min(FAR);
            let first = self.point_first[j] as usize;
            for (&k, &lower) in set.cluster_order.iter().zip(&reference.lower) {
                self.words[first + k as usize] = lower.to_bits();
            }
        }
    }
}
