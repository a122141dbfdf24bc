//! The host's frame: one command encoder that holds the weigher's two compute passes, the
//! host's reduction of the log-weights, and a render pass that draws the hand's links, the
//! object at the estimate and the particle cloud, then copies the picture out.
//!
//! What the host reads from the weigher, and how, with no copy of it:
//! - `GpuWeigher::link_pose_buffer()`: bound as a uniform in the scene's vertex shader, so
//!   the links are drawn at exactly the poses the weigher weighed with;
//! - `GpuWeigher::particle_buffer()` and `log_weight_buffer()`: bound as instance vertex
//!   buffers of the cloud's draw (and the log-weights as read-only storage in the host's
//!   reduction pass). Nothing is read back between the weighing and the drawing; the only
//!   readback is the finished picture.
//!
//! This module is also compiled into `tests/gpu/embed_render.rs` (by `#[path]`), which checks
//! the picture: some items are used only there.
#![allow(dead_code)]

pub mod camera;
pub mod meshes;
pub mod picture;
pub mod pipelines;
pub mod timing;
pub mod uniforms;
pub mod weight_range;

use std::time::Duration;

use glam::Vec3;
use inhand::hand::HandModel;
use inhand::object::ObjectModel;
use inhand::weigh::gpu::GpuWeigher;
use inhand::weigh::WeighInput;
use inhand::{Error, Pose, Result};
use wgpu::util::DeviceExt;

use camera::Camera;
use picture::{Picture, Readback};
use timing::{FrameTimer, FrameTimes};
use uniforms::FrameUniform;
use weight_range::WeightRangePass;

/// Colour format of the picture (linear, written to PNG as is).
pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Samples per pixel (WebGPU guarantees 4x for both formats on every adapter).
const SAMPLES: u32 = 4;
/// Background colour (linear RGB).
pub const BACKGROUND: [f64; 3] = [0.07, 0.075, 0.1];
const TIMEOUT: Duration = Duration::from_secs(120);

/// How the cloud is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Marker radius, pixels.
    pub marker_radius_px: f32,
    /// Opacity of the heaviest marker (a quarter of it for the lightest); 0: no cloud.
    pub cloud_gain: f32,
    /// Brightness of the lightest marker, 0..1 (the heaviest has 1).
    pub floor: f32,
}

impl Style {
    /// A style for `particles` markers: more translucent the more there are, so that a
    /// dense cloud still shows which of its particles are heavy.
    pub fn for_particles(particles: usize) -> Self {
        Self {
            marker_radius_px: 3.0,
            cloud_gain: (3.0 / (particles.max(1) as f32).powf(0.25)).clamp(0.25, 0.8),
            floor: 0.1,
        }
    }
}

/// Everything one frame shows.
#[derive(Clone, Copy, Debug)]
pub struct FrameInput<'a> {
    /// The particles (object poses in the world) to weigh and draw.
    pub particles: &'a [Pose],
    /// Link poses in the world, indexed like `HandModel::links`.
    pub link_poses_world: &'a [Pose],
    /// One flag per sensor set of the weigher's scene.
    pub active_sensors: &'a [bool],
    /// Where the object is drawn.
    pub estimate: Pose,
    /// How the cloud looks.
    pub style: Style,
}

/// An index buffer and its vertices.
struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl Mesh {
    fn new(device: &wgpu::Device, label: &str, (v, i): (Vec<meshes::Vertex>, Vec<u32>)) -> Self {
        let make = |contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        Self {
            vertices: make(bytemuck::cast_slice(&v), wgpu::BufferUsages::VERTEX),
            indices: make(bytemuck::cast_slice(&i), wgpu::BufferUsages::INDEX),
            count: i.len() as u32,
        }
    }
}

/// The host's renderer: pipelines, meshes, targets. Built once, reused every frame.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The camera of every frame.
    pub camera: Camera,
    centroid: Vec3,
    scene_pipeline: wgpu::RenderPipeline,
    cloud_pipeline: wgpu::RenderPipeline,
    weight_range: WeightRangePass,
    frame_uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    hand: Mesh,
    object: Mesh,
    colour: wgpu::TextureView,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    readback: Readback,
    timer: Option<FrameTimer>,
    last_times: Option<FrameTimes>,
}

