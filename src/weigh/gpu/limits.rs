//! What the device and the scene allow: particles per dispatch and the per-step input check.

use super::buffers::{DISPATCH_STRIDE, PAIR_BYTES, POSE_BYTES, WEIGHT_BYTES};
use super::{MAX_LINKS, WORKGROUP_SIZE};
use crate::weigh::{WeighInput, WeighScene};
use crate::{Error, Result};

/// Particles per dispatch: the most that keep pass 1 within the workgroup-count limit and
/// every chunk's ranges within one storage binding, a multiple of [`WORKGROUP_SIZE`].
pub(super) fn chunk_particles(
    limits: &wgpu::Limits,
    set_count: u32,
    cap: Option<u32>,
) -> Result<u32> {
    let sets = set_count as u64;
    let by_workgroups =
        limits.max_compute_workgroups_per_dimension as u64 * WORKGROUP_SIZE as u64 / sets;
    let binding = limits.max_storage_buffer_binding_size;
    let by_pairs = binding / (sets * PAIR_BYTES);
    let by_poses = binding / POSE_BYTES;
    let group = WORKGROUP_SIZE as u64;
    let by_device = by_workgroups
        .min(by_pairs)
        .min(by_poses)
        .min(u32::MAX as u64 / sets)
        / group
        * group;
    if by_device == 0 {
        return Err(Error::Gpu(format!(
            "{set_count} sets do not fit one workgroup of {WORKGROUP_SIZE} particles within \
             max_compute_workgroups_per_dimension {} and max_storage_buffer_binding_size {}",
            limits.max_compute_workgroups_per_dimension, limits.max_storage_buffer_binding_size
        )));
    }
    // A requested cap is honoured down to one workgroup, never above the device's limits.
    let chunk = match cap {
        Some(cap) => by_device.min((cap as u64 / group * group).max(group)),
        None => by_device,
    } as u32;
    // Chunk offsets (multiples of 64 particles) must meet the storage offset alignment.
    let align = limits.min_storage_buffer_offset_alignment as u64;
    if (chunk as u64 * WEIGHT_BYTES) % align != 0
        || DISPATCH_STRIDE % limits.min_uniform_buffer_offset_alignment as u64 != 0
    {
        return Err(Error::Gpu(format!(
            "unsupported offset alignments (storage {align}, uniform {})",
            limits.min_uniform_buffer_offset_alignment
        )));
    }
    Ok(chunk)
}

/// The scene's own input check, plus the link-table capacity of the shaders.
pub(super) fn check_input(scene: &WeighScene, input: &WeighInput<'_>) -> Result<()> {
    scene.check_input(input)?;
    if input.link_poses_world.len() > MAX_LINKS {
        return Err(Error::invalid(
            "link_poses_world",
            format!(
                "{} link poses; the GPU backend takes at most {MAX_LINKS}",
                input.link_poses_world.len()
            ),
        ));
    }
    Ok(())
}
