//! GPU-side timing stays optional: `PassTimer` refuses a device without `TIMESTAMP_QUERY`
//! (the shared test device has no features, and every other GPU test runs the weigher on
//! it), and on a device with it a timed recording gives the same log-weights as `weigh` and
//! a positive, bounded GPU time for the pair-distance pass.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::gpu::scenario::random_scenario;
use inhand::weigh::gpu::{GpuContext, GpuWeigher, PassTimer};
use inhand::weigh::{Weigh, WeighOutput, WeighScene};

use super::common::gpu;

#[test]
fn pass_timer_is_optional_and_times_each_pass() {
    let Some(shared) = gpu() else {
        return;
    };
    let timestamps = wgpu::Features::TIMESTAMP_QUERY;
    assert!(!shared.device.features().contains(timestamps));
    let refused = PassTimer::new(&shared.device, &shared.queue);
    let message = refused
        .err()
        .expect("a timer without the feature")
        .to_string();
    assert!(message.contains("TIMESTAMP_QUERY"), "{message}");

    let ctx = GpuContext::with_optional_features(timestamps).expect("device");
    if !ctx.device.features().contains(timestamps) {
        eprintln!(
            "\n*** NOT CHECKED: {} does not offer TIMESTAMP_QUERY (lavapipe does) ***\n",
            ctx.adapter_description()
        );
        return;
    }
    let hand = HandModel::load_urdf(
        Path::new("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let scenario = random_scenario(&hand, &object, &scene, 96, 4).unwrap();
    let mut weigher = GpuWeigher::new(&ctx.device, &ctx.queue, scene).unwrap();
    let mut untimed = WeighOutput::default();
    weigher
        .weigh(&scenario.input(), false, &mut untimed)
        .unwrap();

    let timer = PassTimer::new(&ctx.device, &ctx.queue).unwrap();
    weigher.upload(&scenario.input()).unwrap();
    let bytes = 96 * 4;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test log-weights"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    weigher.record_timed(&mut encoder, Some(&timer.timestamps()));
    timer.record_resolve(&mut encoder);
    encoder.copy_buffer_to_buffer(weigher.log_weight_buffer().unwrap(), 0, &staging, 0, bytes);
    ctx.queue.submit([encoder.finish()]);
    let times = timer.read(&ctx.device, Duration::from_secs(120)).unwrap();
    // The timer's wait covered the submission: the staging copy is done.
    let (sender, receiver) = std::sync::mpsc::channel();
    staging
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |r| sender.send(r).unwrap());
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    receiver.recv().unwrap().unwrap();
    let timed: Vec<f32> =
        bytemuck::cast_slice(&staging.slice(..).get_mapped_range().unwrap()).to_vec();
    assert_eq!(
        timed, untimed.log_weights,
        "timestamps changed the weighing"
    );
    println!(
        "{}: pair distances {:?}, particle weights {:?}",
        ctx.adapter_description(),
        times.pair_distance,
        times.particle_weight
    );
    assert!(times.pair_distance > Duration::ZERO, "{times:?}");
    assert!(
        times.pair_distance < Duration::from_secs(60)
            && times.particle_weight < Duration::from_secs(60),
        "{times:?}"
    );
}