impl Renderer {
    /// A renderer on the host's device for `weigher`'s scene (its link-pose buffer is bound
    /// once: the weigher never replaces it), the hand and the object, seen by `camera`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        weigher: &GpuWeigher,
        hand: &HandModel,
        object: &ObjectModel,
        camera: Camera,
    ) -> Result<Self> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let (width, height) = camera.size;
        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("embed_render frame"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let weight_range = WeightRangePass::new(device);
        let layouts = pipelines::Pipelines::new(device, COLOUR_FORMAT, DEPTH_FORMAT, SAMPLES);
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("embed_render frame"),
            layout: &layouts.bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: weigher.link_pose_buffer().as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: weight_range.range.as_entire_binding(),
                },
            ],
        });
        let target = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let colour = target("embed_render colour", COLOUR_FORMAT, SAMPLES, attachment);
        let depth = target("embed_render depth", DEPTH_FORMAT, SAMPLES, attachment);
        let resolved = target(
            "embed_render picture",
            COLOUR_FORMAT,
            1,
            attachment | wgpu::TextureUsages::COPY_SRC,
        );
        let renderer = Self {
            device: device.clone(),
            queue: queue.clone(),
            camera,
            centroid: object.centroid,
            scene_pipeline: layouts.scene,
            cloud_pipeline: layouts.cloud,
            weight_range,
            frame_uniform,
            bind_group,
            hand: Mesh::new(device, "embed_render hand", meshes::hand_mesh(hand)),
            object: Mesh::new(device, "embed_render object", meshes::object_mesh(object)),
            colour: colour.create_view(&Default::default()),
            depth: depth.create_view(&Default::default()),
            resolved_view: resolved.create_view(&Default::default()),
            resolved,
            readback: Readback::new(device, width, height),
            timer: FrameTimer::new(device, queue),
            last_times: None,
        };
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!("building the renderer failed: {err}")));
        }
        Ok(renderer)
    }

    /// One frame: uploads `input` to the weigher, records the weighing, the host's
    /// reduction and drawing, and the picture's copy into ONE encoder, submits it once and
    /// returns the picture.
    pub fn render(&mut self, weigher: &mut GpuWeigher, input: &FrameInput<'_>) -> Result<Picture> {
        weigher.upload(&WeighInput {
            particles: input.particles,
            link_poses_world: input.link_poses_world,
            active_sensors: input.active_sensors,
            set_sigmas: &[],
        })?;
        self.submit(weigher, input.estimate, input.style, true)
    }

    /// The host's passes alone over the weigher's buffers as the last frame left them (no
    /// upload, no weighing): what a host pays to draw the cloud again, e.g. from another
    /// camera. No GPU times are taken.
    pub fn redraw(
        &mut self,
        weigher: &GpuWeigher,
        estimate: Pose,
        style: Style,
    ) -> Result<Picture> {
        self.submit(weigher, estimate, style, false)
    }

    fn submit(
        &mut self,
        weigher: &GpuWeigher,
        estimate: Pose,
        style: Style,
        weigh: bool,
    ) -> Result<Picture> {
        let uniform = self.frame_uniform(estimate, style);
        self.queue
            .write_buffer(&self.frame_uniform, 0, bytemuck::bytes_of(&uniform));
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("embed_render frame"),
            });
        let timer = self.timer.as_ref().filter(|_| weigh);
        self.record_frame(&mut encoder, weigher, weigh, timer)?;
        let submission = self.queue.submit([encoder.finish()]);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!("the frame was rejected: {err}")));
        }
        let picture = self.readback.read(&self.device, submission, TIMEOUT)?;
        self.last_times = match timer {
            Some(timer) => Some(timer.read(&self.device, TIMEOUT)?),
            None => None,
        };
        Ok(picture)
    }

    /// GPU time of each pass of the last frame; `None` on a device without
    /// `TIMESTAMP_QUERY`.
    pub fn last_gpu_times(&self) -> Option<FrameTimes> {
        self.last_times
    }

    /// Records the frame for the weigher's last upload (the frame uniform already written):
    /// with `weigh`, the weigher's passes first; then the reduction, the drawing and the
    /// picture's copy; GPU timestamps into `timer`.
    fn record_frame(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        weigher: &GpuWeigher,
        weigh: bool,
        timer: Option<&FrameTimer>,
    ) -> Result<()> {
        let n = weigher.particle_count();
        let (Some(particles), Some(log_weights)) =
            (weigher.particle_buffer(), weigher.log_weight_buffer())
        else {
            return Err(Error::invalid(
                "particles",
                "upload particles before a frame",
            ));
        };
        if weigh {
            weigher.record_timed(encoder, timer.map(FrameTimer::weigh).as_ref());
        }
        self.weight_range.record(
            &self.device,
            encoder,
            log_weights,
            n,
            timer.map(FrameTimer::reduce),
        );
        {
            let [r, g, b] = BACKGROUND;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("embed_render draw"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.colour,
                    depth_slice: None,
                    resolve_target: Some(&self.resolved_view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.map(FrameTimer::draw),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_pipeline(&self.scene_pipeline);
            for mesh in [&self.hand, &self.object] {
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.count, 0, 0..1);
            }
            // The cloud, straight from the weigher's buffers: six corners per marker, one
            // instance per particle.
            pass.set_pipeline(&self.cloud_pipeline);
            pass.set_vertex_buffer(0, particles.slice(..n as u64 * 32));
            pass.set_vertex_buffer(1, log_weights.slice(..n as u64 * 4));
            pass.draw(0..6, 0..n);
        }
        if let Some(timer) = timer {
            timer.record_resolve(encoder);
        }
        self.readback.record_copy(encoder, &self.resolved);
        Ok(())
    }

    fn frame_uniform(&self, estimate: Pose, style: Style) -> FrameUniform {
        let (width, height) = self.camera.size;
        let light =
            (self.camera.eye - self.camera.target).normalize() + self.camera.image_axes().1 * 0.6;
        FrameUniform {
            view_proj: self.camera.view_proj().to_cols_array_2d(),
            eye: self.camera.eye.extend(0.0).to_array(),
            light: light.normalize().extend(0.0).to_array(),
            estimate: estimate.to_gpu(),
            centroid: self.centroid.extend(0.0).to_array(),
            viewport: [
                width as f32,
                height as f32,
                style.marker_radius_px,
                style.cloud_gain,
            ],
            shading: [style.floor, 0.0, 0.0, 0.0],
        }
    }
}

