//! `inhand adapter`: prints the GPU adapter the library would use (CI logs it), or fails.

use std::process::ExitCode;

use inhand::weigh::gpu::GpuContext;

/// Arguments of `inhand adapter` (none: the backend comes from `WGPU_BACKEND`).
#[derive(clap::Args)]
pub struct Args {}

/// Creates the default device and prints its adapter, driver and the limits we depend on.
pub fn run(_args: Args) -> inhand::Result<ExitCode> {
    let context = GpuContext::new_default()?;
    let info = &context.adapter_info;
    let limits = context.device.limits();
    println!("adapter: {}", context.adapter_description());
    println!("driver: {} {}", info.driver, info.driver_info);
    println!(
        "limits: max_storage_buffer_binding_size {} B, max_compute_workgroups_per_dimension {}, \
         max_compute_invocations_per_workgroup {}",
        limits.max_storage_buffer_binding_size,
        limits.max_compute_workgroups_per_dimension,
        limits.max_compute_invocations_per_workgroup
    );
    Ok(ExitCode::SUCCESS)
}
