//! `embed_render`: a headless host application that owns its wgpu device, builds the
//! tracker's GPU weigher on it and, every frame, records into ONE command encoder the
//! weighing passes and its own passes that draw the hand's links at their poses, the object
//! at the estimate and the particle cloud, brightness from the weigher's log-weights, read
//! on the GPU straight from the weigher's buffers (no readback, no copy between the weighing
//! and the drawing). It writes PNG frames of a simulated grasp.
//!
//! ```sh
//! cargo run --release --example embed_render -- --out frame.png [--particles N] [--frames K]
//! ```
//!
//! With `--frames K > 1` it writes `frame_000.png` .. and `frame.apng` (animated, looping).
//! The tracker itself steps on the CPU backend by default (`--tracker-backend gpu` runs it on
//! the same device); the frame's weighing is always the host's own `GpuWeigher`, over the
//! cloud the tracker carries into each measurement, against that measurement, before the
//! tracker steps on it. Each frame prints its wall time (upload, one submission holding the
//! weighing, the reduction, the drawing and the picture's copy, and the wait for the
//! picture), the GPU time of each pass where the adapter has `TIMESTAMP_QUERY`, and the
//! tracker's step time.

mod grasp;
mod output;
mod render;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use inhand::filter::BackendChoice;
use inhand::sim::{Scenario, SimConfig};
use inhand::weigh::gpu::GpuWeigher;

use grasp::SimulatedGrasp;
use render::{FrameInput, Renderer, Style};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Command line of the example.
#[derive(Parser)]
#[command(about = "Draws a tracked grasp from the GPU weigher's own buffers into PNG frames")]
struct Args {
    /// Output PNG (with --frames > 1: the stem numbered, plus an animated .apng).
    #[arg(long)]
    out: PathBuf,
    /// Particles of the tracker (and of the cloud drawn).
    #[arg(long, default_value_t = 10_000)]
    particles: usize,
    /// Frames to render.
    #[arg(long, default_value_t = 1)]
    frames: usize,
    /// Tracker steps (20 Hz measurements) per frame.
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Image width x height, pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    size: (u32, u32),
    /// URDF of the hand.
    #[arg(long, default_value = "assets/hands/inhand_hand/inhand_hand.urdf")]
    hand: PathBuf,
    /// Object mesh.
    #[arg(long, default_value = "assets/objects/bottle.obj")]
    object: PathBuf,
    /// The simulated experiment.
    #[arg(long, value_enum, default_value = "power-grasp")]
    scenario: Scenario,
    /// Initial guess position error, millimetres (the cloud starts this wide).
    #[arg(long, default_value_t = 10.0)]
    init_error_mm: f32,
    /// Initial guess rotation error, degrees.
    #[arg(long, default_value_t = 10.0)]
    init_error_deg: f32,
    /// Master seed of the simulation.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the tracker weighs: cpu (fast CPU backend) or gpu (the host's device).
    #[arg(long, default_value = "cpu", value_parser = ["cpu", "gpu"])]
    tracker_backend: String,
}

fn parse_size(text: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = text
        .split_once('x')
        .ok_or_else(|| format!("'{text}': expected WIDTHxHEIGHT, e.g. 640x480"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (16..=8192).contains(v))
    };
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(format!(
            "'{text}': width and height must be 16..8192 pixels"
        )),
    }
}

