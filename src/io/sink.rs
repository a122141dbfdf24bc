//! Where estimates go: the [`EstimateSink`] trait, one call per tracker step, and the
//! JSON-lines sink ([`JsonLinesSink`], one flushed line per step; schema below). The MCAP
//! sink is [`super::scene::McapSink`].
//!
//! An estimate line (`null` fields are left out):
//!
//! ```text
//! {"line": 3, "t": 0.1, "stamp_ns": 100000000,
//!  "pose": {"p": [x, y, z], "q": [x, y, z, w]}, "covariance": [[6 numbers] x 6],
//!  "ess": 187.2, "plausible": true, "plausible_now": true, "acquired": true,
//!  "contradicting_links": [{"link": "index_2", "distance_m": -0.0012}],
//!  "log_likelihood": -3.1, "best_log_likelihood": -2.9, "switched": false,
//!  "recovered": false, "contacts": 7, "mean": {"p": [...], "q": [...]},
//!  "truth": {"p": [...], "q": [...]}}
//! ```
//!
//! `line`: the input line (JSON-lines input only). `t`: the tracker's time, seconds since
//! the input's origin. `stamp_ns`: the absolute stamp. `pose`: the estimate `T_WO`.
//! `covariance`: of the cloud, `[v (m), ω (rad)]` about the mean, in the mean's axes (see
//! [`crate::filter::Estimate`]; [`super::scene::ros_covariance`] maps it to ROS's world-axis
//! convention). `truth`: when the input knows it. A line the tracker could
//! not use is answered by `{"line": n, "error": "..."}` (JSON-lines input, `--on-error skip`),
//! so a process that pipes lines in always reads one line back per line.

use std::io::Write;

use serde::Serialize;

use super::reading::Reading;
use crate::filter::Estimate;
use crate::pose::Pose;
use crate::{Error, Result};

/// One tracker step: its input, its estimate and the particles after it.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    /// The input.
    pub reading: &'a Reading,
    /// The estimate.
    pub estimate: &'a Estimate,
    /// The particles (object poses in the world) after the step.
    pub particles: &'a [Pose],
}

/// A destination of estimates.
pub trait EstimateSink {
    /// Writes one step.
    fn write(&mut self, step: &Step<'_>) -> Result<()>;
    /// Reports a line that produced no estimate (JSON-lines input). Default: nothing.
    fn error(&mut self, _line: usize, _message: &str) -> Result<()> {
        Ok(())
    }
    /// Completes the output (flushes, writes an index).
    fn finish(&mut self) -> Result<()>;
}

/// A pose as `{"p": [x, y, z], "q": [x, y, z, w]}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PoseJson {
    /// Translation, metres.
    pub p: [f32; 3],
    /// Rotation quaternion `[x, y, z, w]`.
    pub q: [f32; 4],
}

impl From<&Pose> for PoseJson {
    fn from(pose: &Pose) -> Self {
        Self {
            p: pose.translation.to_array(),
            q: pose.rotation.to_array(),
        }
    }
}

/// A link that penetrates the object at the estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkJson {
    /// Link name.
    pub link: String,
    /// Its signed distance, metres (negative).
    pub distance_m: f32,
}

/// An estimate line (module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EstimateLine {
    /// Input line (JSON-lines input).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// Tracker time, seconds.
    pub t: f64,
    /// Absolute stamp, nanoseconds.
    pub stamp_ns: i64,
    /// The estimate.
    pub pose: PoseJson,
    /// 6x6 covariance `[v, ω]`.
    pub covariance: [[f32; 6]; 6],
    /// Effective sample size.
    pub ess: f32,
    /// Plausible over the last k steps.
    pub plausible: bool,
    /// Plausible this step.
    pub plausible_now: bool,
    /// The object has been found.
    pub acquired: bool,
    /// Penetrating links, worst first.
    pub contradicting_links: Vec<LinkJson>,
    /// Log-likelihood of the estimate.
    pub log_likelihood: f32,
    /// Log-likelihood of the best particle.
    pub best_log_likelihood: f32,
    /// The estimate moved to a new best particle.
    pub switched: bool,
    /// The cloud was re-spread.
    pub recovered: bool,
    /// Contacts of the prediction.
    pub contacts: usize,
    /// Weighted mean pose of the cloud.
    pub mean: PoseJson,
    /// The true pose, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<PoseJson>,
}

impl EstimateLine {
    /// The line of a step.
    pub fn new(step: &Step<'_>) -> Self {
        let e = step.estimate;
        Self {
            line: step.reading.line,
            t: e.t,
            stamp_ns: step.reading.stamp_ns,
            pose: (&e.pose).into(),
            covariance: e.covariance,
            ess: e.ess,
            plausible: e.plausible,
            plausible_now: e.plausible_now,
            acquired: e.acquired,
            contradicting_links: e
                .contradicting_links
                .iter()
                .map(|(link, d)| LinkJson {
                    link: link.clone(),
                    distance_m: *d,
                })
                .collect(),
            log_likelihood: e.log_likelihood,
            best_log_likelihood: e.best_log_likelihood,
            switched: e.switched,
            recovered: e.recovered,
            contacts: e.contacts,
            mean: (&e.mean).into(),
            truth: step.reading.truth.as_ref().map(PoseJson::from),
        }
    }
}

#[derive(Serialize)]
struct ErrorLine<'a> {
    line: usize,
    error: &'a str,
}

/// JSON lines to any writer (a file, stdout), flushed after every line.
pub struct JsonLinesSink<W: Write> {
    out: W,
    name: String,
}

impl<W: Write> JsonLinesSink<W> {
    /// A sink writing to `out`; `name` (a path or `stdout`) names it in errors.
    pub fn new(out: W, name: impl Into<String>) -> Self {
        Self {
            out,
            name: name.into(),
        }
    }

    fn line<T: Serialize>(&mut self, value: &T) -> Result<()> {
        let text = serde_json::to_string(value)
            .map_err(|e| Error::invalid(self.name.clone(), e.to_string()))?;
        writeln!(self.out, "{text}")
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::io(self.name.clone(), e))
    }
}

impl<W: Write> EstimateSink for JsonLinesSink<W> {
    fn write(&mut self, step: &Step<'_>) -> Result<()> {
        self.line(&EstimateLine::new(step))
    }

    fn error(&mut self, line: usize, message: &str) -> Result<()> {
        self.line(&ErrorLine {
            line,
            error: message,
        })
    }

    fn finish(&mut self) -> Result<()> {
        self.out
            .flush()
            .map_err(|e| Error::io(self.name.clone(), e))
    }
}
