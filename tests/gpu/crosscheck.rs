//! GPU tests: the GPU backend against the parry reference over >= 100,000 random pairs on
//! the bundled hand + bottle and on the third-party models in assets/third_party (Allegro with the YCB mustard bottle and
//! cracker box), penetrating poses included; a perturbed result is rejected; N = 1, N not a
//! multiple of the workgroup, N over several dispatches; outputs NaN-filled before dispatch;
//! the embedding path (host encoder, exposed buffers) gives what `weigh` gives.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::compare::{compare_pairs, Tolerance};
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::scenario::{random_scenario, Scenario};
use inhand::weigh::gpu::{GpuWeigher, GpuWeigherOptions};
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::{PairDistance, Weigh, WeighOutput, WeighScene};

use super::common::gpu;

const BUNDLED_HAND: &str = "assets/hands/inhand_hand/inhand_hand.urdf";
const BUNDLED_BOTTLE: &str = "assets/objects/bottle.obj";
const ALLEGRO: &str = "assets/third_party/allegro_hand/allegro_hand_right.urdf";
const MUSTARD: &str = "assets/third_party/ycb/mustard_bottle.obj";
const CRACKER: &str = "assets/third_party/ycb/cracker_box.obj";

struct Models {
    hand: HandModel,
    object: ObjectModel,
    scene: Arc<WeighScene>,
}

fn models(hand: &str, object: &str) -> Models {
    let hand = HandModel::load_urdf(Path::new(hand), &HandOptions::default()).expect("hand");
    let object = ObjectModel::load(Path::new(object), Vec3::ONE).expect("object");
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).expect("scene"));
    Models {
        hand,
        object,
        scene,
    }
}

fn weigh(backend: &mut dyn Weigh, scenario: &Scenario) -> WeighOutput {
    let mut out = WeighOutput::default();
    backend
        .weigh(&scenario.input(), true, &mut out)
        .expect("weigh");
    out
}

fn gpu_weigher(m: &Models, options: GpuWeigherOptions) -> Option<GpuWeigher> {
    let ctx = gpu()?;
    Some(
        GpuWeigher::with_options(&ctx.device, &ctx.queue, m.scene.clone(), options)
            .expect("gpu weigher"),
    )
}

/// GPU vs parry over at least `min_pairs` pairs; asserts the tolerances and that the inputs
/// really penetrate (deeper than d_max too) and really reach the far field.
fn crosscheck(hand: &str, object: &str, min_pairs: usize, seed: u64) {
    let Some(ctx) = gpu() else { return };
    let m = models(hand, object);
    let sets = m.scene.sets.len();
    let particles = min_pairs.div_ceil(sets);
    let scenario = random_scenario(&m.hand, &m.object, &m.scene, particles, seed).unwrap();
    let mut gpu_backend = GpuWeigher::new(&ctx.device, &ctx.queue, m.scene.clone()).unwrap();
    let t = std::time::Instant::now();
    let on_gpu = weigh(&mut gpu_backend, &scenario);
    let gpu_s = t.elapsed().as_secs_f64();
    let mut parry = ParryWeigher::new(m.scene.clone(), &m.object).unwrap();
    let t = std::time::Instant::now();
    let on_parry = weigh(&mut parry, &scenario);
    let parry_s = t.elapsed().as_secs_f64();
    let c = compare_pairs(&on_gpu, &on_parry, &Tolerance::default());
    eprintln!(
        "{hand} + {object}: {} (gpu {gpu_s:.2} s, parry {parry_s:.2} s)",
        c.summary()
    );
    assert!(c.pairs >= min_pairs, "only {} pairs", c.pairs);
    assert!(c.passed(), "GPU vs parry on {object}: {}", c.summary());
    let d_max = m.scene.params.d_max;
    let negative = on_parry.pairs.iter().filter(|p| p.distance < 0.0).count();
    let deep = on_parry
        .pairs
        .iter()
        .filter(|p| p.distance < -d_max)
        .count();
    let far = on_parry
        .pairs
        .iter()
        .filter(|p| p.sample_index == PairDistance::NO_SAMPLE)
        .count();
    let penetrating_particles = on_parry
        .pairs
        .chunks(sets)
        .filter(|ps| ps.iter().any(|p| p.distance < 0.0))
        .count();
    eprintln!(
        "  {negative} penetrating pairs ({deep} deeper than d_max), {far} at the cutoff, \
         {penetrating_particles}/{particles} particles with a penetrating link"
    );
    assert!(deep > 100, "too few pairs deeper than d_max: {deep}");
    assert!(far > c.pairs / 10, "too few far pairs: {far}");
    assert!(
        penetrating_particles * 10 >= particles * 4,
        "{penetrating_particles} of {particles}"
    );
}