/// The host's device: its own instance, adapter and device; `TIMESTAMP_QUERY` where the
/// adapter offers it (for the frame's GPU times), nothing else.
fn host_device() -> Result<(wgpu::Device, wgpu::Queue, String)> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("embed_render host"),
        required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    Ok((device, queue, format!("{} ({:?})", info.name, info.backend)))
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.frames == 0 || args.every == 0 || args.particles == 0 {
        return Err("--frames, --every and --particles must be at least 1".into());
    }
    let (device, queue, adapter) = host_device()?;
    let rate_hz = 20.0;
    let config = SimConfig {
        scenario: args.scenario,
        particles: args.particles,
        seconds: ((args.frames - 1) * args.every).max(1) as f32 / rate_hz,
        rate_hz,
        init_error_mm: args.init_error_mm,
        init_error_deg: args.init_error_deg,
        seed: args.seed,
        ..SimConfig::default()
    };
    let backend = match args.tracker_backend.as_str() {
        "gpu" => BackendChoice::Gpu {
            device: device.clone(),
            queue: queue.clone(),
        },
        _ => BackendChoice::Cpu,
    };
    let mut grasp = SimulatedGrasp::new(&args.hand, &args.object, config, backend)?;
    // The host's weigher, on the host's device, for the tracker's own scene.
    let mut weigher = GpuWeigher::new(&device, &queue, grasp.tracker.scene().clone())?;
    let first = &grasp.truth[0];
    let camera = render::camera::grasp_view(
        &grasp.setup.hand,
        &grasp
            .setup
            .hand
            .link_poses_world(&first.palm_world, &first.q)?,
        &grasp.setup.object,
        &first.object_world,
        &first.palm_world,
        args.size,
    );
    let mut renderer = Renderer::new(
        &device,
        &queue,
        &weigher,
        &grasp.setup.hand,
        &grasp.setup.object,
        camera,
    )?;
    println!(
        "adapter: {adapter}; {} particles, {} sets; tracker on {}",
        args.particles,
        grasp.setup.scene.sets.len(),
        grasp.tracker.backend_name()
    );
    let style = Style::for_particles(args.particles);
    let mut pictures = Vec::new();
    let mut frame_ms = Vec::new();
    for frame in 0..args.frames {
        // The frame shows the cloud the tracker carries into this measurement, weighed
        // against it on the GPU (the weighing the tracker's own step is about to do, less its
        // prediction), and the estimate kept so far; then the tracker steps `every` times.
        let truth = &grasp.truth[grasp.next_step()];
        let (t, true_pose) = (truth.t, truth.object_world);
        let measured = grasp.measure()?;
        let start = Instant::now();
        let picture = renderer.render(
            &mut weigher,
            &FrameInput {
                particles: grasp.tracker.particles(),
                link_poses_world: &measured.link_poses_world,
                active_sensors: &measured.active_sensors,
                estimate: grasp.tracker.estimate_pose(),
                style,
            },
        )?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        frame_ms.push(ms);
        let path = if args.frames == 1 {
            args.out.clone()
        } else {
            output::numbered(&args.out, frame)
        };
        output::write_png(&path, &picture)?;
        let error_mm =
            (grasp.tracker.estimate_pose().translation - true_pose.translation).length() * 1e3;
        let start = Instant::now();
        let mut stepped = 0;
        while stepped < args.every && grasp.step()?.is_some() {
            stepped += 1;
        }
        let step_ms = start.elapsed().as_secs_f64() * 1e3 / stepped.max(1) as f64;
        let gpu = match renderer.last_gpu_times() {
            Some(g) => format!(
                " [GPU: pairs {:.1} + weights {:.1} + reduce {:.1} + draw {:.1} ms]",
                g.weigh.pair_distance.as_secs_f64() * 1e3,
                g.weigh.particle_weight.as_secs_f64() * 1e3,
                g.reduce.as_secs_f64() * 1e3,
                g.draw.as_secs_f64() * 1e3
            ),
            None => " [no GPU times: the adapter lacks TIMESTAMP_QUERY]".to_owned(),
        };
        println!(
            "frame {frame:>3}  t = {t:.2} s  frame {ms:>8.1} ms{gpu}  estimate {error_mm:.2} mm \
             off; tracker step {step_ms:.1} ms  -> {}",
            path.display()
        );
        pictures.push(picture);
        if stepped < args.every {
            break;
        }
    }
    if pictures.len() > 1 {
        let path = args.out.with_extension("apng");
        output::write_apng(&path, &pictures, (50 * args.every).min(1000) as u16)?;
        println!("animation: {} ({} frames)", path.display(), pictures.len());
    }
    // The host's passes alone, over the buffers the last frame left (no weighing).
    let start = Instant::now();
    renderer.redraw(&weigher, grasp.tracker.estimate_pose(), style)?;
    let redraw_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut sorted = frame_ms.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "frame time ({} particles, {}x{}, {adapter}): first {:.1} ms, median {:.1} ms, max \
         {:.1} ms; the host's passes alone (reduce + draw + picture, no weighing) {redraw_ms:.1} ms",
        args.particles,
        args.size.0,
        args.size.1,
        frame_ms[0],
        sorted[sorted.len() / 2],
        sorted[sorted.len() - 1]
    );
    Ok(())
}
