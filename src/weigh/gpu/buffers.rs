//! The GPU backend's buffers: the scene's (built once) and the per-particle ones (grown when
//! N grows, reused otherwise; nothing is allocated per step).

use bytemuck::Zeroable;

use super::layout::{
    CullParams, DispatchParams, SceneParams, SetCull, SetRecord, MAX_LINKS, MAX_SETS,
    SET_KIND_LINK, SET_KIND_SENSOR,
};
use crate::pose::GpuPose;
use crate::weigh::{PairDistance, SetKind, WeighScene};
use crate::{Error, Result};

/// Byte stride of the per-chunk `DispatchParams` entries: the largest uniform offset
/// alignment WebGPU allows, so any device accepts it.
pub(super) const DISPATCH_STRIDE: u64 = 256;
/// Bytes per particle pose, pair and log-weight.
pub(super) const POSE_BYTES: u64 = std::mem::size_of::<GpuPose>() as u64;
/// Bytes per pair.
pub(super) const PAIR_BYTES: u64 = std::mem::size_of::<PairDistance>() as u64;
/// Bytes per log-weight.
pub(super) const WEIGHT_BYTES: u64 = 4;
/// Bytes of the status buffer: the error word and three work counters.
pub(super) const STATUS_BYTES: u64 = 16;
/// The f32 quiet NaN written over outputs before a dispatch in NaN-fill mode; as a
/// `sample_index` it is no valid index and not `NO_SAMPLE` either.
pub(super) const NAN_BITS: u32 = 0x7fc0_0000;

/// Buffers that depend only on the scene.
pub(super) struct SceneBuffers {
    pub scene: wgpu::Buffer,
    pub sets: wgpu::Buffer,
    pub link_poses: wgpu::Buffer,
    pub set_active: wgpu::Buffer,
    /// `array<vec4<f32>, MAX_SETS / 4>`: this step's σ of every set's term (0: an inactive
    /// sensor), from `WeighScene::step_sigmas`.
    pub set_sigma: wgpu::Buffer,
    pub nodes: wgpu::Buffer,
    pub triangles: wgpu::Buffer,
    pub grid_values: wgpu::Buffer,
    /// Every set's points (xyz, w = 0), then every set's cluster spheres (centre, radius),
    /// link frames.
    pub points: wgpu::Buffer,
    /// Samples in `points` (the cluster spheres follow them).
    pub total_points: u32,
    /// `array<SetCull, MAX_SETS>`: each set's culling record of this weighing.
    pub set_cull: wgpu::Buffer,
    /// `CullParams`: this weighing's culling switches.
    pub cull_params: wgpu::Buffer,
    /// `array<atomic<u32>, 4>`: error bits, then the work counters (searches, BVH nodes,
    /// triangle tests), cleared in every recording.
    pub status: wgpu::Buffer,
    /// Readback of `status`.
    pub status_staging: wgpu::Buffer,
}

fn init_buffer(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> Result<wgpu::Buffer> {
    // Storage bindings must not be empty: at least one 16-byte element.
    let size = (contents.len() as u64).max(16).next_multiple_of(4);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: true,
    });
    {
        let mut view = buffer
            .slice(..)
            .get_mapped_range_mut()
            .map_err(|e| Error::Gpu(format!("cannot write {label} at creation: {e}")))?;
        view.slice(..contents.len()).copy_from_slice(contents);
    }
    buffer.unmap();
    Ok(buffer)
}

fn check_binding(label: &str, bytes: u64, limits: &wgpu::Limits) -> Result<()> {
    if bytes > limits.max_storage_buffer_binding_size {
        return Err(Error::Gpu(format!(
            "{label} needs {bytes} bytes in one storage binding; this device's \
             max_storage_buffer_binding_size is {}",
            limits.max_storage_buffer_binding_size
        )));
    }
    Ok(())
}

/// The set table (`MAX_SETS` records) and the points buffer's contents: every set's points
/// (xyz, w = 0), then every set's cluster spheres (centre, radius); and how many points
/// come before the spheres.
fn set_tables(scene: &WeighScene) -> (Vec<SetRecord>, Vec<[f32; 4]>, u32) {
    let mut set_records = vec![SetRecord::zeroed(); MAX_SETS];
    let mut points: Vec<[f32; 4]> = Vec::new();
    let mut spheres: Vec<[f32; 4]> = Vec::new();
    for (record, set) in set_records.iter_mut().zip(&scene.sets) {
        *record = SetRecord {
            centre: set.centre.to_array(),
            radius: set.radius,
            link: set.link as u32,
            kind: match set.kind {
                SetKind::Link => SET_KIND_LINK,
                SetKind::Sensor => SET_KIND_SENSOR,
            },
            point_first: points.len() as u32,
            point_count: set.points.len() as u32,
        };
        points.extend(set.points.iter().map(|p| [p.x, p.y, p.z, 0.0]));
        spheres.extend(set.clusters.iter().map(|c| {
            let centre = c.centre;
            [centre.x, centre.y, centre.z, c.radius]
        }));
    }
    let total_points = points.len() as u32;
    points.extend(spheres);
    (set_records, points, total_points)
}

