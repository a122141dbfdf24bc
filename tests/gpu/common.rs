//! The shared GPU device for all GPU tests: created once (OnceLock), or a loud skip.
//!
//! Without an adapter the tests print "SKIPPED: no GPU adapter" and return, unless
//! `INHAND_REQUIRE_GPU=1`, which makes it a failure (CI sets it).

use std::sync::OnceLock;

use inhand::weigh::gpu::GpuContext;

static CONTEXT: OnceLock<Option<GpuContext>> = OnceLock::new();

/// The shared device, or `None` (after a loud message) when there is no adapter and a GPU
/// is not required.
pub fn gpu() -> Option<&'static GpuContext> {
    CONTEXT
        .get_or_init(|| match GpuContext::new_default() {
            Ok(context) => {
                assert_gpu_adapter(&context.adapter_info);
                eprintln!("GPU tests on {}", context.adapter_description());
                Some(context)
            }
            Err(err) => {
                if std::env::var("INHAND_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                    panic!("INHAND_REQUIRE_GPU=1 but no GPU adapter: {err}");
                }
                eprintln!("\n*** SKIPPED: no GPU adapter ({err}) ***\n");
                None
            }
        })
        .as_ref()
}

/// The adapter must be a wgpu device: a real GPU, or lavapipe (a Vulkan device of type
/// Cpu named "llvmpipe"), which runs the same shaders. Anything else of type Cpu or Other
/// could be a path that does not execute our WGSL at all.
pub fn assert_gpu_adapter(info: &wgpu::AdapterInfo) {
    let is_lavapipe =
        info.device_type == wgpu::DeviceType::Cpu && info.name.to_lowercase().contains("llvmpipe");
    let is_gpu = matches!(
        info.device_type,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    );
    assert!(
        is_gpu || is_lavapipe,
        "adapter '{}' ({:?}, {:?}) is neither a GPU nor lavapipe",
        info.name,
        info.device_type,
        info.backend
    );
}
