//! Optional GPU-side timing of the two weighing passes with timestamp queries.
//!
//! [`GpuWeigher::record_timed`](super::GpuWeigher::record_timed) writes
//! [`TIMESTAMPS_PER_RECORDING`] timestamps into a query set the host owns: the beginning and
//! end of the pair-distance pass, then of the particle-weight pass. Making a query set of
//! type `Timestamp` needs `Features::TIMESTAMP_QUERY` on the device, which only the host can
//! request; the weigher works the same without it. [`PassTimer`] bundles a query set with the
//! buffers that resolve and read it back, for callers such as `inhand bench`.
//!
//! A timestamp is a GPU tick count; `Queue::get_timestamp_period` gives nanoseconds per tick.
//! The difference of a pass's two timestamps is the GPU time of that pass alone (no submit,
//! no wait, no readback).

use std::sync::mpsc;
use std::time::Duration;

use crate::{Error, Result};

/// Timestamps one timed recording writes: pair distances begin and end, particle weights
/// begin and end.
pub const TIMESTAMPS_PER_RECORDING: u32 = 4;

/// Where [`GpuWeigher::record_timed`](super::GpuWeigher::record_timed) writes its
/// timestamps: `query_set[first_index .. first_index + 4]`.
#[derive(Clone, Copy, Debug)]
pub struct PassTimestamps<'a> {
    /// A query set of type `Timestamp` with at least `first_index + 4` entries.
    pub query_set: &'a wgpu::QuerySet,
    /// First of the four entries.
    pub first_index: u32,
}

impl<'a> PassTimestamps<'a> {
    /// The begin/end writes of pass `pass` (0: pair distances, 1: particle weights).
    pub(super) fn pass_writes(&self, pass: u32) -> wgpu::ComputePassTimestampWrites<'a> {
        wgpu::ComputePassTimestampWrites {
            query_set: self.query_set,
            beginning_of_pass_write_index: Some(self.first_index + 2 * pass),
            end_of_pass_write_index: Some(self.first_index + 2 * pass + 1),
        }
    }
}

/// GPU time of each pass of one recording.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// Pass 1, pair distances (all its dispatches).
    pub pair_distance: Duration,
    /// Pass 2, particle weights (all its dispatches).
    pub particle_weight: Duration,
}

impl PassTimes {
    /// Both passes' times from four resolved ticks and the queue's nanoseconds per tick.
    /// A tick pair that runs backwards (a counter reset) gives zero, never a wrap-around.
    pub fn from_ticks(ticks: [u64; 4], period_ns: f32) -> Self {
        let span = |begin: u64, end: u64| {
            Duration::from_nanos((end.saturating_sub(begin) as f64 * period_ns as f64) as u64)
        };
        Self {
            pair_distance: span(ticks[0], ticks[1]),
            particle_weight: span(ticks[2], ticks[3]),
        }
    }
}

/// A timestamp query set for one timed recording, with its resolve and readback buffers.
pub struct PassTimer {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
}

const TICK_BYTES: u64 = TIMESTAMPS_PER_RECORDING as u64 * 8;

impl PassTimer {
    /// A timer on `device`, or an error saying the device lacks `Features::TIMESTAMP_QUERY`
    /// (request it at device creation where the adapter offers it, e.g.
    /// [`GpuContext::with_optional_features`](super::GpuContext::with_optional_features)).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return Err(Error::Gpu(
                "this device was created without Features::TIMESTAMP_QUERY: no GPU timing"
                    .to_owned(),
            ));
        }
        let query_set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("inhand pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: TIMESTAMPS_PER_RECORDING,
        });
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: TICK_BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        Ok(Self {
            query_set,
            resolve: buffer(
                "inhand timestamp resolve",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            readback: buffer(
                "inhand timestamp readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            period_ns: queue.get_timestamp_period(),
        })
    }

    /// What to pass to [`GpuWeigher::record_timed`](super::GpuWeigher::record_timed).
    pub fn timestamps(&self) -> PassTimestamps<'_> {
        PassTimestamps {
            query_set: &self.query_set,
            first_index: 0,
        }
    }

    /// Records the resolve of the timestamps and their copy into the readback buffer; call
    /// after `record_timed` in the same encoder.
    pub fn record_resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(
            &self.query_set,
            0..TIMESTAMPS_PER_RECORDING,
            &self.resolve,
            0,
        );
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, TICK_BYTES);
    }

    /// Waits (at most `timeout`) for the submitted recording and reads both passes' times.
    pub fn read(&self, device: &wgpu::Device, timeout: Duration) -> Result<PassTimes> {
        let (sender, receiver) = mpsc::channel();
        self.readback
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                // The receiver waits below; a send error means it gave up.
                let _ = sender.send(r);
            });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(timeout),
            })
            .map_err(|e| Error::Gpu(format!("waiting for the timed weighing failed: {e}")))?;
        // Another thread polling the same device may deliver the callback a little later.
        let mapped = receiver
            .recv_timeout(timeout)
            .map_err(|_| Error::Gpu("the timestamp readback was never mapped".to_owned()))?;
        mapped.map_err(|e| Error::Gpu(format!("mapping the timestamps failed: {e}")))?;
        let ticks = {
            let view = self
                .readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the timestamps failed: {e}")))?;
            // The mapped bytes need not be 8-aligned: read each tick unaligned.
            std::array::from_fn(|i| bytemuck::pod_read_unaligned::<u64>(&view[8 * i..8 * i + 8]))
        };
        self.readback.unmap();
        Ok(PassTimes::from_ticks(ticks, self.period_ns))
    }
}