#[test]
fn bundled_hand_and_bottle_match_parry() {
    crosscheck(BUNDLED_HAND, BUNDLED_BOTTLE, 100_000, 11);
}

#[test]
fn allegro_and_mustard_bottle_match_parry() {
    crosscheck(ALLEGRO, MUSTARD, 100_000, 12);
}

#[test]
fn allegro_and_cracker_box_match_parry() {
    crosscheck(ALLEGRO, CRACKER, 100_000, 13);
}

#[test]
fn perturbed_gpu_results_are_rejected() {
    let Some(_) = gpu() else { return };
    let m = models(BUNDLED_HAND, BUNDLED_BOTTLE);
    let scenario = random_scenario(&m.hand, &m.object, &m.scene, 300, 5).unwrap();
    let on_gpu = weigh(
        &mut gpu_weigher(&m, GpuWeigherOptions::default()).unwrap(),
        &scenario,
    );
    let on_cpu = weigh(&mut FastCpuWeigher::new(m.scene.clone()), &scenario);
    let tol = Tolerance::default();
    assert!(compare_pairs(&on_gpu, &on_cpu, &tol).passed());

    let i = on_gpu
        .pairs
        .iter()
        .position(|p| p.distance.abs() > 1e-3)
        .expect("a pair clear of the surface");
    let mut shifted = on_gpu.clone();
    shifted.pairs[i].distance += 2e-5;
    assert!(
        !compare_pairs(&shifted, &on_cpu, &tol).passed(),
        "a 20 µm error passed"
    );
    let mut flipped = on_gpu.clone();
    flipped.pairs[i].distance = -flipped.pairs[i].distance;
    let c = compare_pairs(&flipped, &on_cpu, &tol);
    assert!(
        c.sign_mismatches == 1 && !c.passed(),
        "a flipped sign passed: {}",
        c.summary()
    );
    let mut weighted = on_gpu.clone();
    let w = &mut weighted.log_weights[0];
    *w += 1e-3 * w.abs().max(1.0);
    assert!(
        !compare_pairs(&weighted, &on_cpu, &tol).passed(),
        "a log-weight error passed"
    );
    let mut unwritten = on_gpu.clone();
    unwritten.pairs[i].distance = f32::NAN;
    assert!(
        !compare_pairs(&unwritten, &on_cpu, &tol).passed(),
        "a NaN pair passed"
    );
}

#[test]
fn odd_particle_counts_and_several_dispatches_match_the_cpu() {
    let Some(_) = gpu() else { return };
    let m = models(BUNDLED_HAND, BUNDLED_BOTTLE);
    let mut single = gpu_weigher(&m, GpuWeigherOptions::default()).unwrap();
    let options = GpuWeigherOptions {
        max_particles_per_dispatch: Some(64),
        ..Default::default()
    };
    let mut chunked = gpu_weigher(&m, options).unwrap();
    assert_eq!(chunked.particles_per_dispatch(), 64);
    let mut cpu = FastCpuWeigher::new(m.scene.clone());
    // Shrinking and growing N on the same weighers reuses and regrows their buffers.
    for (n, seed) in [(1, 1), (67, 2), (200, 3), (1, 4), (513, 5)] {
        let scenario = random_scenario(&m.hand, &m.object, &m.scene, n, seed).unwrap();
        let a = weigh(&mut single, &scenario);
        let b = weigh(&mut chunked, &scenario);
        assert_eq!(chunked.dispatch_count(), (n as u32).div_ceil(64));
        assert_eq!(a.log_weights.len(), n);
        assert_eq!(a.pairs.len(), n * m.scene.sets.len());
        // Chunking changes only which dispatch computes a pair, never its value.
        assert_eq!(a.pairs, b.pairs, "N = {n}: chunked pairs differ");
        assert_eq!(
            a.log_weights, b.log_weights,
            "N = {n}: chunked log-weights differ"
        );
        let c = compare_pairs(&a, &weigh(&mut cpu, &scenario), &Tolerance::default());
        assert!(c.passed(), "N = {n}: {}", c.summary());
    }
}

