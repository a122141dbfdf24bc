//! The two render pipelines of the frame and their shared bind group layout: the opaque
//! scene (hand and object, depth-tested) and the cloud (instanced translucent markers over
//! everything).

/// Shared bind group layout and both pipelines.
pub struct Pipelines {
    /// Binding 0: `FrameUniform`; 1: the weigher's link poses; 2: the weight range.
    pub bind_group_layout: wgpu::BindGroupLayout,
    /// Hand and object.
    pub scene: wgpu::RenderPipeline,
    /// The particle markers.
    pub cloud: wgpu::RenderPipeline,
}

/// The scene pipeline's WGSL (frame.wgsl + scene.wgsl).
pub const SCENE_WGSL: &str = concat!(
    include_str!("shaders/frame.wgsl"),
    include_str!("shaders/scene.wgsl")
);
/// The cloud pipeline's WGSL (frame.wgsl + cloud.wgsl).
pub const CLOUD_WGSL: &str = concat!(
    include_str!("shaders/frame.wgsl"),
    include_str!("shaders/cloud.wgsl")
);

/// The weigher's particle buffer as instance data: `GpuPose` = two `vec4<f32>`.
const PARTICLE_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 32,
    step_mode: wgpu::VertexStepMode::Instance,
    attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
};

/// The weigher's log-weight buffer as instance data: one `f32`.
const WEIGHT_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 4,
    step_mode: wgpu::VertexStepMode::Instance,
    attributes: &wgpu::vertex_attr_array![2 => Float32],
};

fn uniform(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl Pipelines {
    /// Compiles both pipelines for the given targets.
    pub fn new(
        device: &wgpu::Device,
        colour: wgpu::TextureFormat,
        depth: wgpu::TextureFormat,
        samples: u32,
    ) -> Self {
        let vertex_fragment = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("embed_render frame"),
            entries: &[
                uniform(0, vertex_fragment),
                uniform(1, wgpu::ShaderStages::VERTEX),
                uniform(2, wgpu::ShaderStages::VERTEX),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("embed_render frame"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let build = |label: &str,
                     source: &str,
                     buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                     depth_test: bool,
                     blend: Option<wgpu::BlendState>| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // URDF meshes are not always consistently wound: shade both sides.
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth,
                    depth_write_enabled: Some(depth_test),
                    depth_compare: Some(if depth_test {
                        wgpu::CompareFunction::Less
                    } else {
                        wgpu::CompareFunction::Always
                    }),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: colour,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let scene = build(
            "embed_render scene",
            SCENE_WGSL,
            &[Some(super::meshes::VERTEX_LAYOUT)],
            true,
            None,
        );
        // Premultiplied "over": a marker shows through as much of what lies under it as its
        // opacity leaves, whatever the order (rasterisation keeps the instance order).
        let over = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        };
        let cloud = build(
            "embed_render cloud",
            CLOUD_WGSL,
            &[Some(PARTICLE_LAYOUT), Some(WEIGHT_LAYOUT)],
            false,
            Some(wgpu::BlendState {
                color: over,
                alpha: over,
            }),
        );
        Self {
            bind_group_layout,
            scene,
            cloud,
        }
    }
}
