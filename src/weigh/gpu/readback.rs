//! Submitting a recorded weighing, waiting for it within a timeout and reading the outputs
//! back: every failure (validation, lost device, failed map, traversal overflow) is an
//! [`Error::Gpu`], never a panic or a hang.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::buffers::{PAIR_BYTES, STATUS_BYTES, WEIGHT_BYTES};
use super::{GpuWeigher, GpuWork, MAX_STACK, STATUS_STACK_OVERFLOW};
use crate::weigh::{PairDistance, WeighOutput};
use crate::{Error, Result};

/// A staging buffer to map and the bytes of it to read.
type Readback<'a> = (&'a wgpu::Buffer, u64);

impl GpuWeigher {
    /// Submits, waits (bounded by the timeout) and reads the outputs back.
    pub(super) fn run_and_read(&mut self, want_pairs: bool, out: &mut WeighOutput) -> Result<()> {
        self.device_wait = Duration::ZERO;
        let bufs = self
            .particle_buffers
            .as_ref()
            .expect("upload allocated them");
        let n = self.uploaded as u64;
        let pair_bytes = n * self.scene.sets.len() as u64 * PAIR_BYTES;
        let weight_bytes = n * WEIGHT_BYTES;
        let submission = self.submit(want_pairs, pair_bytes, weight_bytes)?;
        let status = &self.scene_buffers.status_staging;
        let mut maps: Vec<Readback<'_>> = vec![
            (&bufs.log_weights_staging, weight_bytes),
            (status, STATUS_BYTES),
        ];
        if want_pairs {
            maps.push((&bufs.pairs_staging, pair_bytes));
        }
        let receiver = map_for_reading(&maps);
        // From here until every map has answered the host only waits for the device.
        let wait_start = Instant::now();
        let (mapped, failure) = self.wait_for_maps(submission, &receiver, maps.len());
        self.device_wait = wait_start.elapsed();
        let read = if failure.is_none() {
            read_outputs(&maps, want_pairs, out)
        } else {
            Ok([0; 4])
        };
        for ((buffer, _), was_mapped) in maps.iter().zip(&mapped) {
            if *was_mapped {
                buffer.unmap();
            }
        }
        if let Some(message) = failure {
            return Err(Error::Gpu(message));
        }
        let words = read?;
        self.last_work = GpuWork {
            searches: words[1],
            nodes: words[2],
            triangle_tests: words[3],
        };
        check_status(words[0])
    }

    /// Records both passes and the copies of the outputs (log-weights, the status word, the
    /// pairs if wanted) into their staging buffers, submits them and checks that the device
    /// accepted them.
    fn submit(
        &self,
        want_pairs: bool,
        pair_bytes: u64,
        weight_bytes: u64,
    ) -> Result<wgpu::SubmissionIndex> {
        let bufs = self
            .particle_buffers
            .as_ref()
            .expect("upload allocated them");
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inhand weigh"),
            });
        self.record(&mut encoder);
        encoder.copy_buffer_to_buffer(
            &bufs.log_weights,
            0,
            &bufs.log_weights_staging,
            0,
            weight_bytes,
        );
        if want_pairs {
            encoder.copy_buffer_to_buffer(&bufs.pairs, 0, &bufs.pairs_staging, 0, pair_bytes);
        }
        let status = &self.scene_buffers.status_staging;
        encoder.copy_buffer_to_buffer(&self.scene_buffers.status, 0, status, 0, STATUS_BYTES);
        let submission = self.queue.submit([encoder.finish()]);
        if let Some(err) = pollster::block_on(validation.pop()) {
            return Err(Error::Gpu(format!(
                "weighing was rejected by the device: {err}"
            )));
        }
        Ok(submission)
    }

    /// Waits for `submission` and for the `count` map callbacks that `receiver` delivers,
    /// within the timeout: which maps succeeded, and the first failure if any.
    fn wait_for_maps(
        &self,
        submission: wgpu::SubmissionIndex,
        receiver: &mpsc::Receiver<MapAnswer>,
        count: usize,
    ) -> (Vec<bool>, Option<String>) {
        let poll = self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(self.options.timeout),
        });
        let mut mapped = vec![false; count];
        let mut failure = poll
            .err()
            .map(|e| format!("waiting for the GPU failed: {e}"));
        // The device may be shared with other threads (a host application, parallel tests):
        // their `poll` can be the one delivering our map callbacks, possibly just after our
        // own wait returned. So wait for every callback, polling again while we wait, until
        // the timeout; only then is a missing map an error.
        let deadline = Instant::now() + self.options.timeout;
        while failure.is_none() && mapped.iter().any(|m| !m) {
            match receiver.recv_timeout(Duration::from_millis(1)) {
                Ok((index, Ok(()))) => mapped[index] = true,
                Ok((_, Err(e))) => failure = Some(format!("mapping a readback buffer failed: {e}")),
                Err(mpsc::RecvTimeoutError::Timeout) if Instant::now() < deadline => {
                    let _ = self.device.poll(wgpu::PollType::Poll);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    failure = Some(format!(
                        "a readback buffer was not mapped within {:?} after the GPU finished",
                        self.options.timeout
                    ))
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    failure = Some("a readback mapping was dropped unanswered".to_owned())
                }
            }
        }
        (mapped, failure)
    }
}

/// What a map callback sends: the index of its buffer in the readback list and its result.
type MapAnswer = (usize, std::result::Result<(), wgpu::BufferAsyncError>);

/// Asks for every buffer of `maps` to be mapped for reading; each callback sends its
/// [`MapAnswer`] to the returned receiver.
fn map_for_reading(maps: &[Readback<'_>]) -> mpsc::Receiver<MapAnswer> {
    let (sender, receiver) = mpsc::channel();
    for (index, (buffer, bytes)) in maps.iter().enumerate() {
        let sender = sender.clone();
        buffer
            .slice(..*bytes)
            .map_async(wgpu::MapMode::Read, move |r| {
                // The receiver outlives the wait; a send error means it gave up.
                let _ = sender.send((index, r));
            });
    }
    receiver
}

/// Refuses a status word with the overflow bit or any unknown bit set.
fn check_status(status_word: u32) -> Result<()> {
    if status_word & STATUS_STACK_OVERFLOW != 0 {
        return Err(Error::Gpu(format!(
            "BVH traversal overflowed its {MAX_STACK}-entry stack; results are unreliable"
        )));
    }
    if status_word != 0 {
        return Err(Error::Gpu(format!(
            "unknown status bits {status_word:#x} from the shaders"
        )));
    }
    Ok(())
}

/// Copies the mapped log-weights (and pairs) into `out`; returns the status word and the
/// work counters.
fn read_outputs(
    maps: &[Readback<'_>],
    want_pairs: bool,
    out: &mut WeighOutput,
) -> Result<[u32; 4]> {
    let view = |i: usize| {
        maps[i]
            .0
            .slice(..maps[i].1)
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading a mapped buffer failed: {e}")))
    };
    let weights = view(0)?;
    out.log_weights.clear();
    out.log_weights
        .extend_from_slice(bytemuck::cast_slice::<u8, f32>(&weights));
    drop(weights);
    let status = view(1)?;
    let mut words = [0u32; 4];
    words.copy_from_slice(bytemuck::cast_slice::<u8, u32>(&status));
    drop(status);
    out.pairs.clear();
    if want_pairs {
        let pairs = view(2)?;
        out.pairs
            .extend_from_slice(bytemuck::cast_slice::<u8, PairDistance>(&pairs));
    }
    Ok(words)
}
