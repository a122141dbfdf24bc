//! Pass 1: one invocation per (particle, set) pair (`shaders/pair_distance.wgsl`; CPU port:
//! [`crate::distance::pair_distance_reference`]): shader module, explicit bind group layout,
//! pipeline and per-chunk bind groups.

use super::bind::{entries, range, storage_entry, uniform_entry, whole};
use super::shaders::PAIR_DISTANCE_WGSL;

/// The buffers pass 1 reads and writes for one chunk of particles.
pub(super) struct PairDistanceBindings<'a> {
    /// `SceneParams` uniform.
    pub scene: &'a wgpu::Buffer,
    /// `DispatchParams` uniform buffer and the byte offset of this chunk's entry.
    pub dispatch: (&'a wgpu::Buffer, u64),
    /// `array<SetRecord, MAX_SETS>` uniform.
    pub sets: &'a wgpu::Buffer,
    /// `array<Pose, MAX_LINKS>` uniform.
    pub link_poses: &'a wgpu::Buffer,
    /// `array<vec4<u32>, MAX_SETS / 4>` uniform.
    pub set_active: &'a wgpu::Buffer,
    /// `array<SetCull, MAX_SETS>` uniform.
    pub set_cull: &'a wgpu::Buffer,
    /// `CullParams` uniform.
    pub cull_params: &'a wgpu::Buffer,
    /// BVH nodes.
    pub nodes: &'a wgpu::Buffer,
    /// Triangle records.
    pub triangles: &'a wgpu::Buffer,
    /// Bounds-grid values.
    pub grid_values: &'a wgpu::Buffer,
    /// All sets' points (vec4, w = cluster bits), then their cluster spheres.
    pub points: &'a wgpu::Buffer,
    /// The culling words (reference lower bounds, then hints), bound whole.
    pub cull: &'a wgpu::Buffer,
    /// Particle poses: buffer, byte offset and byte size of the chunk.
    pub particles: (&'a wgpu::Buffer, u64, u64),
    /// Pair distances: buffer, byte offset and byte size of the chunk.
    pub pairs: (&'a wgpu::Buffer, u64, u64),
    /// The status word and the work counters.
    pub status: &'a wgpu::Buffer,
}

/// Pipeline and layout of pass 1.
pub(super) struct PairDistancePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl PairDistancePass {
    /// Compiles the shader and builds the pipeline (errors surface through the caller's
    /// error scope).
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("inhand pair_distance"),
            source: wgpu::ShaderSource::Wgsl(PAIR_DISTANCE_WGSL.into()),
        });
        let mut layout_entries: Vec<_> = (0..7).map(uniform_entry).collect();
        layout_entries.extend((7..13).map(|b| storage_entry(b, true)));
        layout_entries.push(storage_entry(13, false));
        layout_entries.push(storage_entry(14, false));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inhand pair_distance"),
            entries: &layout_entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("inhand pair_distance"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("inhand pair_distance"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Self { layout, pipeline }
    }

    /// The bind group of one chunk.
    pub fn bind_group(&self, device: &wgpu::Device, b: &PairDistanceBindings) -> wgpu::BindGroup {
        let resources = vec![
            whole(b.scene),
            range(b.dispatch.0, b.dispatch.1, DISPATCH_BINDING_SIZE),
            whole(b.sets),
            whole(b.link_poses),
            whole(b.set_active),
            whole(b.set_cull),
            whole(b.cull_params),
            whole(b.nodes),
            whole(b.triangles),
            whole(b.grid_values),
            whole(b.points),
            whole(b.cull),
            range(b.particles.0, b.particles.1, b.particles.2),
            range(b.pairs.0, b.pairs.1, b.pairs.2),
            whole(b.status),
        ];
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inhand pair_distance chunk"),
            layout: &self.layout,
            entries: &entries(resources),
        })
    }

    /// Records the dispatch of one chunk of `pair_count` pairs.
    pub fn record(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        group: &wgpu::BindGroup,
        pair_count: u32,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(pair_count.div_ceil(super::WORKGROUP_SIZE), 1, 1);
    }
}

/// Bytes of one `DispatchParams` entry as bound.
pub(super) const DISPATCH_BINDING_SIZE: u64 = std::mem::size_of::<super::DispatchParams>() as u64;
