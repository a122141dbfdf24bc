//! The streaming JSON-lines input: one measurement per line (schema below), decoded into a
//! [`Reading`] with errors that name the line and the field.
//!
//! ```text
//! {"t": 0.05, "joints": {"index_0": 0.1, ...}, "palm": {"p": [x, y, z], "q": [x, y, z, w]},
//!  "tactile": {"index_tip": true, "thumb_tip": 2.5}, "truth": {"p": [...], "q": [...]}}
//! ```
//!
//! - `t` (required): seconds, finite, never smaller than the previous line's.
//! - `joints` (required): radians (metres for prismatic joints) by name, every actuated joint
//!   of the hand (a missing one is an error, or held at its last value with `hold_missing`;
//!   mimic joints are computed from the URDF and may not be given). Names are renamed first
//!   ([`JsonLinesDecoder::with_renames`]); an unknown name is an error that says which
//!   prefix the line's names seem to carry.
//! - `palm` (optional): the palm (the URDF's root link) in the world, metres and a unit
//!   quaternion; a line without it keeps the previous line's palm (the world frame on the
//!   first line).
//! - `tactile` (optional): sensor name -> `true`/`false`, or a force (newtons; contact above
//!   the threshold). Sensors not given are not in contact.
//! - `truth` (optional): the object's true pose, passed through to the outputs.
//!
//! Blank lines are ignored. Any other field is an error (a typo must not drop data).

use std::collections::BTreeMap;

use glam::{Quat, Vec3};
use serde_json::{Map, Value};

use super::reading::{JointHold, JointNames, JointRenames, JointRole, Reading};
use super::time::seconds_to_nanos;
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// Largest accepted deviation of a quaternion's norm from 1 (the tracker's tolerance).
const UNIT_TOLERANCE: f64 = 1e-3;

/// The fields a line may have.
const FIELDS: [&str; 5] = ["t", "joints", "palm", "tactile", "truth"];

/// Options of the JSON-lines decoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JsonLinesOptions {
    /// Hold missing joints at their last values.
    pub hold_missing: bool,
    /// Contact threshold of numeric tactile values, newtons.
    pub tactile_threshold: f64,
}

/// A decoded line and the decoder state it leads to (see [`JsonLinesDecoder::commit`]).
#[derive(Clone, Debug)]
pub struct Decoded {
    /// The reading.
    pub reading: Reading,
    hold: JointHold,
}

/// Decodes lines in order; its state (last time, palm, held joints) advances only through
/// [`JsonLinesDecoder::commit`], so a line that the tracker refuses leaves no trace.
#[derive(Clone, Debug)]
pub struct JsonLinesDecoder {
    source: String,
    names: JointNames,
    sensors: Vec<String>,
    options: JsonLinesOptions,
    hold: JointHold,
    last_t: Option<f64>,
    palm: Pose,
}

fn number(value: &Value, what: &str) -> std::result::Result<f64, String> {
    value
        .as_f64()
        .ok_or_else(|| format!("expected a number ({what}), got {}", kind(value)))
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// `[x, y, z]`-like arrays of `n` numbers.
fn numbers(value: &Value, n: usize) -> std::result::Result<Vec<f64>, String> {
    let Some(items) = value.as_array().filter(|a| a.len() == n) else {
        return Err(format!(
            "expected an array of {n} numbers, got {}",
            kind(value)
        ));
    };
    items
        .iter()
        .map(|v| number(v, "array element"))
        .collect::<std::result::Result<Vec<f64>, String>>()
}

/// A `{"p": [x, y, z], "q": [x, y, z, w]}` pose; `Err((field, reason))`.
fn pose(value: &Value, name: &str) -> std::result::Result<Pose, (String, String)> {
    let Some(map) = value.as_object() else {
        return Err((
            name.into(),
            format!(
                "expected {{\"p\": [x, y, z], \"q\": [x, y, z, w]}}, got {}",
                kind(value)
            ),
        ));
    };
    if let Some(k) = map.keys().find(|k| *k != "p" && *k != "q") {
        return Err((
            format!("{name}.{k}"),
            "unknown field (expected p, q)".into(),
        ));
    }
    let get = |k: &str, n: usize| {
        let v = map
            .get(k)
            .ok_or_else(|| (format!("{name}.{k}"), "is missing".to_owned()))?;
        numbers(v, n).map_err(|r| (format!("{name}.{k}"), r))
    };
    let p = get("p", 3)?;
    let q = get("q", 4)?;
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err((
            format!("{name}.q"),
            format!("quaternion has norm {norm}, expected 1 (order x, y, z, w)"),
        ));
    }
    let f = |x: f64| x as f32;
    let pose = Pose {
        rotation: Quat::from_xyzw(f(q[0]), f(q[1]), f(q[2]), f(q[3])),
        translation: Vec3::new(f(p[0]), f(p[1]), f(p[2])),
    };
    if !pose.is_finite() {
        return Err((name.into(), "does not fit 32-bit floats".into()));
    }
    Ok(pose)
}

