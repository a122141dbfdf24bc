//! Recording the two weighing passes into the host's encoder: the NaN fill, the status
//! clear, then one compute pass of pair distances and one of particle weights (each with
//! optional timestamps).

use super::{buffers, GpuWeigher, PassTimestamps, PAIR_BYTES, WEIGHT_BYTES};

impl GpuWeigher {
    /// Records both passes for the last upload into the host's encoder (NaN fill first when
    /// enabled, and the status word cleared). Records nothing before the first upload.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        self.record_timed(encoder, None);
    }

    /// [`record`](Self::record), and with `timestamps` the GPU's start and end time of each
    /// pass written into the host's query set (see [`PassTimestamps`]; needs a device with
    /// `Features::TIMESTAMP_QUERY`, which only the host can request: the weigher itself never
    /// needs it).
    ///
    /// The passes are two compute passes, pair distances then particle weights, so that each
    /// can be timed on its own without `TIMESTAMP_QUERY_INSIDE_PASSES`; wgpu orders the
    /// second pass's reads of the pairs after the first pass's writes.
    pub fn record_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<&PassTimestamps<'_>>,
    ) {
        let Some(bufs) = self.particle_buffers.as_ref() else {
            return;
        };
        if self.options.nan_fill {
            self.record_nan_fill(encoder);
        }
        encoder.clear_buffer(&self.scene_buffers.status, 0, None);
        let sets = self.scene.sets.len() as u32;
        let chunks = self.dispatch_count();
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("inhand pair distances"),
                timestamp_writes: timestamps.map(|t| t.pass_writes(0)),
            });
            for k in 0..chunks {
                let (_, count) = buffers::chunk_range(k, self.chunk_particles, self.uploaded);
                self.pair_pass
                    .record(&mut pass, &bufs.pair_groups[k as usize], count * sets);
            }
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("inhand particle weights"),
            timestamp_writes: timestamps.map(|t| t.pass_writes(1)),
        });
        for k in 0..chunks {
            let (_, count) = buffers::chunk_range(k, self.chunk_particles, self.uploaded);
            self.weight_pass
                .record(&mut pass, &bufs.weight_groups[k as usize], count);
        }
    }

    /// Records only the NaN fill of the outputs the passes will write for the last upload
    /// (what [`record`](Self::record) does first with
    /// [`GpuWeigherOptions::nan_fill`](super::GpuWeigherOptions::nan_fill)).
    pub fn record_nan_fill(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(bufs) = self.particle_buffers.as_ref() else {
            return;
        };
        let n = self.uploaded as u64;
        let pair_bytes = n * self.scene.sets.len() as u64 * PAIR_BYTES;
        encoder.copy_buffer_to_buffer(&bufs.nan, 0, &bufs.pairs, 0, pair_bytes);
        encoder.copy_buffer_to_buffer(&bufs.nan, 0, &bufs.log_weights, 0, n * WEIGHT_BYTES);
    }
}
