//! The tracker's input as both input formats deliver it: one [`Reading`] per tracker step,
//! with the joints already matched by name to the hand's actuated joints ([`JointNames`],
//! [`JointHold`]), after the renames of [`JointRenames`] (`--joint-map`, `--joint-prefix`).
//! The tracker itself only ever sees the [`Measurement`] of a reading.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use crate::filter::{JointReading, Measurement};
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// One tracker step's input.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// Tracker time: seconds since the input's origin (MCAP: the first stamp of a message
    /// carrying the hand's joints, rounded down to a whole second; JSON lines: 0, the `t` as
    /// given).
    pub t: f64,
    /// The absolute stamp, nanoseconds (`origin + t`, exact for MCAP input).
    pub stamp_ns: i64,
    /// Actuated joints in the hand's documented order, radians or metres.
    pub joints: Vec<f32>,
    /// The palm (the hand's root link) in the world.
    pub palm_world: Pose,
    /// Tactile sensors by name: in contact or not.
    pub tactile: BTreeMap<String, bool>,
    /// The object's true pose, when the input knows it (a simulated recording).
    pub truth: Option<Pose>,
    /// 1-based line of a JSON-lines input.
    pub line: Option<usize>,
}

impl Reading {
    /// The tracker's measurement.
    pub fn measurement(&self) -> Measurement {
        Measurement {
            t: self.t,
            joints: JointReading::Ordered(self.joints.clone()),
            palm_world: self.palm_world,
            tactile: self.tactile.clone(),
        }
    }
}

/// What a joint name means for a hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointRole {
    /// An actuated joint: its slot in the documented order.
    Actuated(usize),
    /// A mimic joint: computed from the URDF, never read.
    Mimic,
    /// A fixed joint.
    Fixed,
    /// Not a joint of the hand.
    Unknown,
}

/// How incoming joint names become the hand's: a name found in `map` (as received) is
/// renamed by it; any other name that starts with `prefix` loses the prefix. A driver that
/// publishes `rh_index_mcp` for the URDF's `index_mcp` needs `prefix: Some("rh_")`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointRenames {
    /// A prefix stripped from incoming names (`--joint-prefix`).
    pub prefix: Option<String>,
    /// Incoming name -> the hand's name, applied before the prefix (`--joint-map`).
    pub map: BTreeMap<String, String>,
}

impl JointRenames {
    /// The hand's name for the incoming `name`.
    pub fn apply<'a>(&'a self, name: &'a str) -> &'a str {
        if let Some(to) = self.map.get(name) {
            return to;
        }
        match &self.prefix {
            Some(p) if !p.is_empty() => name.strip_prefix(p.as_str()).unwrap_or(name),
            _ => name,
        }
    }

    /// Parses a `--joint-map` file: one JSON object of incoming name -> the hand's name,
    /// e.g. `{"rh_FFJ3": "index_mcp", "rh_THJ5": "thumb_abd"}`. `source` names the file in
    /// errors.
    pub fn parse_map(source: &str, text: &str) -> Result<BTreeMap<String, String>> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            Error::invalid(
                format!("--joint-map {source}:{}:{}", e.line(), e.column()),
                format!("malformed JSON: {e}"),
            )
        })?;
        let Some(object) = value.as_object() else {
            return Err(Error::invalid(
                format!("--joint-map {source}"),
                "expected a JSON object of incoming name -> the hand's joint name",
            ));
        };
        let mut map = BTreeMap::new();
        for (from, to) in object {
            let Some(to) = to.as_str() else {
                return Err(Error::invalid(
                    format!("--joint-map {source}: '{from}'"),
                    "expected a joint name (a string)",
                ));
            };
            map.insert(from.clone(), to.to_owned());
        }
        Ok(map)
    }

    /// Reads and parses a `--joint-map` file ([`JointRenames::parse_map`]).
    pub fn read_map(path: &Path) -> Result<BTreeMap<String, String>> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse_map(&path.display().to_string(), &text)
    }
}

/// Joint names of a hand and their roles.
#[derive(Clone, Debug)]
pub struct JointNames {
    roles: HashMap<String, JointRole>,
    actuated: Vec<String>,
    limits: Vec<(f32, f32)>,
    renames: JointRenames,
}

impl JointNames {
    /// The names of `hand`'s joints.
    pub fn new(hand: &HandModel) -> Self {
        let mut roles = HashMap::new();
        for joint in &hand.joints {
            let role = if joint.mimic.is_some() {
                JointRole::Mimic
            } else if joint.kind == crate::hand::JointKind::Fixed {
                JointRole::Fixed
            } else {
                JointRole::Unknown // replaced below for actuated joints
            };
            roles.insert(joint.name.clone(), role);
        }
        let actuated: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
        for (slot, name) in actuated.iter().enumerate() {
            roles.insert(name.clone(), JointRole::Actuated(slot));
        }
        Self {
            roles,
            actuated,
            limits: hand.joint_limits(),
            renames: JointRenames::default(),
        }
    }

    /// The same names, with incoming names renamed by `renames` before they are matched.
    pub fn renamed(mut self, renames: JointRenames) -> Self {
        self.renames = renames;
        self
    }