impl JsonLinesDecoder {
    /// A decoder for `hand`; `source` (a file name or `stdin`) names the input in errors.
    pub fn new(hand: &HandModel, source: impl Into<String>, options: JsonLinesOptions) -> Self {
        let names = JointNames::new(hand);
        Self {
            source: source.into(),
            hold: JointHold::new(&names),
            names,
            sensors: hand.sensors.iter().map(|s| s.name.clone()).collect(),
            options,
            last_t: None,
            palm: Pose::IDENTITY,
        }
    }

    fn error(&self, line: usize, field: &str, reason: impl Into<String>) -> Error {
        let at = if field.is_empty() {
            format!("{}:{line}", self.source)
        } else {
            format!("{}:{line}: field '{field}'", self.source)
        };
        Error::invalid(at, reason)
    }

    /// Decodes line `line` (1-based); `Ok(None)` for a blank line. Errors name the line and
    /// the field: malformed JSON, an unknown field, a missing or mistyped value, time going
    /// back, an unknown / mimic / missing joint, an unknown sensor, a non-unit quaternion.
    pub fn decode(&self, line: usize, text: &str) -> Result<Option<Decoded>> {
        if text.trim().is_empty() {
            return Ok(None);
        }
        let value: Value = serde_json::from_str(text)
            .map_err(|e| self.error(line, "", format!("malformed JSON: {e}")))?;
        let Value::Object(map) = value else {
            return Err(self.error(
                line,
                "",
                format!("expected a JSON object, got {}", kind(&value)),
            ));
        };
        if let Some(k) = map.keys().find(|k| !FIELDS.contains(&k.as_str())) {
            return Err(self.error(
                line,
                k,
                format!("unknown field (a line has {})", FIELDS.join(", ")),
            ));
        }
        let t = self.time(line, &map)?;
        let joints = self.joints(line, &map)?;
        let palm = match map.get("palm") {
            None => self.palm,
            Some(v) => pose(v, "palm").map_err(|(f, r)| self.error(line, &f, r))?,
        };
        let truth = match map.get("truth") {
            None => None,
            Some(v) => Some(pose(v, "truth").map_err(|(f, r)| self.error(line, &f, r))?),
        };
        let tactile = self.tactile(line, &map)?;
        let mut hold = self.hold.clone();
        let joints = hold.merge(
            &self.names,
            &joints,
            self.options.hold_missing,
            &format!("{}:{line}: field 'joints'", self.source),
        )?;
        let stamp_ns = seconds_to_nanos(t).map_err(|e| self.error(line, "t", e.to_string()))?;
        Ok(Some(Decoded {
            reading: Reading {
                t,
                stamp_ns,
                joints,
                palm_world: palm,
                tactile,
                truth,
                line: Some(line),
            },
            hold,
        }))
    }

    /// The same decoder with incoming joint names renamed by `renames` (`--joint-map`,
    /// `--joint-prefix`) before they are matched to the hand.
    pub fn with_renames(mut self, renames: JointRenames) -> Self {
        self.names = self.names.renamed(renames);
        self
    }

