//! The host's own compute pass over the weigher's log-weight buffer (`shaders/weight_range.wgsl`):
//! the heaviest and lightest log-weight of the drawn particles, into a small buffer that the
//! cloud's vertex shader then reads as a uniform. It runs between the weighing and the
//! drawing in the same encoder, so the brightness of every marker is relative to the
//! heaviest particle without the host ever seeing a weight.

use std::num::NonZeroU64;

use super::uniforms::WeightRange;

/// The reduction's WGSL (frame.wgsl + weight_range.wgsl).
pub const WEIGHT_RANGE_WGSL: &str = concat!(
    include_str!("shaders/frame.wgsl"),
    include_str!("shaders/weight_range.wgsl")
);

/// Pipeline and output buffer of the reduction.
pub struct WeightRangePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    /// The result: `STORAGE` for this pass, `UNIFORM` for the cloud's draw.
    pub range: wgpu::Buffer,
}

impl WeightRangePass {
    /// Compiles the pass.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("embed_render weight_range"),
            source: wgpu::ShaderSource::Wgsl(WEIGHT_RANGE_WGSL.into()),
        });
        let entry = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("embed_render weight_range"),
            entries: &[entry(0, true), entry(1, false)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("embed_render weight_range"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("embed_render weight_range"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let range = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("embed_render weight range"),
            size: std::mem::size_of::<WeightRange>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        });
        Self {
            layout,
            pipeline,
            range,
        }
    }

    /// Records the reduction over the first `count` (> 0) log-weights of `log_weights`, with
    /// the pass's GPU timestamps where the host asks for them.
    pub fn record(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        log_weights: &wgpu::Buffer,
        count: u32,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        // A bind group per frame: the weigher may replace its buffer when N grows, and
        // creating one is cheap next to the frame.
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("embed_render weight_range"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: log_weights,
                        offset: 0,
                        size: NonZeroU64::new(count as u64 * 4),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.range.as_entire_binding(),
                },
            ],
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("embed_render weight range"),
            timestamp_writes: timestamps,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
}
