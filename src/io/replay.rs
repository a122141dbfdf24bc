//! The loop between an input and the tracker: readings in, one [`Tracker::step`] each,
//! estimates out to every sink. [`track_readings`] runs a decoded recording;
//! [`track_stream`] streams JSON lines (one line in, one line out, flushed), with a policy for
//! bad lines.

use std::io::BufRead;
use std::time::Instant;

use super::jsonl::JsonLinesDecoder;
use super::reading::Reading;
use super::sink::{EstimateSink, Step};
use crate::filter::{Estimate, Tracker};
use crate::{Error, Result};

/// What to do with a line that cannot be used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnError {
    /// Report it (stderr and an error line) and go on with the next line.
    Skip,
    /// Report it and stop with the error.
    Stop,
}

/// Counts of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// Tracker steps.
    pub steps: usize,
    /// Lines skipped (`OnError::Skip`).
    pub skipped: usize,
    /// Wall-clock seconds inside `Tracker::step`.
    pub step_seconds: f64,
    /// Times of the first and the last step, seconds.
    pub span: Option<(f64, f64)>,
}

impl RunSummary {
    /// Seconds of input between the first and the last step.
    pub fn input_seconds(&self) -> f64 {
        self.span.map_or(0.0, |(a, b)| b - a)
    }
}

fn timed_step(
    tracker: &mut Tracker,
    reading: &Reading,
    summary: &mut RunSummary,
) -> Result<Estimate> {
    let start = Instant::now();
    let estimate = tracker.step(&reading.measurement())?;
    summary.step_seconds += start.elapsed().as_secs_f64();
    summary.steps += 1;
    let first = summary.span.map_or(reading.t, |(a, _)| a);
    summary.span = Some((first, reading.t));
    Ok(estimate)
}

fn emit(
    sinks: &mut [&mut dyn EstimateSink],
    reading: &Reading,
    estimate: &Estimate,
    particles: &[crate::pose::Pose],
) -> Result<()> {
    let step = Step {
        reading,
        estimate,
        particles,
    };
    for sink in sinks.iter_mut() {
        sink.write(&step)?;
    }
    Ok(())
}

/// Steps the tracker on every reading (in order) and writes each estimate to every sink; a
/// step the tracker refuses is an error naming the reading's time. The sinks are finished.
pub fn track_readings(
    tracker: &mut Tracker,
    readings: &[Reading],
    sinks: &mut [&mut dyn EstimateSink],
) -> Result<RunSummary> {
    let mut summary = RunSummary::default();
    for reading in readings {
        let estimate = timed_step(tracker, reading, &mut summary)
            .map_err(|e| Error::invalid(format!("step at t = {} s", reading.t), e.to_string()))?;
        emit(sinks, reading, &estimate, tracker.particles())?;
    }
    for sink in sinks.iter_mut() {
        sink.finish()?;
    }
    Ok(summary)
}

/// Streams JSON lines from `input`: each line is decoded, stepped and written before the
/// next is read. A bad line (undecodable, or refused by the tracker) is passed to `report`
/// and to every sink's [`EstimateSink::error`]; then `on_error` decides. The tracker and the
/// decoder keep their state across a skipped line. The sinks are finished.
pub fn track_stream(
    tracker: &mut Tracker,
    input: impl BufRead,
    decoder: &mut JsonLinesDecoder,
    sinks: &mut [&mut dyn EstimateSink],
    on_error: OnError,
    report: &mut dyn FnMut(&str),
    source: &str,
) -> Result<RunSummary> {
    let mut summary = RunSummary::default();
    for (index, text) in input.lines().enumerate() {
        let line = index + 1;
        let text = text.map_err(|e| Error::io(source, e))?;
        let decoded = match decoder.decode(line, &text) {
            Ok(Some(decoded)) => decoded,
            Ok(None) => continue,
            Err(error) => {
                handle(error, line, sinks, on_error, report, &mut summary)?;
                continue;
            }
        };
        let estimate = match timed_step(tracker, &decoded.reading, &mut summary) {
            Ok(estimate) => estimate,
            Err(error) => {
                let error = Error::invalid(format!("{source}:{line}"), error.to_string());
                handle(error, line, sinks, on_error, report, &mut summary)?;
                continue;
            }
        };
        let reading = decoder.commit(decoded);
        emit(sinks, &reading, &estimate, tracker.particles())?;
    }
    for sink in sinks.iter_mut() {
        sink.finish()?;
    }
    Ok(summary)
}

/// Reports a bad line and applies the policy.
fn handle(
    error: Error,
    line: usize,
    sinks: &mut [&mut dyn EstimateSink],
    on_error: OnError,
    report: &mut dyn FnMut(&str),
    summary: &mut RunSummary,
) -> Result<()> {
    let message = error.to_string();
    report(&message);
    for sink in sinks.iter_mut() {
        sink.error(line, &message)?;
    }
    match on_error {
        OnError::Skip => {
            summary.skipped += 1;
            Ok(())
        }
        OnError::Stop => Err(error),
    }
}
