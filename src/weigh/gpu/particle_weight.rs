//! Pass 2: one invocation per particle (`shaders/particle_weight.wgsl`; CPU port:
//! [`crate::weigh::WeighScene::log_weight_with`]): shader module, explicit bind group layout,
//! pipeline and per-chunk bind groups.

use super::bind::{entries, range, storage_entry, uniform_entry, whole};
use super::pair_distance::DISPATCH_BINDING_SIZE;
use super::shaders::PARTICLE_WEIGHT_WGSL;

/// The buffers pass 2 reads and writes for one chunk of particles.
pub(super) struct ParticleWeightBindings<'a> {
    /// `SceneParams` uniform.
    pub scene: &'a wgpu::Buffer,
    /// `DispatchParams` uniform buffer and the byte offset of this chunk's entry.
    pub dispatch: (&'a wgpu::Buffer, u64),
    /// `array<SetRecord, MAX_SETS>` uniform.
    pub sets: &'a wgpu::Buffer,
    /// `array<vec4<f32>, MAX_SETS / 4>` uniform: each set's σ this step.
    pub set_sigma: &'a wgpu::Buffer,
    /// Pair distances: buffer, byte offset and byte size of the chunk.
    pub pairs: (&'a wgpu::Buffer, u64, u64),
    /// Log-weights: buffer, byte offset and byte size of the chunk.
    pub log_weights: (&'a wgpu::Buffer, u64, u64),
}

/// Pipeline and layout of pass 2.
pub(super) struct ParticleWeightPass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl ParticleWeightPass {
    /// Compiles the shader and builds the pipeline (errors surface through the caller's
    /// error scope).
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("inhand particle_weight"),
            source: wgpu::ShaderSource::Wgsl(PARTICLE_WEIGHT_WGSL.into()),
        });
        let layout_entries = [
            uniform_entry(0),
            uniform_entry(1),
            uniform_entry(2),
            uniform_entry(3),
            storage_entry(4, true),
            storage_entry(5, false),
        ];
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inhand particle_weight"),
            entries: &layout_entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("inhand particle_weight"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("inhand particle_weight"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Self { layout, pipeline }
    }

    /// The bind group of one chunk.
    pub fn bind_group(&self, device: &wgpu::Device, b: &ParticleWeightBindings) -> wgpu::BindGroup {
        let resources = vec![
            whole(b.scene),
            range(b.dispatch.0, b.dispatch.1, DISPATCH_BINDING_SIZE),
            whole(b.sets),
            whole(b.set_sigma),
            range(b.pairs.0, b.pairs.1, b.pairs.2),
            range(b.log_weights.0, b.log_weights.1, b.log_weights.2),
        ];
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inhand particle_weight chunk"),
            layout: &self.layout,
            entries: &entries(resources),
        })
    }

    /// Records the dispatch of one chunk of `particle_count` particles.
    pub fn record(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        group: &wgpu::BindGroup,
        particle_count: u32,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(particle_count.div_ceil(super::WORKGROUP_SIZE), 1, 1);
    }
}
