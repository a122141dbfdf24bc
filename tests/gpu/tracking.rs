//! The tracker on the GPU backend: the CPU tests' held-still convergence run, and the GPU and
//! CPU trajectories of a carry compared step by step.

#[path = "../cpu/filter_rig.rs"]
mod filter_rig;

use filter_rig::*;
use glam::Vec3;
use inhand::filter::particles::perturb_about;
use inhand::filter::{BackendChoice, Spread};
use inhand::Pose;

use super::common::gpu;

fn gpu_backend() -> Option<BackendChoice> {
    let context = gpu()?;
    Some(BackendChoice::Gpu {
        device: context.device.clone(),
        queue: context.queue.clone(),
    })
}

/// As `tracking_converges_while_fingers_close` in `tests/cpu/filter.rs`, weighed on the GPU:
/// from 10 mm / 10° to within 3 mm across the bottle axis.
#[test]
fn gpu_tracking_converges_while_fingers_close() {
    let Some(backend) = gpu_backend() else {
        return;
    };
    let rig = rig();
    let (_, truth, _, _) = grasp_setup(rig);
    let mut config = config_around(offset_guess(&truth), Spread::isotropic(0.006, 0.1), 500, 0);
    config.model = tight_model();
    let mut tracker = tracker_on(config, backend);
    assert!(
        tracker.backend_name().contains("gpu"),
        "{}",
        tracker.backend_name()
    );
    let (estimates, truth) = run_closing(&mut tracker, 10, 20);
    // The step's time: the weighing waited for the device, and only it did.
    let times = tracker.last_step_times();
    let weighing = times.phase(inhand::filter::Phase::Weighing);
    assert!(
        times.device_wait > std::time::Duration::ZERO && times.device_wait <= weighing,
        "{times:?}"
    );
    assert_eq!(times.host(), times.total() - times.device_wait);
    let last = estimates.last().unwrap();
    let (across, along, tilt) = errors(rig, &last.pose, &truth);
    println!("gpu final: across {across:.4} m, along {along:.4} m, tilt {tilt:.3} rad");
    assert!(across <= 0.003, "across-axis error {across} m");
    assert!(along <= 0.015, "along-axis drift {along} m");
    assert!(last.plausible && last.contacts >= 3);
}

/// GPU and CPU trajectories of a 10 cm carry agree within 0.5 mm at every step. The carry is
/// driven by the prediction (contacts at millimetres, far above the backends' 1e-5 m
/// distance agreement), so the two runs must follow the same path even though their
/// resampling may pick different particles.
#[test]
fn gpu_and_cpu_carry_trajectories_agree() {
    let Some(backend) = gpu_backend() else {
        return;
    };
    let rig = rig();
    let (palm0, object0, _, closed) = grasp_setup(rig);
    let guess = perturb_about(
        &object0,
        rig.object.centroid,
        [0.0005, -0.0005, 0.0005, 0.005, 0.0, 0.005],
    );
    let config = config_around(guess, Spread::isotropic(0.001, 0.02), 200, 5);
    let mut on_gpu = tracker_on(config.clone(), backend);
    let mut on_cpu = cpu_tracker(config);
    let direction = Vec3::new(0.3, 0.2, 0.93).normalize();
    let centre = |p: &Pose| p.transform_point(rig.object.centroid);
    let mut worst = 0.0f32;
    for k in 0..=20 {
        let shift = Pose::from_translation(direction * (0.005 * k as f32));
        let m = measure(
            rig,
            k as f64 * 0.05,
            &closed,
            &(shift * palm0),
            &(shift * object0),
        );
        let g = on_gpu.step(&m).expect("gpu step");
        let c = on_cpu.step(&m).expect("cpu step");
        worst = worst.max((centre(&g.pose) - centre(&c.pose)).length());
    }
    println!("gpu vs cpu carry: worst estimate difference {worst:.5} m");
    assert!(
        worst <= 0.0005,
        "GPU and CPU trajectories differ by {worst} m"
    );
}

/// The simulated power grasp with a 2° joint bias, tracked with joint-offset self-calibration
/// (computed on the CPU from the kept estimate's contacts) on both backends: the estimates
/// agree within 0.5 mm / 0.5° at every step, and the GPU run stays within 0.3° of the truth.
#[test]
fn gpu_self_calibrated_biased_grasp_matches_the_cpu() {
    use inhand::sim::run::{run_once, SimBackend, SimSetup};
    use inhand::sim::SimConfig;
    use std::path::Path;
    let Some(context) = gpu() else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let setup = SimSetup::load(
        &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &root.join("assets/objects/bottle.obj"),
        SimConfig {
            seconds: 1.0,
            particles: 40,
            joint_bias_deg: 2.0,
            ..SimConfig::default()
        },
    )
    .unwrap();
    let gpu_backend = SimBackend::Gpu {
        device: context.device.clone(),
        queue: context.queue.clone(),
    };
    let on_gpu = run_once(&setup, 0, &gpu_backend, &mut || {}).unwrap();
    let on_cpu = run_once(&setup, 0, &SimBackend::Cpu, &mut || {}).unwrap();
    assert_eq!(on_gpu.steps.len(), on_cpu.steps.len());
    for (g, c) in on_gpu.steps.iter().zip(&on_cpu.steps) {
        let apart = (g.estimate.translation - c.estimate.translation).length();
        let turn = g
            .estimate
            .rotation
            .angle_between(c.estimate.rotation)
            .to_degrees();
        assert!(
            apart < 5e-4 && turn < 0.5,
            "t = {}: {apart} m, {turn} deg",
            g.t
        );
    }
    println!(
        "gpu rms {} mm / {} deg, cpu {} mm / {} deg",
        on_gpu.figures.tracker.rms_position_mm,
        on_gpu.figures.tracker.rms_rotation_deg,
        on_cpu.figures.tracker.rms_position_mm,
        on_cpu.figures.tracker.rms_rotation_deg
    );
    assert!(on_gpu.figures.tracker.rms_rotation_deg < 0.3);
    assert_eq!(on_gpu.figures.flags.anomaly_steps, 0);
}
