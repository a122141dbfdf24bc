//! The grasp-matrix prediction's shared solves (`filter::groups`): particles with equal
//! contact lists move by their representative's motion, others solve on their own, and the
//! shared motion is within a micrometre of a nearby member's own solve in a pressing grasp.

use glam::{Quat, Vec3};
use inhand::filter::groups::ContactGroups;
use inhand::filter::particles::perturb_about;
use inhand::filter::{GraspMatrixPredictor, GraspSolver, PredictContext, Predictor};
use inhand::weigh::{PairDistance, SetKind};
use inhand::Pose;

use super::filter_rig::{grasp_setup, rig, true_pairs};

/// Translation (metres) and rotation (radians) between two poses.
fn pose_gap(a: &Pose, b: &Pose) -> (f32, f32) {
    (
        (a.translation - b.translation).length(),
        a.rotation.angle_between(b.rotation),
    )
}

#[test]
fn equal_contact_lists_share_their_representatives_motion() {
    let rig = rig();
    let (palm, object, _, closed) = grasp_setup(rig);
    let centroid = rig.object.centroid;
    // The fingers press on (every flexion joint 0.002 rad further) while the palm shifts and
    // turns a little: contacts that disagree and creep within the slip budget, so that the
    // normals weigh them and the member's own solve differs from its representative's.
    let names = rig.hand.joint_names();
    let pressed: Vec<f32> = closed
        .iter()
        .zip(&names)
        .map(|(q, name)| {
            if name.ends_with("_abd") {
                *q
            } else {
                q + 0.002
            }
        })
        .collect();
    let palm_after = Pose::new(
        Quat::from_rotation_z(0.001),
        Vec3::new(0.0001, -0.00005, 0.00003),
    ) * palm;
    let before = rig.hand.link_poses_world(&palm, &closed).unwrap();
    let after = rig.hand.link_poses_world(&palm_after, &pressed).unwrap();
    // Particle 0 at the truth, particle 1 near it carrying the same pairs (a resampled copy
    // after its noise), particle 2 with one contact fewer.
    let near = perturb_about(&object, centroid, [4e-4, -3e-4, 2e-4, 0.008, -0.006, 0.004]);
    let mut rows = true_pairs(rig, &closed, &palm, &object);
    let links = rig.scene.link_sets().len();
    let dropped = (0..links)
        .find(|&j| rows[j].distance < 0.002 && rows[j].sample_index != PairDistance::NO_SAMPLE)
        .expect("a link contact");
    let mut fewer = rows.clone();
    fewer[dropped] = PairDistance {
        distance: rig.scene.params.d_max,
        sample_index: PairDistance::NO_SAMPLE,
    };
    rows.extend_from_slice(&fewer);
    let active: Vec<bool> = rig
        .scene
        .sets
        .iter()
        .filter(|set| set.kind == SetKind::Sensor)
        .map(|_| true)
        .collect();
    // Uneven contact information (per set σ of 0 to 0.9 mm), which the shared solve must
    // weigh as the member's own solve does.
    let sigmas: Vec<f32> = (0..rig.scene.sets.len())
        .map(|j| 0.0003 * (j % 4) as f32)
        .collect();
    let ctx_with = |solo_from: usize, set_sigmas: &'static [f32]| PredictContext {
        sets: &rig.scene.sets,
        field: &rig.scene.field,
        unilateral: true,
        sliding: true,
        link_poses_before: &before,
        link_poses_now: &after,
        pairs: &rows,
        rows: &[0, 0, 1],
        active_sensors: &active,
        contact_distance: 0.002,
        centroid_object: centroid,
        set_sigmas,
        t_before: 0.0,
        t_now: 0.05,
        solo_from,
    };
    let sigmas: &'static [f32] = sigmas.leak();
    let ctx = |solo_from: usize| ctx_with(solo_from, sigmas);
    let start = [object, near, object];
    let predict = |solo_from: usize| {
        let mut poses = start;
        let mut contacts = Vec::new();
        GraspMatrixPredictor::new(GraspSolver::default())
            .predict(&ctx(solo_from), &mut poses, &mut contacts)
            .unwrap();
        (poses, contacts)
    };
    let (shared, shared_contacts) = predict(usize::MAX);
    let (solo, solo_contacts) = predict(0);
    // The information weights move the solve.
    let mut unweighted = start;
    GraspMatrixPredictor::new(GraspSolver::default())
        .predict(&ctx_with(0, &[]), &mut unweighted, &mut Vec::new())
        .unwrap();
    let (apart, _) = pose_gap(&unweighted[0], &solo[0]);
    assert!(apart > 1e-7, "the set sigmas changed nothing: {apart} m");

    let mut groups = ContactGroups::default();
    groups.assign(&ctx(usize::MAX), 3);
    let g = groups.group_of();
    assert!(g[0] == g[1] && g[1] != g[2], "{g:?}");
    assert_eq!(groups.representatives()[g[1] as usize], 0);
    groups.assign(&ctx(1), 3);
    assert_ne!(groups.group_of()[0], groups.group_of()[1], "solo_from 1");

    // The representatives are solved as alone, bit for bit.
    assert_eq!(shared[0], solo[0]);
    assert_eq!(shared[2], solo[2]);
    assert_eq!(shared_contacts, solo_contacts);
    assert_eq!(shared_contacts[1], shared_contacts[0]);
    assert!(shared_contacts[2] < shared_contacts[0]);
    // The motion is real, and differs between the two contact lists.
    let (moved, turned) = pose_gap(&solo[0], &object);
    assert!(moved > 5e-5 && turned > 1e-3, "{moved} m, {turned} rad");
    let (apart, _) = pose_gap(&solo[2], &solo[0]);
    assert!(apart > 1e-6, "one contact fewer changed nothing: {apart} m");
    // The member moves by its representative's world motion ...
    let motion = solo[0] * object.inverse();
    let (t, r) = pose_gap(&shared[1], &(motion * near));
    assert!(
        t < 1e-6 && r < 1e-6,
        "{t} m, {r} rad from the shared motion"
    );
    // ... which is not its own solve (0.5 mm / 0.6° away, its normals differ) but within a
    // micrometre of it: 0.8 µm here, against the 0.1 mm motion of the step.
    let (t, r) = pose_gap(&shared[1], &solo[1]);
    assert!(t > 0.0, "the member was solved on its own");
    assert!(t < 2e-6 && r < 2e-5, "shared vs own solve: {t} m, {r} rad");
}