    /// Makes `decoded` the previous line (its time, palm and held joints).
    pub fn commit(&mut self, decoded: Decoded) -> Reading {
        self.last_t = Some(decoded.reading.t);
        self.palm = decoded.reading.palm_world;
        self.hold = decoded.hold;
        decoded.reading
    }

    /// Joints held before any line gave them (with `hold_missing`).
    pub fn never_received(&self) -> &std::collections::BTreeSet<String> {
        &self.hold.never_seen_held
    }

    fn time(&self, line: usize, map: &Map<String, Value>) -> Result<f64> {
        let Some(v) = map.get("t") else {
            return Err(self.error(line, "t", "is missing (seconds)"));
        };
        let t = number(v, "seconds").map_err(|r| self.error(line, "t", r))?;
        if let Some(last) = self.last_t {
            if t < last {
                return Err(self.error(line, "t", format!("time went back: {t} s after {last} s")));
            }
        }
        Ok(t)
    }

    fn joints(&self, line: usize, map: &Map<String, Value>) -> Result<Vec<Option<f32>>> {
        let Some(v) = map.get("joints") else {
            return Err(self.error(line, "joints", "is missing (radians by joint name)"));
        };
        let Some(named) = v.as_object() else {
            return Err(self.error(
                line,
                "joints",
                format!(
                    "expected an object of joint name -> radians, got {}",
                    kind(v)
                ),
            ));
        };
        let mut values = vec![None; self.names.actuated().len()];
        for (name, value) in named {
            let field = format!("joints.{name}");
            let slot =
                match self.names.role(name) {
                    JointRole::Actuated(slot) => slot,
                    JointRole::Mimic => return Err(self.error(
                        line,
                        &field,
                        "is a mimic joint: it is computed from the URDF, give only actuated joints",
                    )),
                    JointRole::Fixed => {
                        return Err(self.error(
                            line,
                            &field,
                            "is a fixed joint: give only actuated joints",
                        ))
                    }
                    JointRole::Unknown => {
                        let hint = self
                            .names
                            .prefix_hint(named.keys().map(String::as_str))
                            .map_or(String::new(), |h| format!("; {h}"));
                        return Err(self.error(
                            line,
                            &field,
                            format!(
                                "is not a joint of the hand (actuated joints: {}){hint}",
                                self.names.actuated().join(", ")
                            ),
                        ));
                    }
                };
            let x = number(value, "radians").map_err(|r| self.error(line, &field, r))?;
            let x32 = x as f32;
            if !x32.is_finite() {
                return Err(self.error(line, &field, format!("{x} does not fit a 32-bit float")));
            }
            values[slot] = Some(x32);
        }
        Ok(values)
    }

    fn tactile(&self, line: usize, map: &Map<String, Value>) -> Result<BTreeMap<String, bool>> {
        let mut out = BTreeMap::new();
        let Some(v) = map.get("tactile") else {
            return Ok(out);
        };
        let Some(named) = v.as_object() else {
            return Err(self.error(
                line,
                "tactile",
                format!(
                    "expected an object of sensor name -> true/false or force, got {}",
                    kind(v)
                ),
            ));
        };
        for (name, value) in named {
            let field = format!("tactile.{name}");
            if !self.sensors.contains(name) {
                return Err(self.error(
                    line,
                    &field,
                    format!(
                        "is not a tactile sensor of the hand (sensors: {})",
                        self.sensors.join(", ")
                    ),
                ));
            }
            let active = match value {
                Value::Bool(b) => *b,
                Value::Number(_) => {
                    number(value, "newtons").map_err(|r| self.error(line, &field, r))?
                        > self.options.tactile_threshold
                }
                other => {
                    return Err(self.error(
                        line,
                        &field,
                        format!(
                            "expected true/false or a force in newtons, got {}",
                            kind(other)
                        ),
                    ))
                }
            };
            out.insert(name.clone(), active);
        }
        Ok(out)
    }
}