impl SceneBuffers {
    /// Uploads the scene's distance field, sets and parameters.
    pub fn new(device: &wgpu::Device, scene: &WeighScene) -> Result<Self> {
        let limits = device.limits();
        let field = &scene.field;
        let (set_records, points, total_points) = set_tables(scene);
        let mixture = scene.mixture();
        let params = SceneParams {
            grid: field.grid,
            aabb_min: field.aabb_min.to_array(),
            _pad_min: 0.0,
            aabb_max: field.aabb_max.to_array(),
            _pad_max: 0.0,
            d_max: scene.params.d_max,
            sensor_log_inlier: mixture.log_inlier,
            sensor_log_outlier: mixture.log_outlier.max(f32::MIN),
            set_count: scene.sets.len() as u32,
        };
        let nodes = bytemuck::cast_slice(&field.nodes);
        let triangles = bytemuck::cast_slice(&field.triangles);
        let grid_values = bytemuck::cast_slice(&field.grid_values);
        let point_bytes = bytemuck::cast_slice(&points);
        check_binding("the BVH nodes", nodes.len() as u64, &limits)?;
        check_binding("the triangle records", triangles.len() as u64, &limits)?;
        check_binding("the bounds grid", grid_values.len() as u64, &limits)?;
        check_binding("the sample points", point_bytes.len() as u64, &limits)?;
        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let storage = wgpu::BufferUsages::STORAGE;
        let zero_links = vec![GpuPose::zeroed(); MAX_LINKS];
        let zero_active = vec![[0u32; 4]; MAX_SETS / 4];
        let zero_sigmas = vec![[0f32; 4]; MAX_SETS / 4];
        let zero_cull = vec![SetCull::zeroed(); MAX_SETS];
        Ok(Self {
            scene: init_buffer(device, "inhand scene", bytemuck::bytes_of(&params), uniform)?,
            sets: init_buffer(
                device,
                "inhand sets",
                bytemuck::cast_slice(&set_records),
                uniform,
            )?,
            link_poses: init_buffer(
                device,
                "inhand link poses",
                bytemuck::cast_slice(&zero_links),
                uniform,
            )?,
            set_active: init_buffer(
                device,
                "inhand set flags",
                bytemuck::cast_slice(&zero_active),
                uniform,
            )?,
            set_sigma: init_buffer(
                device,
                "inhand set sigmas",
                bytemuck::cast_slice(&zero_sigmas),
                uniform,
            )?,
            nodes: init_buffer(device, "inhand bvh nodes", nodes, storage)?,
            triangles: init_buffer(device, "inhand triangles", triangles, storage)?,
            grid_values: init_buffer(device, "inhand grid", grid_values, storage)?,
            points: init_buffer(device, "inhand points", point_bytes, storage)?,
            total_points,
            set_cull: init_buffer(
                device,
                "inhand set culling",
                bytemuck::cast_slice(&zero_cull),
                uniform,
            )?,
            cull_params: init_buffer(
                device,
                "inhand culling switches",
                bytemuck::bytes_of(&CullParams::zeroed()),
                uniform,
            )?,
            status: init_buffer(
                device,
                "inhand status",
                &[0; STATUS_BYTES as usize],
                storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            )?,
            status_staging: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("inhand status readback"),
                size: STATUS_BYTES,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        })
    }
}

/// Buffers sized by the particle capacity, with the per-chunk bind groups that range over them.
pub(super) struct ParticleBuffers {
    /// Particles the buffers hold.
    pub capacity: u32,
    pub particles: wgpu::Buffer,
    pub pairs: wgpu::Buffer,
    pub log_weights: wgpu::Buffer,
    /// The `cull` words (`u32`): the scene's per-sample reference lower bounds, then one
    /// warm-start hint per pair of the capacity.
    pub cull: wgpu::Buffer,
    /// NaN words copied over the outputs before a dispatch in NaN-fill mode.
    pub nan: wgpu::Buffer,
    pub pairs_staging: wgpu::Buffer,
    pub log_weights_staging: wgpu::Buffer,
    /// One `DispatchParams` per chunk at [`DISPATCH_STRIDE`].
    pub dispatch: wgpu::Buffer,
    pub pair_groups: Vec<wgpu::BindGroup>,
    pub weight_groups: Vec<wgpu::BindGroup>,
}

