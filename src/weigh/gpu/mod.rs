//! The GPU backend: WGSL compute passes through wgpu on a host-owned device.
//!
//! Pass 1 (`shaders/pair_distance.wgsl`, host side in module `pair_distance`) runs one
//! invocation per (particle, set) pair and writes [`crate::weigh::PairDistance`]s; pass 2
//! (`shaders/particle_weight.wgsl`, module `particle_weight`) runs one invocation per particle
//! and sums its log-weight over the sets in order. Each has a line-by-line CPU port of the
//! same name: [`crate::distance::pair_distance_reference`] (`src/distance/pair_distance.rs`)
//! and [`crate::weigh::WeighScene::log_weight_with`] (`src/weigh/particle_weight.rs`); the
//! independent reference is [`crate::weigh::parry_ref`]. The fast CPU backend returns the
//! same distances as the port with less work; it is not a port.
//!
//! Embedding: [`GpuWeigher::new`] takes the host's `&Device` and `&Queue` (cheap handle
//! clones), [`GpuWeigher::upload`] writes one step's particles and link poses,
//! [`GpuWeigher::record`] records both passes into the host's encoder, and the particle,
//! pair, log-weight and link-pose buffers are exposed. [`Weigh::weigh`] does all of it plus
//! readback. `examples/embed_render/` is such a host: it records the weighing, a compute
//! pass of its own over the log-weights and a render pass that draws the cloud from the
//! particle and log-weight buffers into one encoder, with no copy and no readback between.
//!
//! For that host the particle and log-weight buffers carry `VERTEX` usage besides `STORAGE`
//! (a host binds them as instance vertex buffers). Reading them as read-only storage in a
//! vertex shader would need the `VERTEX_STORAGE` downlevel capability (absent on WebGL2 and
//! some GLES devices; lavapipe and desktop GPUs have it); a vertex buffer works on every
//! adapter and costs nothing. The layouts are unchanged: `GpuPose` (32 bytes) and `f32`.
//!
//! GPU timing: [`GpuWeigher::record_timed`] writes the start and end of each pass into a
//! host's timestamp query set ([`PassTimestamps`]; [`PassTimer`] is a ready-made one). Only a
//! host whose device was created with `Features::TIMESTAMP_QUERY` can make a query set, so
//! the weigher itself still requires no feature.
//!
//! Culling: pass 1 runs the bounds of the fast CPU path (the coarse grid's bound at each set
//! centre and sample cluster, the cloud's reference bounds placed on the host for clouds of
//! at least [`REFERENCE_MIN_PARTICLES`], and with [`GpuWeigher::weigh_hinted`] a warm start
//! at each pair's closest sample of the last weighing). They skip only work that cannot
//! change a pair's result: a culled weighing returns the unculled one's pairs bit for bit
//! (the argument is in `shaders/pair_distance.wgsl`, the check in `tests/gpu/cull.rs`).
//! [`GpuWeigherOptions::cull`] switches them off; [`GpuWeigher::last_work`] reads back the
//! searches, BVH nodes and triangle tests of the last weighing.
//!
//! Requirements: no features. Limits: 8 storage buffers and 7 uniform buffers per compute
//! stage (WebGPU defaults: 8 and 12), 4 KiB uniform bindings, the scene's triangles and grid
//! within `max_storage_buffer_binding_size`, at most [`MAX_SETS`] sets and [`MAX_LINKS`] links.
//! Particles are split into dispatches ("chunks") so that each stays within
//! `max_compute_workgroups_per_dimension` and `max_storage_buffer_binding_size`; the whole
//! pair buffer must fit `max_buffer_size` (else a clear error).
//!
//! NaN fill: with [`GpuWeigherOptions::nan_fill`] (default on) every recording first copies
//! NaN words over the outputs it will write, so an output the shaders failed to write can
//! never pass for a result. It costs one GPU buffer copy per step (no host work); hosts that
//! only read the buffers on the GPU may switch it off.

mod bind;
mod buffers;
mod context;
mod cull;
mod layout;
mod limits;
mod pair_distance;
mod particle_weight;
mod readback;
mod record;
pub mod scenario;
mod shaders;
mod timing;

