//! The cloud's bookkeeping: resampling carries each ancestor's row of pairs by index (no
//! pair copied), and the parallel process noise depends on its seed only.

use glam::Vec3;
use inhand::filter::particles::SpreadSampler;
use inhand::filter::{ParticleCloud, Spread};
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

#[test]
fn parallel_noise_depends_on_the_seed_only() {
    let sampler = SpreadSampler::new(&Spread::isotropic(0.001, 0.01), "test").unwrap();
    let start = vec![Pose::IDENTITY; 5000];
    let noisy = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut poses = start.clone();
        pool.install(|| sampler.perturb_all(&mut poses, Vec3::new(0.0, 0.0, 0.05), seed));
        poses
    };
    let one = noisy(1, 7);
    assert_eq!(one, noisy(3, 7), "the thread count changed the draws");
    assert_ne!(one, noisy(1, 8), "the seed changed nothing");
    // Every pose got its own draw: no two runs of the generator repeat each other.
    let distinct: std::collections::HashSet<[u32; 3]> = one
        .iter()
        .map(|p| p.translation.to_array().map(f32::to_bits))
        .collect();
    assert_eq!(distinct.len(), start.len());
    // x: 1 mm of position and 0.01 rad about y at the centroid's 5 cm lever.
    let spread = one.iter().map(|p| p.translation.x.powi(2)).sum::<f32>() / one.len() as f32;
    let expected = (1e-6f32 + (0.01f32 * 0.05).powi(2)).sqrt();
    assert!(
        (spread.sqrt() / expected - 1.0).abs() < 0.05,
        "σ {}",
        spread.sqrt()
    );
}
