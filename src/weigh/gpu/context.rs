//! A convenience for callers without a device of their own (CLI, tests, benches): creates an
//! instance, adapter, device and queue. The weigher itself never creates a device.

use crate::{Error, Result};

/// A device and queue created by [`GpuContext::new_default`].
pub struct GpuContext {
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says about itself (name, backend, device type).
    pub adapter_info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// The default adapter of the backends selected by `WGPU_BACKEND` (all if unset), with
    /// default features (none) and the adapter's own limits, so large storage bindings work.
    /// Errors when there is no adapter or the device request fails.
    pub fn new_default() -> Result<Self> {
        Self::with_optional_features(wgpu::Features::empty())
    }

    /// As [`new_default`](Self::new_default), but also requesting those of `wanted` that the
    /// adapter offers (e.g. `Features::TIMESTAMP_QUERY` for [`super::PassTimer`]); the
    /// device's `features()` say which were granted. Never fails for a missing feature.
    pub fn with_optional_features(wanted: wgpu::Features) -> Result<Self> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("no GPU adapter: {e}")))?;
        let adapter_info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("inhand"),
            required_features: adapter.features() & wanted,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| {
            Error::Gpu(format!(
                "device request on '{}' failed: {e}",
                adapter_info.name
            ))
        })?;
        Ok(Self {
            device,
            queue,
            adapter_info,
        })
    }

    /// "name (backend, device type)", e.g. "llvmpipe (LLVM 15.0.7, 256 bits) (Vulkan, Cpu)".
    pub fn adapter_description(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.adapter_info.name, self.adapter_info.backend, self.adapter_info.device_type
        )
    }
}