pub use context::GpuContext;
pub use cull::REFERENCE_MIN_PARTICLES;
pub use layout::{
    CullParams, DispatchParams, SceneParams, SetCull, SetRecord, CULL_BOUNDS, CULL_REFERENCE,
    CULL_WARM, MAX_LINKS, MAX_SETS, MAX_STACK, SET_KIND_LINK, SET_KIND_SENSOR,
    STATUS_STACK_OVERFLOW, WORKGROUP_SIZE,
};
pub use shaders::{PAIR_DISTANCE_WGSL, PARTICLE_WEIGHT_WGSL, SHADER_FILES};
pub use timing::{PassTimer, PassTimes, PassTimestamps, TIMESTAMPS_PER_RECORDING};

use std::sync::Arc;
use std::time::Duration;

use buffers::{
    write_dispatch_params, ParticleBuffers, SceneBuffers, DISPATCH_STRIDE, PAIR_BYTES, POSE_BYTES,
    WEIGHT_BYTES,
};
use cull::CullState;
use limits::{check_input, chunk_particles};
use pair_distance::{PairDistanceBindings, PairDistancePass};
use particle_weight::{ParticleWeightBindings, ParticleWeightPass};

use super::{PairHints, SetKind, Weigh, WeighInput, WeighOutput, WeighScene};
use crate::pose::GpuPose;
use crate::{Error, Result};

/// Settings of a [`GpuWeigher`].
#[derive(Clone, Debug)]
pub struct GpuWeigherOptions {
    /// Copy NaN over the outputs before every dispatch (see the module docs). Default true.
    pub nan_fill: bool,
    /// Upper bound on particles per dispatch, below what the device limits allow (rounded
    /// down to a multiple of [`WORKGROUP_SIZE`], at least one workgroup). Tests use it to
    /// force several dispatches without millions of particles. Default: device limits only.
    pub max_particles_per_dispatch: Option<u32>,
    /// How long [`Weigh::weigh`] waits for the GPU before it reports an error. Default 120 s.
    pub timeout: Duration,
    /// Text for [`Weigh::name`], e.g. the adapter name. Default "wgpu".
    pub label: String,
    /// Run the culling of pass 1 (module docs): the same pairs, less work. Default true;
    /// false runs the plain loop (for tests and measurements of what the culling saves).
    pub cull: bool,
}

impl Default for GpuWeigherOptions {
    fn default() -> Self {
        Self {
            nan_fill: true,
            max_particles_per_dispatch: None,
            timeout: Duration::from_secs(120),
            label: "wgpu".to_owned(),
            cull: true,
        }
    }
}

/// Weighs particles on a wgpu device (see the module docs).
pub struct GpuWeigher {
    device: wgpu::Device,
    queue: wgpu::Queue,
    scene: Arc<WeighScene>,
    options: GpuWeigherOptions,
    pair_pass: PairDistancePass,
    weight_pass: ParticleWeightPass,
    scene_buffers: SceneBuffers,
    particle_buffers: Option<ParticleBuffers>,
    /// Particles per dispatch.
    chunk_particles: u32,
    /// Particles of the last upload.
    uploaded: u32,
    host_poses: Vec<GpuPose>,
    host_links: Vec<GpuPose>,
    host_active: Vec<[u32; 4]>,
    host_sigmas: Vec<f32>,
    host_sigma_table: Vec<[f32; 4]>,
    host_dispatch: Vec<u8>,
    /// The culling inputs of the next recording.
    cull: CullState,
    /// The work counters of the last [`Weigh::weigh`].
    last_work: GpuWork,
    /// The device wait of the last [`Weigh::weigh`] ([`Weigh::last_device_wait`]).
    device_wait: Duration,
}

/// Limits the passes need beyond what every scene needs.
const STORAGE_BUFFERS_NEEDED: u32 = 8;
const UNIFORM_BUFFERS_NEEDED: u32 = 7;

/// The work of pass 1 in one weighing, read back from the GPU's counters (each sums over the
/// weighing in a `u32` on the device, so it wraps past 2^32).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuWork {
    /// Nearest-triangle searches run (warm starts included).
    pub searches: u32,
    /// BVH nodes popped by those searches.
    pub nodes: u32,
    /// Point-triangle tests.
    pub triangle_tests: u32,
}