/// The brightness the cloud shader gives a particle of `log_weight` when the drawn ones
/// range from `min_log_weight` to `max_log_weight` (a mirror of `brightness` in
/// `shaders/cloud.wgsl`, for tests).
pub fn marker_brightness(style: &Style, log_weight: f32, range: (f32, f32)) -> f32 {
    let (min_log_weight, max_log_weight) = range;
    let gap = (max_log_weight - log_weight).max(0.0);
    let spread = (max_log_weight - min_log_weight).max(1e-6);
    let t = 1.0 - (1.0 + gap).ln() / (1.0 + spread).ln();
    style.floor + (1.0 - style.floor) * t.clamp(0.0, 1.0)
}

/// A marker's colour (linear RGB, not premultiplied) and opacity at brightness `b` (a mirror
/// of `shaders/cloud.wgsl`, for tests): its centre pixel is `colour * alpha + (1 - alpha) *
/// what lies under it`.
pub fn marker_colour(style: &Style, b: f32) -> ([f32; 3], f32) {
    let (light, heavy) = ([0.15, 0.25, 0.85], [0.75, 1.0, 0.95]);
    let alpha = style.cloud_gain * (0.25 + 0.75 * b);
    (
        std::array::from_fn(|c| light[c] + (heavy[c] - light[c]) * b),
        alpha,
    )
}