/// Copies `bytes` of `buffer` into a mappable buffer and reads them.
fn read_buffer(buffer: &wgpu::Buffer, bytes: u64) -> Vec<u8> {
    let ctx = gpu().unwrap();
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
    ctx.queue.submit([encoder.finish()]);
    let (sender, receiver) = std::sync::mpsc::channel();
    staging
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |r| sender.send(r).unwrap());
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    // Tests run in parallel on one device: another thread's poll may deliver our callback
    // just after our wait returned, so wait for the callback itself (polling meanwhile).
    loop {
        match receiver.recv_timeout(std::time::Duration::from_millis(1)) {
            Ok(result) => break result.expect("map"),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                let _ = ctx.device.poll(wgpu::PollType::Poll);
            }
            Err(e) => panic!("map callback dropped: {e}"),
        }
    }
    let data = staging
        .slice(..)
        .get_mapped_range()
        .expect("mapped")
        .to_vec();
    staging.unmap();
    data
}

#[test]
fn outputs_are_nan_filled_before_dispatch_and_then_all_written() {
    let Some(ctx) = gpu() else { return };
    let m = models(BUNDLED_HAND, BUNDLED_BOTTLE);
    let mut weigher = gpu_weigher(&m, GpuWeigherOptions::default()).unwrap();
    let n = 130;
    let pair_bytes = (n * m.scene.sets.len() * 8) as u64;
    let scenario = random_scenario(&m.hand, &m.object, &m.scene, n, 9).unwrap();
    // A first weighing leaves finite values behind ...
    let first = weigh(&mut weigher, &scenario);
    assert!(first.pairs.iter().all(|p| p.distance.is_finite()));
    // ... which the fill alone overwrites with NaN, everywhere a pass will write.
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    weigher.record_nan_fill(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let pairs: Vec<PairDistance> =
        bytemuck::cast_slice(&read_buffer(weigher.pair_buffer().unwrap(), pair_bytes)).to_vec();
    assert!(pairs
        .iter()
        .all(|p| p.distance.is_nan() && p.sample_index != PairDistance::NO_SAMPLE));
    let weights: Vec<f32> = bytemuck::cast_slice(&read_buffer(
        weigher.log_weight_buffer().unwrap(),
        n as u64 * 4,
    ))
    .to_vec();
    assert!(weights.iter().all(|w| w.is_nan()));
    // The embedding path: upload + record into the host's encoder, read the exposed buffers.
    weigher.upload(&scenario.input()).unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    weigher.record(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let pairs: Vec<PairDistance> =
        bytemuck::cast_slice(&read_buffer(weigher.pair_buffer().unwrap(), pair_bytes)).to_vec();
    let weights: Vec<f32> = bytemuck::cast_slice(&read_buffer(
        weigher.log_weight_buffer().unwrap(),
        n as u64 * 4,
    ))
    .to_vec();
    assert_eq!(pairs, first.pairs, "record() and weigh() disagree");
    assert_eq!(weights, first.log_weights);
    let particles: Vec<inhand::pose::GpuPose> = bytemuck::cast_slice(&read_buffer(
        weigher.particle_buffer().unwrap(),
        n as u64 * 32,
    ))
    .to_vec();
    assert_eq!(particles[n - 1], scenario.particles[n - 1].to_gpu());
}

#[test]
fn bad_inputs_are_errors() {
    let Some(_) = gpu() else { return };
    let m = models(BUNDLED_HAND, BUNDLED_BOTTLE);
    let mut weigher = gpu_weigher(&m, GpuWeigherOptions::default()).unwrap();
    let scenario = random_scenario(&m.hand, &m.object, &m.scene, 3, 1).unwrap();
    let mut out = WeighOutput::default();
    let mut input = scenario.input();
    input.particles = &[];
    assert!(
        weigher.weigh(&input, false, &mut out).is_err(),
        "zero particles accepted"
    );
    let mut input = scenario.input();
    input.link_poses_world = &scenario.link_poses_world[1..];
    let err = weigher.weigh(&input, false, &mut out).unwrap_err();
    assert!(err.to_string().contains("link_poses_world"), "{err}");
    let mut bad = scenario.particles.clone();
    bad[2].translation.x = f32::NAN;
    let mut input = scenario.input();
    input.particles = &bad;
    let err = weigher.weigh(&input, false, &mut out).unwrap_err();
    assert!(err.to_string().contains("particles[2]"), "{err}");
    // The weigher still works after refusing.
    weigher.weigh(&scenario.input(), false, &mut out).unwrap();
    assert_eq!(out.log_weights.len(), 3);
    assert!(out.pairs.is_empty());
}

/// A BVH that is a chain `levels` inner nodes deep, every box containing everything, so the
/// traversal keeps one sibling leaf per level on its stack. Its triangles are 1 m away.
fn chain_scene(levels: u32) -> Arc<WeighScene> {
    use inhand::distance::{BvhNode, DistanceField, GridHeader, TriangleRecord};
    use inhand::weigh::{SampleSet, SetKind};
    let (lo, hi) = ([-2.0f32; 3], [2.0f32; 3]);
    // Inner node of level i at `inner`, its children at 2i + 1 (the next inner node: boxes
    // tie, so it is the nearer and popped first) and 2i + 2 (a leaf left on the stack).
    let mut nodes = vec![BvhNode::default(); (2 * levels + 1) as usize];
    let mut inner = 0u32;
    for i in 0..levels {
        let first = 2 * i + 1;
        nodes[inner as usize] = BvhNode {
            min: lo,
            first,
            max: hi,
            count: 0,
        };
        nodes[(first + 1) as usize] = BvhNode {
            min: lo,
            first: i,
            max: hi,
            count: 1,
        };
        inner = first;
    }
    nodes[inner as usize] = BvhNode {
        min: lo,
        first: levels,
        max: hi,
        count: 1,
    };
    let n = [0.0, 0.0, 1.0, 0.0];
    let triangle = TriangleRecord {
        a: [1.0, 0.0, 0.0, 0.0],
        b: [1.1, 0.0, 0.0, 0.0],
        c: [1.0, 0.1, 0.0, 0.0],
        normal_face: n,
        normal_ab: n,
        normal_bc: n,
        normal_ca: n,
        normal_a: n,
        normal_b: n,
        normal_c: n,
    };
    let field = DistanceField {
        nodes,
        triangles: vec![triangle; levels as usize + 1],
        // A grid far away: every query point is outside it and bounded by the object box.
        grid: GridHeader {
            origin: [10.0; 3],
            cell: 0.01,
            dims: [2; 3],
            _pad: 0,
        },
        grid_values: vec![0.0; 8],
        aabb_min: Vec3::splat(-0.01),
        aabb_max: Vec3::splat(0.01),
        // Deliberately understated so the weigher accepts it: this test reaches the shader's
        // own guard, which a real field never does (the build refuses depth > MAX_STACK - 1).
        depth: 1,
    };
    let set = SampleSet::new("probe", SetKind::Link, 0, vec![Vec3::ZERO]).unwrap();
    Arc::new(WeighScene {
        field,
        sets: vec![set],
        params: ModelParams::default(),
        link_count: 1,
    })
}

#[test]
fn traversal_stack_overflow_is_an_error() {
    let Some(ctx) = gpu() else { return };
    let particles = [inhand::Pose::from_translation(Vec3::new(-0.015, 0.0, 0.0))];
    let links = [inhand::Pose::IDENTITY];
    let input = inhand::weigh::WeighInput {
        particles: &particles,
        link_poses_world: &links,
        active_sensors: &[],
        set_sigmas: &[],
    };
    let mut out = WeighOutput::default();
    // 20 levels fit the 32-entry stack: nothing within reach, the cutoff comes back.
    let mut shallow = GpuWeigher::new(&ctx.device, &ctx.queue, chain_scene(20)).unwrap();
    shallow.weigh(&input, true, &mut out).unwrap();
    assert_eq!(
        out.pairs[0],
        PairDistance {
            distance: 0.012,
            sample_index: PairDistance::NO_SAMPLE
        }
    );
    // 40 levels overflow it: an error, not a silently truncated search.
    let mut deep = GpuWeigher::new(&ctx.device, &ctx.queue, chain_scene(40)).unwrap();
    let err = deep.weigh(&input, true, &mut out).unwrap_err();
    assert!(
        matches!(err, inhand::Error::Gpu(_)) && err.to_string().contains("overflow"),
        "{err}"
    );
}