    /// The role of the incoming name `name` (after the renames).
    pub fn role(&self, name: &str) -> JointRole {
        let name = self.renames.apply(name);
        self.roles.get(name).copied().unwrap_or(JointRole::Unknown)
    }

    /// A hint for names that match no actuated joint: the prefix that most of `carried`
    /// would lose to match the hand's actuated joints (`rh_index_mcp` -> `index_mcp`:
    /// "--joint-prefix rh_"), else the prefix all of them share, else `None`.
    pub fn prefix_hint<'a>(&self, carried: impl IntoIterator<Item = &'a str>) -> Option<String> {
        let carried: Vec<&str> = carried.into_iter().collect();
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for name in &carried {
            for joint in &self.actuated {
                if name.len() > joint.len() && name.ends_with(joint.as_str()) {
                    *counts.entry(&name[..name.len() - joint.len()]).or_default() += 1;
                }
            }
        }
        // The most frequent prefix; among equally frequent ones the longest.
        if let Some((prefix, _)) = counts.iter().max_by_key(|(p, n)| (**n, p.len())) {
            return Some(format!(
                "the names carry the prefix '{prefix}' before the hand's joint names: \
                 --joint-prefix {prefix}"
            ));
        }
        let first = carried.first()?;
        let shared = carried.iter().fold(first.len(), |n, name| {
            first
                .bytes()
                .zip(name.bytes())
                .take(n)
                .take_while(|(a, b)| a == b)
                .count()
        });
        let mut end = shared;
        while !first.is_char_boundary(end) {
            end -= 1;
        }
        let shared = &first[..end];
        (carried.len() > 1 && !shared.is_empty()).then(|| {
            format!(
                "the names share the prefix '{shared}' (--joint-prefix strips a prefix, \
                 --joint-map renames by a file)"
            )
        })
    }

    /// The error of actuated joints that no message gave: names them, the names the
    /// messages carry (`carried`) and a prefix hint ([`JointNames::prefix_hint`]).
    pub fn never_received_error(
        &self,
        field: &str,
        missing: &[&str],
        carried: &BTreeSet<String>,
    ) -> Error {
        const SHOWN: usize = 24;
        let mut listed: Vec<&str> = carried.iter().map(String::as_str).take(SHOWN).collect();
        if carried.len() > SHOWN {
            listed.push("...");
        }
        let hint = self
            .prefix_hint(carried.iter().map(String::as_str))
            .unwrap_or_else(|| {
                "--joint-prefix P strips a prefix from the incoming names, --joint-map F \
                 renames them by a file"
                    .to_owned()
            });
        Error::invalid(
            field,
            format!(
                "actuated joints never received: {} (the messages carry {} names: {}); {hint}",
                missing.join(", "),
                carried.len(),
                if listed.is_empty() {
                    "none".to_owned()
                } else {
                    listed.join(", ")
                }
            ),
        )
    }

    /// The actuated joint names, documented order.
    pub fn actuated(&self) -> &[String] {
        &self.actuated
    }

    /// Every actuated joint at 0 clamped into its limits: what a joint never received is
    /// held at.
    pub fn rest(&self) -> Vec<f32> {
        self.limits
            .iter()
            .map(|&(lo, hi)| 0f32.clamp(lo, hi))
            .collect()
    }

    /// Names of the slots not set in `given`.
    pub fn missing(&self, given: &[bool]) -> Vec<&str> {
        self.actuated
            .iter()
            .zip(given)
            .filter(|(_, &g)| !g)
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

/// The latest value of every actuated joint, for `--hold-missing` (a joint absent from a
/// message keeps its last value; one never received is held at 0 clamped into its limits).
#[derive(Clone, Debug)]
pub struct JointHold {
    values: Vec<f32>,
    seen: Vec<bool>,
    /// Joints that were held before any value arrived (reported once).
    pub never_seen_held: BTreeSet<String>,
}

impl JointHold {
    /// Nothing received yet.
    pub fn new(names: &JointNames) -> Self {
        Self {
            values: names.rest(),
            seen: vec![false; names.actuated.len()],
            never_seen_held: BTreeSet::new(),
        }
    }

    /// Merges one message (`Some` where it gave a value) and returns the full vector.
    /// Without `hold`, a missing joint is an error naming every missing one (`field`
    /// names the message).
    pub fn merge(
        &mut self,
        names: &JointNames,
        values: &[Option<f32>],
        hold: bool,
        field: &str,
    ) -> Result<Vec<f32>> {
        let given: Vec<bool> = values.iter().map(Option::is_some).collect();
        if !hold && given.iter().any(|g| !g) {
            return Err(Error::invalid(
                field,
                format!(
                    "missing actuated joints: {} (--hold-missing holds their last values)",
                    names.missing(&given).join(", ")
                ),
            ));
        }
        for (slot, v) in values.iter().enumerate() {
            if let Some(v) = v {
                self.values[slot] = *v;
                self.seen[slot] = true;
            } else if !self.seen[slot] {
                self.never_seen_held.insert(names.actuated[slot].clone());
            }
        }
        Ok(self.values.clone())
    }
}
