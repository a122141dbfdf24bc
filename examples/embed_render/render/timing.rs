//! GPU time of each part of a frame, where the host's device has `TIMESTAMP_QUERY` (the
//! example asks for it only if the adapter offers it; the weigher never needs it): the
//! weigher's two passes (`GpuWeigher::record_timed`), the host's reduction and its drawing.

use std::sync::mpsc;
use std::time::Duration;

use inhand::weigh::gpu::{PassTimes, PassTimestamps, TIMESTAMPS_PER_RECORDING};
use inhand::{Error, Result};

/// Timestamps per frame: the weigher's, then begin/end of the reduction and of the drawing.
const COUNT: u32 = TIMESTAMPS_PER_RECORDING + 4;
const BYTES: u64 = COUNT as u64 * 8;

/// GPU time of each pass of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimes {
    /// The weigher's passes.
    pub weigh: PassTimes,
    /// The host's log-weight reduction.
    pub reduce: Duration,
    /// The host's render pass (hand, object, cloud).
    pub draw: Duration,
}

/// A query set for one frame with its resolve and readback buffers.
pub struct FrameTimer {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
}

impl FrameTimer {
    /// A timer, or `None` when the device was created without `TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(Self {
            query_set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("embed_render timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: COUNT,
            }),
            resolve: buffer(
                "embed_render timestamp resolve",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            readback: buffer(
                "embed_render timestamp readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            period_ns: queue.get_timestamp_period(),
        })
    }

    /// Where the weigher writes its four timestamps.
    pub fn weigh(&self) -> PassTimestamps<'_> {
        PassTimestamps {
            query_set: &self.query_set,
            first_index: 0,
        }
    }

    /// The reduction pass's writes.
    pub fn reduce(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: Some(TIMESTAMPS_PER_RECORDING),
            end_of_pass_write_index: Some(TIMESTAMPS_PER_RECORDING + 1),
        }
    }

    /// The render pass's writes.
    pub fn draw(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: Some(TIMESTAMPS_PER_RECORDING + 2),
            end_of_pass_write_index: Some(TIMESTAMPS_PER_RECORDING + 3),
        }
    }

    /// Records the resolve and the copy out; after every timed pass.
    pub fn record_resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.query_set, 0..COUNT, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, BYTES);
    }

    /// Reads the times of the frame last submitted (waits at most `timeout`).
    pub fn read(&self, device: &wgpu::Device, timeout: Duration) -> Result<FrameTimes> {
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
            .map_err(|e| Error::Gpu(format!("waiting for the frame's timestamps failed: {e}")))?;
        receiver
            .recv_timeout(timeout)
            .map_err(|_| Error::Gpu("the timestamps were never mapped".to_owned()))?
            .map_err(|e| Error::Gpu(format!("mapping the timestamps failed: {e}")))?;
        let ticks: [u64; COUNT as usize] = {
            let view = self
                .readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the timestamps failed: {e}")))?;
            std::array::from_fn(|i| bytemuck::pod_read_unaligned(&view[8 * i..8 * i + 8]))
        };
        self.readback.unmap();
        let span = |a: u64, b: u64| {
            Duration::from_nanos((b.saturating_sub(a) as f64 * self.period_ns as f64) as u64)
        };
        Ok(FrameTimes {
            weigh: PassTimes::from_ticks([ticks[0], ticks[1], ticks[2], ticks[3]], self.period_ns),
            reduce: span(ticks[4], ticks[5]),
            draw: span(ticks[6], ticks[7]),
        })
    }
}
