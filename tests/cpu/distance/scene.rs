//! `WeighScene` construction from a real hand, per-step input validation, the log-weight
//! formula, inactive sensors and determinism of the fast backend.

use std::path::Path;

use glam::{Quat, Vec3};
use inhand::hand::{HandModel, HandOptions};
use inhand::model::{link_term, sensor_term};
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::{PairDistance, SetKind, Weigh, WeighInput, WeighOutput};
use inhand::{Error, Pose};

use super::crosscheck::setup;
use super::{BUNDLED_BOTTLE, BUNDLED_HAND};

#[test]
fn scene_sets_follow_the_hand() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 1, 51);
    let hand = HandModel::load_urdf(Path::new(BUNDLED_HAND), &HandOptions::default()).unwrap();
    let scene = &s.scene;
    let with_geometry: Vec<usize> = (0..hand.links.len())
        .filter(|&l| hand.links[l].geometry.is_some())
        .collect();
    assert_eq!(scene.link_sets().len(), with_geometry.len());
    assert_eq!(scene.sensor_sets().len(), hand.sensors.len());
    assert_eq!(scene.sensor_count(), hand.sensors.len());
    assert!(!hand.sensors.is_empty());
    assert_eq!(scene.link_count, hand.links.len());
    for (set, &l) in scene.link_sets().iter().zip(&with_geometry) {
        assert_eq!(
            (set.kind, set.link, set.name.as_str()),
            (SetKind::Link, l, hand.links[l].name.as_str())
        );
        assert_eq!(set.points, hand.links[l].geometry.as_ref().unwrap().samples);
    }
    for (set, sensor) in scene.sensor_sets().iter().zip(&hand.sensors) {
        assert_eq!(
            (set.kind, set.link, &set.points),
            (SetKind::Sensor, sensor.link, &sensor.points)
        );
    }
    for set in &scene.sets {
        assert!(
            set.points
                .iter()
                .all(|p| p.distance(set.centre) <= set.radius),
            "{}",
            set.name
        );
    }
}

#[test]
fn check_input_names_the_field() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 4, 52);
    let mut w = FastCpuWeigher::new(s.scene.clone());
    let mut out = WeighOutput::default();
    let expect = |input: WeighInput<'_>, w: &mut FastCpuWeigher, field: &str| match w.weigh(
        &input,
        false,
        &mut WeighOutput::default(),
    ) {
        Err(Error::InvalidInput { field: f, reason }) => assert_eq!(f, field, "{reason}"),
        other => panic!("{field}: {other:?}"),
    };
    let good = s.input();
    w.weigh(&good, false, &mut out).unwrap();
    expect(
        WeighInput {
            particles: &[],
            ..good
        },
        &mut w,
        "particles",
    );
    expect(
        WeighInput {
            link_poses_world: &s.link_poses[1..],
            ..good
        },
        &mut w,
        "link_poses_world",
    );
    expect(
        WeighInput {
            active_sensors: &s.active[1..],
            set_sigmas: &[],
            ..good
        },
        &mut w,
        "active_sensors",
    );
    let mut bad = s.particles.clone();
    bad[2].translation.y = f32::NAN;
    expect(
        WeighInput {
            particles: &bad,
            ..good
        },
        &mut w,
        "particles[2]",
    );
    let mut bad = s.link_poses.clone();
    bad[1].rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
    expect(
        WeighInput {
            link_poses_world: &bad,
            ..good
        },
        &mut w,
        "link_poses_world[1]",
    );
}

#[test]
fn log_weights_pairs_and_inactive_sensors() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 300, 53);
    let scene = &s.scene;
    let mut w = FastCpuWeigher::new(scene.clone());
    let mut with_pairs = WeighOutput::default();
    w.weigh(&s.input(), true, &mut with_pairs).unwrap();
    let sets = scene.sets.len();
    assert_eq!(with_pairs.pairs.len(), 300 * sets);
    let links = scene.link_sets().len();
    let p = &scene.params;
    for (i, pairs) in with_pairs.pairs.chunks(sets).enumerate() {
        // The formula, spelt out.
        let mut want = 0.0f32;
        for pair in &pairs[..links] {
            want += link_term(pair.distance, p);
        }
        for (k, pair) in pairs[links..].iter().enumerate() {
            if s.active[k] {
                want += sensor_term(pair.distance, p);
            } else {
                assert_eq!(
                    *pair,
                    PairDistance {
                        distance: p.d_max,
                        sample_index: PairDistance::NO_SAMPLE
                    }
                );
            }
            assert!(pair.distance <= p.d_max);
        }
        assert_eq!(with_pairs.log_weights[i], want, "particle {i}");
        assert_eq!(scene.log_weight(pairs, &s.active), want);
    }
    // Without pairs: the same weights, no pairs.
    let mut plain = WeighOutput {
        pairs: vec![PairDistance::default(); 7],
        ..Default::default()
    };
    w.weigh(&s.input(), false, &mut plain).unwrap();
    assert!(plain.pairs.is_empty());
    assert_eq!(plain.log_weights, with_pairs.log_weights);
    // Some particles really are penalised, some are not: the weights discriminate.
    let spread = with_pairs
        .log_weights
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    assert!(spread.1 > spread.0 + 10.0, "{spread:?}");
}

#[test]
fn fast_cpu_is_deterministic_across_thread_counts() {
    let s = setup(BUNDLED_HAND, BUNDLED_BOTTLE, 500, 54);
    let mut w = FastCpuWeigher::new(s.scene.clone());
    let mut a = WeighOutput::default();
    w.weigh(&s.input(), true, &mut a).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut b = WeighOutput::default();
    one.install(|| w.weigh(&s.input(), true, &mut b)).unwrap();
    let bits =
        |o: &WeighOutput| -> Vec<u32> { o.log_weights.iter().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.pairs, b.pairs);
    // And the input matters: moving the object changes the weights.
    let moved: Vec<Pose> = s
        .particles
        .iter()
        .map(|p| Pose::new(p.rotation, p.translation + Vec3::Z * 0.01))
        .collect();
    let mut c = WeighOutput::default();
    w.weigh(
        &WeighInput {
            particles: &moved,
            ..s.input()
        },
        false,
        &mut c,
    )
    .unwrap();
    assert_ne!(bits(&a), bits(&c));
}
