//! Which weighing backend a [`super::Tracker`] uses, chosen at construction.

use std::sync::Arc;

use crate::object::ObjectModel;
use crate::weigh::fast_cpu::FastCpuWeigher;
use crate::weigh::gpu::{GpuContext, GpuWeigher};
use crate::weigh::parry_ref::ParryWeigher;
use crate::weigh::{Weigh, WeighScene};
use crate::Result;

/// The weighing backend of a tracker. All give the same log-weights within the tolerances of
/// `tests/gpu/crosscheck.rs`. [`BackendChoice::Cpu`] and [`BackendChoice::Parry`] are
/// bit-reproducible for a seed; GPU results depend on the driver's float arithmetic
/// (`tests/gpu/tracking.rs` bounds the GPU-CPU trajectory difference).
pub enum BackendChoice {
    /// WGSL compute passes on the host's device (the weigher never creates one).
    Gpu {
        /// The host's device.
        device: wgpu::Device,
        /// Its queue.
        queue: wgpu::Queue,
    },
    /// The GPU backend on a device of its own ([`GpuContext::new_default`]).
    GpuDefault,
    /// The fast CPU backend (the shader's traversal in Rust, on all cores).
    Cpu,
    /// The parry3d reference backend (slower; for cross-checks).
    Parry,
    /// Any other implementation of [`Weigh`] (tests, a host's own backend).
    Custom(Box<dyn Weigh + Send>),
}

impl std::fmt::Debug for BackendChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            BackendChoice::Gpu { .. } => "Gpu",
            BackendChoice::GpuDefault => "GpuDefault",
            BackendChoice::Cpu => "Cpu",
            BackendChoice::Parry => "Parry",
            BackendChoice::Custom(_) => "Custom",
        };
        f.write_str(name)
    }
}

impl BackendChoice {
    /// Builds the weigher over `scene`, built from `object` (parry keeps its own mesh). Errors: no GPU adapter, a failed device request, a
    /// scene the backend cannot hold.
    pub fn build(
        self,
        scene: Arc<WeighScene>,
        object: &ObjectModel,
    ) -> Result<Box<dyn Weigh + Send>> {
        Ok(match self {
            BackendChoice::Gpu { device, queue } => {
                Box::new(GpuWeigher::new(&device, &queue, scene)?)
            }
            BackendChoice::GpuDefault => {
                let context = GpuContext::new_default()?;
                Box::new(GpuWeigher::new(&context.device, &context.queue, scene)?)
            }
            BackendChoice::Cpu => Box::new(FastCpuWeigher::new(scene)),
            BackendChoice::Parry => Box::new(ParryWeigher::new(scene, object)?),
            BackendChoice::Custom(weigher) => weigher,
        })
    }
}
