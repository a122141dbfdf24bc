//! The embedding example's frame (`examples/embed_render/render/`, compiled in here by
//! `#[path]`) on the shared device, checked on its picture: the hand and the object are
//! drawn, the object where the estimate projects, every particle's marker exactly as bright
//! as its log-weight says (from an independent CPU weighing; the heaviest brighter than the
//! lightest), and the same frame is bit-identical when rendered again.
//!
//! The rendering stays in the example, included here by `#[path]`, rather than moving into a
//! library module: drawing is the host's job, not the library's (its API ends at the weigher
//! and its buffers), and the example is exactly the code a host would write; the test checks
//! that very code, not a copy.
//!
//! The scene: the bundled hand closed on the bottle (the simulation's power grasp, step 0),
//! the estimate at the truth, and 25 particles: the estimate shifted on a 5 x 5 grid across
//! the image (2.5 cm apart, so no two markers overlap and most shifts push the bottle into
//! the hand or away from its touching sensors: a wide range of log-weights).

#[path = "../../examples/embed_render/render/mod.rs"]
mod render;

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use inhand::sim::run::SimSetup;
use inhand::sim::SimConfig;
use inhand::weigh::fast_cpu::FastCpuWeigher;
use inhand::weigh::gpu::GpuWeigher;
use inhand::weigh::{Weigh, WeighInput, WeighOutput};
use inhand::Pose;

use render::camera::{grasp_view, Camera};
use render::picture::Picture;
use render::{marker_brightness, marker_colour, FrameInput, Renderer, Style};

use super::common::gpu;
use super::layout::{check, layouts, members};

const SIZE: (u32, u32) = (320, 240);

/// What every frame of the test shares.
struct Scene {
    setup: SimSetup,
    links: Vec<Pose>,
    active: Vec<bool>,
    estimate: Pose,
    particles: Vec<Pose>,
    camera: Camera,
}

fn scene() -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let setup = SimSetup::load(
        &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &root.join("assets/objects/bottle.obj"),
        SimConfig {
            seconds: 0.05,
            ..SimConfig::default()
        },
    )
    .expect("bundled grasp");
    let first = setup.truth.steps().next().unwrap().unwrap();
    let links = setup
        .hand
        .link_poses_world(&first.palm_world, &first.q)
        .unwrap();
    let active: Vec<bool> = setup
        .scene
        .sensor_sets()
        .iter()
        .map(|s| first.tactile.iter().any(|(n, on)| *on && *n == s.name))
        .collect();
    let camera = grasp_view(
        &setup.hand,
        &links,
        &setup.object,
        &first.object_world,
        &first.palm_world,
        SIZE,
    );
    let (right, up) = camera.image_axes();
    let mut particles = Vec::new();
    for row in -2..=2 {
        for col in -2..=2 {
            let shift = 0.025 * (col as f32 * right + row as f32 * up);
            particles.push(Pose::from_translation(shift) * first.object_world);
        }
    }
    Scene {
        links,
        active,
        estimate: first.object_world,
        particles,
        camera,
        setup,
    }
}

/// The object's colour family (orange: red well above green and blue).
fn is_object(p: [u8; 4]) -> bool {
    let [r, g, b, _] = p.map(|c| c as f32);
    r > 40.0 && r > 1.6 * g && r > 2.5 * b
}

/// The hand's colour family (blue-grey, lit).
fn is_hand(p: [u8; 4]) -> bool {
    let [r, g, b, _] = p.map(|c| c as i32);
    b > 50 && b >= r && (g - r).abs() < 30 && (b - r) < 40
}

/// Pixel bounds (min x, min y, max x, max y) of the pixels where `keep` holds.
fn bounds(
    picture: &Picture,
    keep: impl Fn([u8; 4]) -> bool,
) -> Option<(u32, u32, u32, u32, usize)> {
    let mut found: Option<(u32, u32, u32, u32, usize)> = None;
    for y in 0..picture.height {
        for x in 0..picture.width {
            if keep(picture.pixel(x, y)) {
                let (x0, y0, x1, y1, n) = found.unwrap_or((x, y, x, y, 0));
                found = Some((x0.min(x), y0.min(y), x1.max(x), y1.max(y), n + 1));
            }
        }
    }
    found
}