/// The particle range `[first, first + count)` of chunk `k` for a given capacity.
pub(super) fn chunk_range(k: u32, chunk_particles: u32, total: u32) -> (u32, u32) {
    let first = k * chunk_particles;
    (first, chunk_particles.min(total - first))
}

impl ParticleBuffers {
    /// Allocates buffers for `capacity` particles of `set_count` pairs each, in chunks of
    /// `chunk_particles`, or says which device limit forbids it.
    pub fn new(
        device: &wgpu::Device,
        capacity: u32,
        set_count: u32,
        total_points: u32,
        chunk_particles: u32,
        bind: impl Fn(&Self, u32, u32, u32) -> (wgpu::BindGroup, wgpu::BindGroup),
    ) -> Result<Self> {
        let limits = device.limits();
        let pair_bytes = capacity as u64 * set_count as u64 * PAIR_BYTES;
        let biggest = pair_bytes.max(capacity as u64 * POSE_BYTES);
        if biggest > limits.max_buffer_size {
            return Err(Error::Gpu(format!(
                "too many particles for this device: {capacity} particles x {set_count} sets \
                 need a {biggest}-byte buffer; max_buffer_size is {}",
                limits.max_buffer_size
            )));
        }
        // The culling words are bound whole (the hints are indexed over the whole weighing).
        let cull_bytes = (total_points as u64 + capacity as u64 * set_count as u64) * 4;
        check_binding("the culling words (one hint per pair)", cull_bytes, &limits)?;
        let storage = wgpu::BufferUsages::STORAGE;
        let create = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        let weight_bytes = capacity as u64 * WEIGHT_BYTES;
        let nan_words = vec![NAN_BITS; (pair_bytes.max(weight_bytes) / 4) as usize];
        let nan = init_buffer(
            device,
            "inhand nan fill",
            bytemuck::cast_slice(&nan_words),
            wgpu::BufferUsages::COPY_SRC,
        )?;
        let chunks = capacity.div_ceil(chunk_particles);
        let out = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        // A host draws the cloud straight from the particles and their log-weights, bound as
        // instance vertex buffers (see the module docs of `weigh::gpu`): VERTEX usage works
        // on every adapter, where reading them as storage in a vertex shader needs the
        // VERTEX_STORAGE downlevel capability.
        let drawable = storage | out | wgpu::BufferUsages::VERTEX;
        let readback = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let mut buffers = Self {
            capacity,
            particles: create("inhand particles", capacity as u64 * POSE_BYTES, drawable),
            pairs: create("inhand pairs", pair_bytes, storage | out),
            log_weights: create("inhand log-weights", weight_bytes, drawable),
            cull: create(
                "inhand culling",
                cull_bytes,
                storage | wgpu::BufferUsages::COPY_DST,
            ),
            nan,
            pairs_staging: create("inhand pairs readback", pair_bytes, readback),
            log_weights_staging: create("inhand log-weights readback", weight_bytes, readback),
            dispatch: create(
                "inhand dispatch params",
                chunks as u64 * DISPATCH_STRIDE,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            pair_groups: Vec::with_capacity(chunks as usize),
            weight_groups: Vec::with_capacity(chunks as usize),
        };
        for k in 0..chunks {
            let (first, count) = chunk_range(k, chunk_particles, capacity);
            let (pair_group, weight_group) = bind(&buffers, k, first, count);
            buffers.pair_groups.push(pair_group);
            buffers.weight_groups.push(weight_group);
        }
        Ok(buffers)
    }
}

/// The `DispatchParams` bytes of every chunk for `n` particles, written into `bytes`
/// (reused between steps).
pub(super) fn write_dispatch_params(
    bytes: &mut Vec<u8>,
    n: u32,
    set_count: u32,
    chunk_particles: u32,
) {
    bytes.clear();
    for k in 0..n.div_ceil(chunk_particles) {
        let (first, count) = chunk_range(k, chunk_particles, n);
        let params = DispatchParams {
            particle_count: count,
            pair_count: count * set_count,
            first_particle: first,
            _pad1: 0,
        };
        bytes.extend_from_slice(bytemuck::bytes_of(&params));
        bytes.resize(
            bytes.len() + DISPATCH_STRIDE as usize - DISPATCH_BINDING_BYTES,
            0,
        );
    }
}

const DISPATCH_BINDING_BYTES: usize = std::mem::size_of::<DispatchParams>();