impl GpuWeigher {
    /// A weigher for `scene` on the host's device with default options.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: Arc<WeighScene>) -> Result<Self> {
        Self::with_options(device, queue, scene, GpuWeigherOptions::default())
    }

    /// A weigher with explicit options. Uploads the scene, compiles both passes; errors on a
    /// scene or device the passes cannot serve, naming the limit.
    pub fn with_options(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: Arc<WeighScene>,
        options: GpuWeigherOptions,
    ) -> Result<Self> {
        let limits = device.limits();
        let set_count = scene.sets.len() as u32;
        if scene.sets.is_empty() || scene.sets.len() > MAX_SETS {
            return Err(Error::invalid(
                "scene.sets",
                format!(
                    "{} sample sets; the GPU backend takes 1 to {MAX_SETS}",
                    scene.sets.len()
                ),
            ));
        }
        if let Some(set) = scene.sets.iter().find(|s| s.link >= MAX_LINKS) {
            return Err(Error::invalid(
                format!("set '{}'", set.name),
                format!(
                    "link index {}; the GPU backend takes links 0..{MAX_LINKS}",
                    set.link
                ),
            ));
        }
        if scene.field.nodes.is_empty() || scene.field.triangles.is_empty() {
            return Err(Error::invalid("scene.field", "the object has no triangles"));
        }
        if scene.field.depth > MAX_STACK - 1 {
            return Err(Error::invalid(
                "scene.field.depth",
                format!(
                    "BVH depth {} exceeds the traversal stack ({MAX_STACK} - 1)",
                    scene.field.depth
                ),
            ));
        }
        if limits.max_storage_buffers_per_shader_stage < STORAGE_BUFFERS_NEEDED
            || limits.max_uniform_buffers_per_shader_stage < UNIFORM_BUFFERS_NEEDED
        {
            return Err(Error::Gpu(format!(
                "the device allows {} storage and {} uniform buffers per shader stage; the \
                 weighing passes need {STORAGE_BUFFERS_NEEDED} and {UNIFORM_BUFFERS_NEEDED}",
                limits.max_storage_buffers_per_shader_stage,
                limits.max_uniform_buffers_per_shader_stage
            )));
        }
        let chunk_particles =
            chunk_particles(&limits, set_count, options.max_particles_per_dispatch)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pair_pass = PairDistancePass::new(device);
        let weight_pass = ParticleWeightPass::new(device);
        let scene_buffers = SceneBuffers::new(device, &scene)?;
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "building the weighing pipelines failed: {err}"
            )));
        }
        let cull = CullState::new(&scene, scene_buffers.total_points);
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            scene,
            options,
            pair_pass,
            weight_pass,
            scene_buffers,
            particle_buffers: None,
            chunk_particles,
            uploaded: 0,
            host_poses: Vec::new(),
            host_links: Vec::new(),
            host_active: vec![[0; 4]; MAX_SETS / 4],
            host_sigmas: Vec::with_capacity(MAX_SETS),
            host_sigma_table: vec![[0.0; 4]; MAX_SETS / 4],
            host_dispatch: Vec::new(),
            cull,
            last_work: GpuWork::default(),
            device_wait: Duration::ZERO,
        })
    }

    /// Particles per dispatch on this device (a multiple of [`WORKGROUP_SIZE`]).
    pub fn particles_per_dispatch(&self) -> u32 {
        self.chunk_particles
    }

    /// Dispatches per pass that the last upload needs.
    pub fn dispatch_count(&self) -> u32 {
        self.uploaded.div_ceil(self.chunk_particles)
    }

    /// The scene this weigher serves.
    pub fn scene(&self) -> &Arc<WeighScene> {
        &self.scene
    }

    /// Particles of the last [`upload`](Self::upload) (0 before the first): how many
    /// entries of the particle, log-weight and pair buffers the next recording fills.
    pub fn particle_count(&self) -> u32 {
        self.uploaded
    }

    /// Particle poses (`GpuPose`, 32 bytes each: rotation `[x, y, z, w]`, then translation
    /// `[x, y, z, 0]`, metres; N of them after [`upload`](Self::upload)); `None` before the
    /// first upload. Usages: `STORAGE | VERTEX | COPY_SRC | COPY_DST`, so a host may bind it
    /// as an instance vertex buffer (two `Float32x4` attributes at offsets 0 and 16, stride
    /// 32). May be replaced by a larger buffer when N grows: fetch it after each upload.
    pub fn particle_buffer(&self) -> Option<&wgpu::Buffer> {
        self.particle_buffers.as_ref().map(|b| &b.particles)
    }

    /// Log-weights (`f32`, one per particle, stride 4), written by [`record`](Self::record).
    /// Usages: `STORAGE | VERTEX | COPY_SRC | COPY_DST` (an instance vertex buffer with one
    /// `Float32` attribute, or read-only storage in a host's compute or fragment pass).
    pub fn log_weight_buffer(&self) -> Option<&wgpu::Buffer> {
        self.particle_buffers.as_ref().map(|b| &b.log_weights)
    }

    /// The link poses of the last upload: a `UNIFORM | COPY_DST` buffer holding
    /// `array<Pose, MAX_LINKS>` (WGSL `Pose` of `shaders/common/pose.wgsl`, i.e. `GpuPose`),
    /// indexed like `HandModel::links`; entries past the hand's links are zero. A host that
    /// draws the hand may bind it (vertex stage) instead of uploading the poses again.
    pub fn link_pose_buffer(&self) -> &wgpu::Buffer {
        &self.scene_buffers.link_poses
    }

    /// Pair distances (`PairDistance`, particle-major, N × sets), written by
    /// [`record`](Self::record).
    pub fn pair_buffer(&self) -> Option<&wgpu::Buffer> {
        self.particle_buffers.as_ref().map(|b| &b.pairs)
    }

    /// The work counters of pass 1 in the last [`Weigh::weigh`] (zero before the first;
    /// a host that records and reads back itself gets none).
    pub fn last_work(&self) -> GpuWork {
        self.last_work
    }

    /// Validates `input` and writes its particles, link poses and sensor flags with
    /// `queue.write_buffer`, growing the particle buffers when N exceeds their capacity.
    /// No warm-start hints: [`upload_hinted`](Self::upload_hinted) with none.
    pub fn upload(&mut self, input: &WeighInput<'_>) -> Result<()> {
        self.upload_hinted(input, &PairHints::default())
    }

    /// [`upload`](Self::upload) with the hints of the particles' last weighing (each pair's
    /// search starts at its closest sample then; the results are the same), and, for clouds
    /// of at least [`REFERENCE_MIN_PARTICLES`], the cloud's reference bounds placed on the
    /// host (module docs).
    pub fn upload_hinted(&mut self, input: &WeighInput<'_>, hints: &PairHints<'_>) -> Result<()> {
        check_input(&self.scene, input)?;
        let n = input.particles.len() as u32;
        self.ensure_capacity(n)?;
        self.host_poses.clear();
        self.host_poses
            .extend(input.particles.iter().map(|p| p.to_gpu()));
        self.host_links.clear();
        self.host_links
            .extend(input.link_poses_world.iter().map(|p| p.to_gpu()));
        let mut sensor = 0;
        self.host_active.fill([0; 4]);
        for (j, set) in self.scene.sets.iter().enumerate() {
            let active = match set.kind {
                SetKind::Link => true,
                SetKind::Sensor => {
                    sensor += 1;
                    input.active_sensors[sensor - 1]
                }
            };
            self.host_active[j / 4][j % 4] = active as u32;
        }
        self.scene.step_sigmas(input, &mut self.host_sigmas);
        self.host_sigma_table.fill([0.0; 4]);
        for (j, &sigma) in self.host_sigmas.iter().enumerate() {
            self.host_sigma_table[j / 4][j % 4] = sigma;
        }
        write_dispatch_params(
            &mut self.host_dispatch,
            n,
            self.scene.sets.len() as u32,
            self.chunk_particles,
        );
        let bufs = self
            .particle_buffers
            .as_ref()
            .expect("ensure_capacity allocated them");
        let scene = &self.scene_buffers;
        self.queue
            .write_buffer(&bufs.particles, 0, bytemuck::cast_slice(&self.host_poses));
        self.queue
            .write_buffer(&scene.link_poses, 0, bytemuck::cast_slice(&self.host_links));
        self.queue.write_buffer(
            &scene.set_active,
            0,
            bytemuck::cast_slice(&self.host_active),
        );
        self.queue.write_buffer(
            &scene.set_sigma,
            0,
            bytemuck::cast_slice(&self.host_sigma_table),
        );
        self.queue
            .write_buffer(&bufs.dispatch, 0, &self.host_dispatch);
        self.cull.prepare(
            &self.scene,
            input,
            &self.host_sigmas,
            hints,
            self.options.cull,
        );
        self.queue
            .write_buffer(&scene.set_cull, 0, bytemuck::cast_slice(&self.cull.table));
        self.queue
            .write_buffer(&scene.cull_params, 0, bytemuck::bytes_of(&self.cull.params));
        if !self.cull.words.is_empty() {
            self.queue
                .write_buffer(&bufs.cull, 0, bytemuck::cast_slice(&self.cull.words));
        }
        self.uploaded = n;
        Ok(())
    }

    fn ensure_capacity(&mut self, n: u32) -> Result<()> {
        let current = self.particle_buffers.as_ref().map_or(0, |b| b.capacity);
        if n <= current {
            return Ok(());
        }
        // Grow geometrically so a slowly rising N does not reallocate every step, but never
        // past what the device can hold while N itself still fits.
        let group = WORKGROUP_SIZE as u64;
        let max_buffer = self.device.limits().max_buffer_size;
        let per_particle = self.scene.sets.len() as u64 * PAIR_BYTES;
        let device_max = (max_buffer / per_particle).min(max_buffer / POSE_BYTES) / group * group;
        let grown = (current as u64 * 2).min(device_max);
        let capacity =
            u32::try_from((n as u64).max(grown).next_multiple_of(group)).map_err(|_| {
                Error::invalid("particles", format!("{n} particles overflow u32 indices"))
            })?;
        let sets = self.scene.sets.len() as u32;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let result = ParticleBuffers::new(
            &self.device,
            capacity,
            sets,
            self.scene_buffers.total_points,
            self.chunk_particles,
            |bufs, k, first, count| self.bind_chunk(bufs, k, first, count),
        );
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "allocating buffers for {capacity} particles: {err}"
            )));
        }
        self.particle_buffers = Some(result?);
        Ok(())
    }

    fn bind_chunk(
        &self,
        bufs: &ParticleBuffers,
        k: u32,
        first: u32,
        count: u32,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let s = &self.scene_buffers;
        let sets = self.scene.sets.len() as u64;
        let (first, count) = (first as u64, count as u64);
        let pairs = (
            &bufs.pairs,
            first * sets * PAIR_BYTES,
            count * sets * PAIR_BYTES,
        );
        let dispatch = (&bufs.dispatch, k as u64 * DISPATCH_STRIDE);
        let pair_group = self.pair_pass.bind_group(
            &self.device,
            &PairDistanceBindings {
                scene: &s.scene,
                dispatch,
                sets: &s.sets,
                link_poses: &s.link_poses,
                set_active: &s.set_active,
                set_cull: &s.set_cull,
                cull_params: &s.cull_params,
                nodes: &s.nodes,
                triangles: &s.triangles,
                grid_values: &s.grid_values,
                points: &s.points,
                cull: &bufs.cull,
                particles: (&bufs.particles, first * POSE_BYTES, count * POSE_BYTES),
                pairs,
                status: &s.status,
            },
        );
        let weight_group = self.weight_pass.bind_group(
            &self.device,
            &ParticleWeightBindings {
                scene: &s.scene,
                dispatch,
                sets: &s.sets,
                set_sigma: &s.set_sigma,
                pairs,
                log_weights: (
                    &bufs.log_weights,
                    first * WEIGHT_BYTES,
                    count * WEIGHT_BYTES,
                ),
            },
        );
        (pair_group, weight_group)
    }
}

impl Weigh for GpuWeigher {
    fn name(&self) -> String {
        format!("gpu ({})", self.options.label)
    }

    fn weigh(
        &mut self,
        input: &WeighInput<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        self.upload(input)?;
        self.run_and_read(want_pairs, out)
    }

    fn weigh_hinted(
        &mut self,
        input: &WeighInput<'_>,
        hints: &PairHints<'_>,
        want_pairs: bool,
        out: &mut WeighOutput,
    ) -> Result<()> {
        self.upload_hinted(input, hints)?;
        self.run_and_read(want_pairs, out)
    }

    fn last_device_wait(&self) -> Duration {
        self.device_wait
    }
}
