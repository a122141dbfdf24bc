//! Tests: signed distances (`src/distance`), the weigh scene and the two CPU backends.
//!
//! - `analytic`: sphere, box, cylinder against their exact signed distance (both paths);
//! - `structure`: BVH layout invariants, degenerate triangles, build errors;
//! - `pairs`: the pair algorithm (deep points, buried sets, culling) against brute force;
//! - `crosscheck`: fast CPU vs parry over >= 100,000 pairs on real and bundled models, and
//!   the comparison rejecting perturbed results;
//! - `scene`: `WeighScene` construction, input validation, determinism.

mod analytic;
mod crosscheck;
mod pairs;
mod sampling;
mod scene;
mod speed;
mod structure;

use std::sync::Arc;

use glam::{Quat, Vec3};
use inhand::distance::DistanceField;
use inhand::mesh::TriMesh;
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::{SampleSet, SetKind, WeighScene};
use inhand::Pose;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The YCB mustard bottle (16k triangles, scan frame).
pub const MUSTARD: &str = "assets/third_party/ycb/mustard_bottle.obj";
/// The Allegro right hand (visual meshes).
pub const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";
/// The bundled hand.
pub const BUNDLED_HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
/// The bundled bottle.
pub const BUNDLED_BOTTLE: &str = "assets/objects/bottle.obj";
/// The bundled cup (concave, with a cavity).
pub const BUNDLED_CUP: &str = "assets/objects/cup.obj";

/// A seeded generator (every test is deterministic).
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A uniformly random rotation (the library's, shared with the GPU scenarios).
pub use inhand::weigh::gpu::scenario::random_rotation;

/// A uniform point in the box `[lo, hi]`.
pub fn random_in_box(rng: &mut StdRng, lo: Vec3, hi: Vec3) -> Vec3 {
    Vec3::new(
        rng.random_range(lo.x..hi.x),
        rng.random_range(lo.y..hi.y),
        rng.random_range(lo.z..hi.z),
    )
}

/// A uniform unit vector.
pub fn random_direction(rng: &mut StdRng) -> Vec3 {
    random_rotation(rng) * Vec3::X
}

/// An object from a primitive mesh (welded, validated).
pub fn object(mesh: TriMesh) -> ObjectModel {
    ObjectModel::from_mesh(mesh).expect("primitive meshes are solid")
}

/// A scene over `object` with one link set per point list (all on link 0, one link), built
/// directly so tests control the sample sets.
pub fn scene_with_sets(
    object: &ObjectModel,
    sets: Vec<Vec<Vec3>>,
    params: ModelParams,
) -> Arc<WeighScene> {
    let field = DistanceField::build(object, params.d_max).unwrap();
    let sets = sets
        .into_iter()
        .enumerate()
        .map(|(i, points)| SampleSet::new(&format!("set{i}"), SetKind::Link, 0, points).unwrap())
        .collect();
    Arc::new(WeighScene {
        field,
        sets,
        params,
        link_count: 1,
    })
}

/// Identity-ish helper: a pose from a rotation and translation.
pub fn pose(rotation: Quat, translation: Vec3) -> Pose {
    Pose::new(rotation, translation)
}