/// Projected pixel bounds of the object's vertices at `pose`, clipped to the image.
fn projected_bounds(scene: &Scene, pose: &Pose) -> (f32, f32, f32, f32) {
    let mut b = (
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    );
    for &v in &scene.setup.object.mesh.positions {
        let (x, y) = scene
            .camera
            .project(pose.transform_point(v))
            .expect("in front");
        b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
    }
    let (w, h) = (SIZE.0 as f32, SIZE.1 as f32);
    (b.0.max(0.0), b.1.max(0.0), b.2.min(w), b.3.min(h))
}

#[test]
fn host_frame_draws_the_weighed_cloud_from_the_weighers_buffers() {
    let Some(context) = gpu() else {
        return;
    };
    let scene = scene();
    let (device, queue) = (&context.device, &context.queue);
    let mut weigher = GpuWeigher::new(device, queue, scene.setup.scene.clone()).unwrap();
    let mut renderer = Renderer::new(
        device,
        queue,
        &weigher,
        &scene.setup.hand,
        &scene.setup.object,
        scene.camera,
    )
    .unwrap();
    let style = Style {
        marker_radius_px: 3.0,
        cloud_gain: 0.8,
        floor: 0.1,
    };
    let mut frame = |estimate: Pose, style: Style| {
        renderer
            .render(
                &mut weigher,
                &FrameInput {
                    particles: &scene.particles,
                    link_poses_world: &scene.links,
                    active_sensors: &scene.active,
                    estimate,
                    style,
                },
            )
            .unwrap()
    };
    let with_cloud = frame(scene.estimate, style);
    let without_cloud = frame(
        scene.estimate,
        Style {
            cloud_gain: 0.0,
            ..style
        },
    );
    // Towards the eye by 30 % of its distance: nothing in front of the object any more.
    let towards_eye = 0.3 * (scene.camera.eye - scene.estimate.translation);
    let closer = Pose::from_translation(towards_eye) * scene.estimate;
    let unoccluded = frame(
        closer,
        Style {
            cloud_gain: 0.0,
            ..style
        },
    );
    let again = frame(scene.estimate, style);

    // Not empty: the hand, the object and the cloud are all there.
    let hand_pixels = bounds(&with_cloud, is_hand).map_or(0, |b| b.4);
    let object_pixels = bounds(&with_cloud, is_object).map_or(0, |b| b.4);
    let total = (SIZE.0 * SIZE.1) as usize;
    println!("hand {hand_pixels} px, object {object_pixels} px of {total}");
    assert!(hand_pixels > total / 50, "hand: {hand_pixels} pixels");
    assert!(object_pixels > total / 50, "object: {object_pixels} pixels");
    assert_ne!(
        with_cloud.rgba, without_cloud.rgba,
        "the cloud changed nothing"
    );

    // The object where the estimate projects: in the grasp (partly hidden by the fingers)
    // every object pixel lies within the projected box; unoccluded, the drawn box IS the
    // projected box (within the 1-pixel antialiased rim) and the bottle fills most of it.
    let (px0, py0, px1, py1) = projected_bounds(&scene, &scene.estimate);
    let (x0, y0, x1, y1, _) = bounds(&with_cloud, is_object).unwrap();
    assert!(
        x0 as f32 >= px0 - 1.5 && y0 as f32 >= py0 - 1.5 && x1 as f32 <= px1 + 0.5 && y1 as f32 <= py1 + 0.5,
        "object pixels ({x0}, {y0})..({x1}, {y1}) outside the projection ({px0}, {py0})..({px1}, {py1})"
    );
    let (px0, py0, px1, py1) = projected_bounds(&scene, &closer);
    let (x0, y0, x1, y1, n) = bounds(&unoccluded, is_object).unwrap();
    println!("unoccluded object ({x0}, {y0})..({x1}, {y1}), projected ({px0:.1}, {py0:.1})..({px1:.1}, {py1:.1})");
    for (drawn, projected) in [
        (x0 as f32, px0),
        (y0 as f32, py0),
        (x1 as f32 + 1.0, px1),
        (y1 as f32 + 1.0, py1),
    ] {
        assert!(
            (drawn - projected).abs() <= 1.5,
            "drawn edge {drawn} vs projected {projected}"
        );
    }
    let box_area = (px1 - px0) * (py1 - py0);
    assert!(
        n as f32 >= 0.4 * box_area,
        "{n} object pixels in a {box_area} px box"
    );

    // Each marker's centre pixel is its colour laid over the frame without the cloud, at the
    // brightness its log-weight gives it, computed here from an independent CPU weighing of
    // the same particles. The brightness is read back from the picture: the b in [0, 1]
    // whose colour and opacity (`marker_colour`) turn the pixel without the cloud into the
    // pixel with it.
    let mut cpu = FastCpuWeigher::new(Arc::clone(&scene.setup.scene));
    let mut out = WeighOutput::default();
    cpu.weigh(
        &WeighInput {
            particles: &scene.particles,
            link_poses_world: &scene.links,
            active_sensors: &scene.active,
            set_sigmas: &[],
        },
        false,
        &mut out,
    )
    .unwrap();
    let max = out
        .log_weights
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, f32::max);
    let min = out
        .log_weights
        .iter()
        .copied()
        .fold(f32::INFINITY, f32::min);
    let centroid: Vec3 = scene.setup.object.centroid;
    let mut seen = Vec::new();
    for (particle, &log_weight) in scene.particles.iter().zip(&out.log_weights) {
        let (x, y) = scene
            .camera
            .project(particle.transform_point(centroid))
            .unwrap();
        assert!(x >= 0.0 && y >= 0.0 && x < SIZE.0 as f32 && y < SIZE.1 as f32);
        let (x, y) = (x as u32, y as u32);
        let (lit, dark) = (with_cloud.pixel(x, y), without_cloud.pixel(x, y));
        let predict = |b: f32| -> [f32; 3] {
            let (colour, alpha) = marker_colour(&style, b);
            std::array::from_fn(|c| 255.0 * colour[c] * alpha + (1.0 - alpha) * dark[c] as f32)
        };
        let miss = |b: f32| {
            let p = predict(b);
            (0..3)
                .map(|c| (p[c] - lit[c] as f32).abs())
                .fold(0.0, f32::max)
        };
        let read = (0..=1000)
            .map(|k| k as f32 / 1000.0)
            .min_by(|a, b| miss(*a).total_cmp(&miss(*b)))
            .unwrap();
        let expected = marker_brightness(&style, log_weight, (min, max));
        assert!(
            miss(expected) <= 2.0 && (read - expected).abs() <= 0.05,
            "marker at ({x}, {y}), log-weight {log_weight} (max {max}): pixel {lit:?} over \
             {dark:?} reads brightness {read}, expected {expected} ({:?})",
            predict(expected)
        );
        seen.push((log_weight, read));
    }
    let heaviest = seen.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let lightest = seen.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    println!(
        "log-weights {:.1} .. {:.1}; brightness read from the picture {} .. {}",
        lightest.0, heaviest.0, lightest.1, heaviest.1
    );
    assert!(
        heaviest.0 - lightest.0 > 100.0,
        "the test cloud has no weight range"
    );
    assert!(
        heaviest.1 > lightest.1 + 0.5,
        "heaviest marker {heaviest:?} not brighter than the lightest {lightest:?}"
    );

    // The same frame, rendered again after two others: bit-identical.
    assert!(
        with_cloud == again,
        "the same frame differs on a second run"
    );
}

#[test]
fn host_shader_structs_match_rust_layouts() {
    use render::uniforms::{FrameUniform, WeightRange};
    use std::mem::size_of;
    for source in [
        render::pipelines::SCENE_WGSL,
        render::pipelines::CLOUD_WGSL,
        render::weight_range::WEIGHT_RANGE_WGSL,
    ] {
        let all = layouts(source);
        check(
            &all,
            "FrameUniform",
            size_of::<FrameUniform>(),
            members!(FrameUniform: view_proj, eye, light, estimate, centroid, viewport, shading),
        );
        check(
            &all,
            "WeightRange",
            size_of::<WeightRange>(),
            members!(WeightRange: max_log_weight, min_log_weight, count, _pad),
        );
    }
}
