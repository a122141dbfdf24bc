//! Criterion benchmark of the physics truth alone (no tracker): one 30 s `acquire` run
//! (settle, approach, close, lift, hold; 12,000 physics steps at 400 Hz, recorded at 20 Hz) on
//! the bundled hand and bottle and on the Allegro hand and the YCB mustard bottle. Groups
//! `physics/acquire_30s/<hand>+<object>`; 30 s divided by the time of one iteration is the
//! real-time factor (issue 13's target: at least 5). Ten samples each: a few minutes.
//!
//! Needs in Cargo.toml: `[[bench]] name = "physics" harness = false`.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::sim::physics::plan::Plan;
use inhand::sim::physics::record::simulate;
use inhand::sim::physics::world::SimWorld;
use inhand::sim::physics::{vision_guess, PhysicsScene};
use inhand::sim::run::SimSetup;
use inhand::sim::{Scenario, SimConfig, TactileMode};
use inhand::weigh::WeighScene;

const CASES: [(&str, &str, &str); 2] = [
    (
        "inhand_hand+bottle",
        "assets/hands/inhand_hand/inhand_hand.urdf",
        "assets/objects/bottle.obj",
    ),
    (
        "allegro+mustard",
        "assets/third_party/allegro_hand/allegro_hand_right.urdf",
        "assets/third_party/ycb/mustard_bottle.obj",
    ),
];

fn bench_physics(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("physics/acquire_30s");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(30));
    for (name, hand_path, object_path) in CASES {
        let hand = HandModel::load_urdf(&root.join(hand_path), &HandOptions::default())
            .expect("hand loads");
        let hand = SimSetup::with_tactile(hand, TactileMode::Skin).expect("skin sensors");
        let object = ObjectModel::load(&root.join(object_path), Vec3::ONE).expect("object");
        let config = SimConfig {
            scenario: Scenario::Acquire,
            seconds: 30.0,
            ..SimConfig::default()
        };
        let scene = Arc::new(WeighScene::new(&hand, &object, config.tracker.model).unwrap());
        let shared = PhysicsScene::new(&hand, &object, &scene, &config).unwrap();
        let physics = &config.physics;
        let guess = vision_guess(&shared.start, object.centroid, physics, 1);
        let plan = Plan::new(
            config.scenario,
            &physics.phases,
            &hand,
            &shared.grasps,
            &guess,
            physics.grip_torque_nm,
        )
        .unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut world = SimWorld::new(
                    &hand,
                    &shared.body,
                    &shared.start,
                    &plan.palm_pre,
                    &plan.q_open,
                    physics,
                    1.0,
                )
                .unwrap();
                simulate(
                    &hand,
                    &mut world,
                    &plan,
                    config.scenario,
                    physics,
                    config.steps(),
                    config.dt(),
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_physics);
criterion_main!(benches);
