//! The memory a [`super::Tracker`] takes, estimated from N and the scene before anything large
//! is allocated, and the budget it is checked against.
//!
//! Host: the particle cloud and its spare copy, the step's working copies, the pair distances
//! of every particle and set (four copies: the cloud's, the spare's, the prediction's input
//! and the weighing's output), the log-weights, normalised weights, ancestors and contact
//! counts; the GPU backend adds its upload copy of the poses, the NaN fill it uploads once and
//! one readback copy of the pairs. Device (GPU backend): poses, pairs and their readback,
//! log-weights and their readback, and the NaN source. The scene itself (distance field,
//! sample sets) is built before and not counted.
//!
//! The budget is [`super::TrackerConfig::memory_budget_bytes`] or, by default,
//! [`available_memory`]: what the operating system says this process may still take. The
//! device's side is checked against its `max_buffer_size` (wgpu does not tell how much memory
//! a device has).

use std::mem::size_of;

use crate::pose::{GpuPose, Pose};
use crate::weigh::PairDistance;
use crate::{Error, Result};

/// Bytes a tracker of a given size needs, on the host and on the device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// Host memory, bytes.
    pub host_bytes: u64,
    /// Device memory, bytes (0 for the CPU backends).
    pub device_bytes: u64,
    /// The largest single device buffer, bytes (the pair distances).
    pub largest_device_buffer: u64,
}

impl MemoryEstimate {
    /// The estimate for `particles` particles over `sets` sample sets; `gpu` for the GPU
    /// backend. Saturates instead of overflowing.
    pub fn tracker(particles: usize, sets: usize, gpu: bool) -> MemoryEstimate {
        let n = particles as u64;
        let slots = n.saturating_add(1);
        let s = sets as u64;
        let pose = size_of::<Pose>() as u64;
        let pair = size_of::<PairDistance>() as u64;
        let pairs = |count: u64| count.saturating_mul(s).saturating_mul(pair);
        // Poses: cloud, spare, step copy (N + 1: the kept estimate).
        let poses = n.saturating_mul(2 * pose) + slots.saturating_mul(pose);
        // Pairs: cloud, spare, prediction input and weighing output (N + 1 each for the last
        // two), the kept estimate's.
        let pair_bytes = pairs(n).saturating_mul(2) + pairs(slots).saturating_mul(2) + pairs(1);
        // Log-weights (N + 1), accumulated and carried weights (f32), normalised weights (f64),
        // ancestors (usize), contact counts (N + 1, u32).
        let scalars = slots * 4 + n * 8 + n * 8 + n * size_of::<usize>() as u64 + slots * 4;
        let mut host = poses.saturating_add(pair_bytes).saturating_add(scalars);
        let (mut device, mut largest) = (0, 0);
        if gpu {
            // Capacity rounds up to a workgroup of 64.
            let cap = slots.div_ceil(64) * 64;
            let gpu_pose = size_of::<GpuPose>() as u64;
            let device_pairs = pairs(cap);
            // Upload copy of the poses, the NaN fill built once, one readback of the pairs.
            host = host
                .saturating_add(slots.saturating_mul(gpu_pose))
                .saturating_add(device_pairs)
                .saturating_add(pairs(slots));
            // Poses, pairs and their readback, log-weights and theirs, the NaN source.
            device = cap
                .saturating_mul(gpu_pose)
                .saturating_add(device_pairs.saturating_mul(3))
                .saturating_add(cap * 8);
            largest = device_pairs.max(cap.saturating_mul(gpu_pose));
        }
        MemoryEstimate {
            host_bytes: host,
            device_bytes: device,
            largest_device_buffer: largest,
        }
    }

    /// Refuses the estimate when the host part exceeds `budget` (bytes; `None`: the memory
    /// [`available_memory`] reports, unchecked when it reports nothing) or a device buffer
    /// exceeds `max_buffer_size`. `what` describes the size for the message, e.g.
    /// "10000000 particles x 25 sample sets".
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming `particles` (or `memory_budget_bytes`), with the
    /// estimate, the budget and where the budget came from.
    pub fn check(
        &self,
        what: &str,
        budget: Option<u64>,
        max_buffer_size: Option<u64>,
    ) -> Result<()> {
        let (limit, source) = match budget {
            Some(b) => (Some(b), "memory_budget_bytes"),
            None => (available_memory(), "the memory available to this process"),
        };
        if let Some(limit) = limit {
            if self.host_bytes > limit {
                return Err(Error::invalid(
                    "particles",
                    format!(
                        "{what} need about {} of memory; {source} is {}: use fewer particles \
                         or raise memory_budget_bytes",
                        human(self.host_bytes),
                        human(limit)
                    ),
                ));
            }
        }
        if let Some(max) = max_buffer_size {
            if self.largest_device_buffer > max {
                return Err(Error::invalid(
                    "particles",
                    format!(
                        "{what} need a {} buffer on the device; its max_buffer_size is {}",
                        human(self.largest_device_buffer),
                        human(max)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Bytes as "1.86 GiB".
fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else {
        format!("{bytes} bytes")
    }
}

/// The memory this process may still allocate, bytes, as the operating system tells it: on
/// Linux the least of `MemAvailable` (`/proc/meminfo`), the address-space limit less the
/// address space in use (`/proc/self/limits`, `/proc/self/status`: what `ulimit -v` sets) and
/// the cgroup's `memory.max` less its `memory.current`. `None` where none of them is known.
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo
        .as_deref()
        .and_then(|t| field_kib(t, "MemAvailable:"))
        .map(|k| k * 1024);
    let address_space = std::fs::read_to_string("/proc/self/limits")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("Max address space"))?;
            line.split_whitespace().nth(3)?.parse::<u64>().ok()
        })
        .map(|limit| {
            let used = std::fs::read_to_string("/proc/self/status")
                .ok()
                .and_then(|t| field_kib(&t, "VmSize:"))
                .map_or(0, |k| k * 1024);
            limit.saturating_sub(used)
        });
    let cgroup = cgroup_room();
    [available, address_space, cgroup]
        .into_iter()
        .flatten()
        .min()
}

/// `memory.max − memory.current` of this process's cgroup (v2), when it has a limit.
fn cgroup_room() -> Option<u64> {
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = own.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = std::path::Path::new("/sys/fs/cgroup").join(path.trim_start_matches('/'));
    let max = std::fs::read_to_string(dir.join("memory.max")).ok()?;
    let max: u64 = max.trim().parse().ok()?;
    let current: u64 = std::fs::read_to_string(dir.join("memory.current"))
        .ok()?
        .trim()
        .parse()
        .ok()?;
    Some(max.saturating_sub(current))
}

/// The kB value of a `/proc` line `name   123 kB`.
fn field_kib(text: &str, name: &str) -> Option<u64> {
    text.lines()
        .find(|l| l.starts_with(name))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Reserves room for `additional` more elements, as an error naming `what` instead of an
/// abort when the allocation fails (a count that came from input).
pub fn try_reserve<T>(v: &mut Vec<T>, additional: usize, what: &str) -> Result<()> {
    v.try_reserve_exact(additional).map_err(|e| {
        Error::invalid(
            what,
            format!(
                "cannot allocate {additional} x {} bytes: {e}",
                size_of::<T>()
            ),
        )
    })
}
