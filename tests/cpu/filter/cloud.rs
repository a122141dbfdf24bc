//! The cloud's bookkeeping: resampling carries each ancestor's row of pairs by index (no
//! pair copied).

use glam::Vec3;
use inhand::filter::ParticleCloud;
use inhand::weigh::PairDistance;
use inhand::Pose;

#[test]
fn resampling_carries_rows_by_index() {
    let sets = 3;
    let poses: Vec<Pose> = (0..5)
        .map(|i| Pose::from_translation(Vec3::new(i as f32, 0.0, 0.0)))
        .collect();
    // Row i holds distances 10 i + j; one extra row (a kept estimate's) at the end.
    let mut pairs: Vec<PairDistance> = (0..6 * sets)
        .map(|k| PairDistance {
            distance: (10 * (k / sets) + k % sets) as f32,
            sample_index: k as u32,
        })
        .collect();
    let mut cloud = ParticleCloud::default();
    cloud.replace_weighed(&poses, &mut pairs);
    assert!(
        pairs.is_empty(),
        "the cloud's old (empty) buffer comes back"
    );
    let buffer = cloud.pairs.as_ptr();
    let mut scratch = ParticleCloud::default();
    cloud.resample_from(&[1, 1, 3, 4, 4], &mut scratch);
    cloud.resample_from(&[0, 2, 2, 3, 4], &mut scratch);
    // Particle k is now a copy of [1, 1, 3, 4, 4][[0, 2, 2, 3, 4][k]].
    let expected = [1, 3, 3, 4, 4];
    for (k, &a) in expected.iter().enumerate() {
        assert_eq!(cloud.poses[k], poses[a]);
        let row = cloud.pairs_of(k, sets).unwrap();
        assert_eq!(row[2].distance, (10 * a + 2) as f32, "particle {k}");
    }
    assert_eq!(cloud.pairs.as_ptr(), buffer, "no pair was moved");
    assert_eq!(cloud.pairs.len(), 6 * sets);
}
