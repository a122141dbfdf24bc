//! A TF buffer (ROS `tf2` semantics): every frame has at most one parent; transforms from
//! `/tf_static` hold at all times, those from `/tf` are interpolated between their stamps
//! (linear translation, slerp rotation) and not extrapolated. A lookup composes the chain
//! between two frames through their closest common ancestor, in `f64`.
//!
//! A lookup at exactly a sample's stamp returns that sample unchanged (no interpolation
//! arithmetic), and a chain is composed from its first transform on (no identity in front),
//! so a recording of one exact transform per step reads back bit for bit.

use std::collections::{HashMap, HashSet};

use glam::{DQuat, DVec3};

use crate::pose::Pose;
use crate::{Error, Result};

/// A rigid transform in `f64` (same convention as [`Pose`]: child to parent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform64 {
    /// Rotation (unit quaternion).
    pub rotation: DQuat,
    /// Translation, metres.
    pub translation: DVec3,
}

impl Transform64 {
    /// `self · other`.
    pub fn mul(&self, other: &Transform64) -> Transform64 {
        Transform64 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// The inverse.
    pub fn inverse(&self) -> Transform64 {
        let inv = self.rotation.conjugate();
        Transform64 {
            rotation: inv,
            translation: -(inv * self.translation),
        }
    }

    /// As a [`Pose`] (each component rounded to `f32`; no renormalisation, so an `f32` pose
    /// recorded as `f64` comes back unchanged).
    pub fn to_pose(&self) -> Pose {
        let q = self.rotation;
        Pose {
            rotation: glam::Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32),
            translation: self.translation.as_vec3(),
        }
    }

    /// From a [`Pose`], exactly.
    pub fn from_pose(pose: &Pose) -> Transform64 {
        let q = pose.rotation;
        Transform64 {
            rotation: DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()),
            translation: pose.translation.as_dvec3(),
        }
    }
}

/// One stamped transform of an edge.
#[derive(Clone, Copy, Debug)]
struct Sample {
    nanos: i64,
    transform: Transform64,
}

/// The transforms of one child frame in its parent.
#[derive(Clone, Debug)]
struct Edge {
    parent: String,
    is_static: bool,
    samples: Vec<Sample>,
}

/// A resolved chain between two frames (see [`TfBuffer::chain`]).
#[derive(Clone, Debug)]
pub struct Chain {
    /// The frames below the common ancestor on the way to `from` (each stands for its
    /// transform in its parent), nearest the ancestor first.
    to_from: Vec<String>,
    /// The same from the common ancestor down to `to`.
    to_target: Vec<String>,
    description: String,
}

impl Chain {
    /// The chain in words, e.g. `world -> arm -> palm`.
    pub fn description(&self) -> &str {
        &self.description
    }
}

/// Why a lookup has no answer at a time.
#[derive(Clone, Debug, PartialEq)]
pub enum LookupGap {
    /// Before the first transform of a dynamic edge (`frame`'s, whose first stamp is given).
    Before {
        /// The child frame of the edge.
        frame: String,
        /// Its first stamp, nanoseconds.
        first: i64,
    },
    /// After the last one.
    After {
        /// The child frame of the edge.
        frame: String,
        /// Its last stamp, nanoseconds.
        last: i64,
    },
}

/// All transforms of a recording.
#[derive(Clone, Debug, Default)]
pub struct TfBuffer {
    edges: HashMap<String, Edge>,
}

/// Largest accepted deviation of a TF quaternion's norm from 1 (tf2 refuses unnormalised ones).
pub const TF_QUAT_TOLERANCE: f64 = 1e-3;

impl TfBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `child`'s pose in `parent` at `nanos`; `source` (topic and stamp) names it in
    /// errors. Errors: a non-finite or non-unit transform, a frame with two parents, an edge
    /// both static and dynamic, empty frame names.
    pub fn insert(
        &mut self,
        parent: &str,
        child: &str,
        nanos: i64,
        transform: Transform64,
        is_static: bool,
        source: &str,
    ) -> Result<()> {
        let field = || format!("{source}: transform '{parent}' -> '{child}'");
        if parent.is_empty() || child.is_empty() {
            return Err(Error::invalid(field(), "frame names must not be empty"));
        }
        if parent == child {
            return Err(Error::invalid(field(), "a frame cannot be its own parent"));
        }
        if !transform.translation.is_finite() || !transform.rotation.is_finite() {
            return Err(Error::invalid(field(), "is not finite"));
        }
        let norm = transform.rotation.length();
        if (norm - 1.0).abs() > TF_QUAT_TOLERANCE {
            return Err(Error::invalid(
                field(),
                format!("rotation quaternion has norm {norm}, expected 1"),
            ));
        }
        let edge = self.edges.entry(child.to_owned()).or_insert_with(|| Edge {
            parent: parent.to_owned(),
            is_static,
            samples: Vec::new(),
        });
        if edge.parent != parent {
            return Err(Error::invalid(
                field(),
                format!(
                    "frame '{child}' already has the parent '{}': a TF frame has one parent",
                    edge.parent
                ),
            ));
        }
        if edge.is_static != is_static {
            return Err(Error::invalid(
                field(),
                "is published both on /tf_static and on /tf",
            ));
        }
        let sample = Sample { nanos, transform };
        if is_static {
            // A static transform is valid at all times; a later one replaces it.
            edge.samples.clear();
        }
        edge.samples.push(sample);
        Ok(())
    }

    /// Sorts every edge's samples by stamp (stable: equal stamps keep their order, and a
    /// lookup uses the last of them). Call once after the last [`TfBuffer::insert`].
    pub fn finish(&mut self) {
        for edge in self.edges.values_mut() {
            edge.samples.sort_by_key(|s| s.nanos);
        }
    }

    /// Every frame named so far, sorted.
    pub fn frames(&self) -> Vec<String> {
        let mut set: HashSet<&str> = HashSet::new();
        for (child, edge) in &self.edges {
            set.insert(child);
            set.insert(&edge.parent);
        }
        let mut frames: Vec<String> = set.into_iter().map(str::to_owned).collect();
        frames.sort();
        frames
    }

    /// `frame` and its ancestors, nearest first.
    fn ancestry(&self, frame: &str) -> Vec<String> {
        let mut out = vec![frame.to_owned()];
        while let Some(edge) = self.edges.get(out.last().expect("non-empty")) {
            if out.contains(&edge.parent) {
                break; // a cycle: stop; the chain search reports no common ancestor.
            }
            out.push(edge.parent.clone());
        }
        out
    }

    /// The chain that gives `to`'s pose in `from` (e.g. from `world` to the palm). Errors
    /// name both frames: an unknown frame (listing the known ones), or two frames in
    /// different trees (naming each tree's root).
    pub fn chain(&self, from: &str, to: &str) -> Result<Chain> {
        let frames = self.frames();
        let field = format!("TF chain '{from}' -> '{to}'");
        for frame in [from, to] {
            if !frames.iter().any(|f| f == frame) {
                return Err(Error::invalid(
                    field,
                    format!(
                        "frame '{frame}' is not on /tf or /tf_static (frames there: {})",
                        if frames.is_empty() {
                            "none".to_owned()
                        } else {
                            frames.join(", ")
                        }
                    ),
                ));
            }
        }
        let up_from = self.ancestry(from);
        let up_to = self.ancestry(to);
        let Some((i, j)) = up_from
            .iter()
            .enumerate()
            .find_map(|(i, f)| up_to.iter().position(|t| t == f).map(|j| (i, j)))
        else {
            return Err(Error::invalid(
                field,
                format!(
                    "no chain connects them: '{from}' is in the tree of '{}' ({}), '{to}' in \
                     the tree of '{}' ({})",
                    up_from.last().expect("non-empty"),
                    up_from.join(" -> "),
                    up_to.last().expect("non-empty"),
                    up_to.join(" -> ")
                ),
            ));
        };
        // Frames below the ancestor, nearest the ancestor first.
        let to_from: Vec<String> = up_from[..i].iter().rev().cloned().collect();
        let to_target: Vec<String> = up_to[..j].iter().rev().cloned().collect();
        let mut words: Vec<&str> = up_from[..=i].iter().map(String::as_str).collect();
        words.extend(to_target.iter().map(String::as_str));
        let description = words.join(" -> ");
        Ok(Chain {
            to_from,
            to_target,
            description,
        })
    }

    /// The first and last stamps at which every dynamic edge of `chain` has transforms
    /// (`None` for a chain of static transforms only).
    pub fn coverage(&self, chain: &Chain) -> Option<(i64, i64)> {
        let mut range: Option<(i64, i64)> = None;
        for frame in chain.to_from.iter().chain(&chain.to_target) {
            let edge = &self.edges[frame];
            if edge.is_static {
                continue;
            }
            let (a, b) = (
                edge.samples[0].nanos,
                edge.samples.last().expect("one").nanos,
            );
            range = Some(range.map_or((a, b), |(lo, hi)| (lo.max(a), hi.min(b))));
        }
        range
    }

    fn edge_at(&self, frame: &str, nanos: i64) -> std::result::Result<Transform64, LookupGap> {
        let edge = &self.edges[frame];
        let samples = &edge.samples;
        if edge.is_static {
            return Ok(samples[0].transform);
        }
        let after = samples.partition_point(|s| s.nanos <= nanos);
        if after > 0 && samples[after - 1].nanos == nanos {
            return Ok(samples[after - 1].transform);
        }
        if after == 0 {
            return Err(LookupGap::Before {
                frame: frame.to_owned(),
                first: samples[0].nanos,
            });
        }
        if after == samples.len() {
            return Err(LookupGap::After {
                frame: frame.to_owned(),
                last: samples[after - 1].nanos,
            });
        }
        let (a, b) = (&samples[after - 1], &samples[after]);
        let u = (nanos - a.nanos) as f64 / (b.nanos - a.nanos) as f64;
        let (ta, tb) = (a.transform, b.transform);
        Ok(Transform64 {
            rotation: ta.rotation.slerp(tb.rotation, u),
            translation: ta.translation.lerp(tb.translation, u),
        })
    }

    fn compose(
        &self,
        frames: &[String],
        nanos: i64,
    ) -> std::result::Result<Option<Transform64>, LookupGap> {
        let mut total: Option<Transform64> = None;
        for frame in frames {
            let t = self.edge_at(frame, nanos)?;
            total = Some(match total {
                None => t,
                Some(before) => before.mul(&t),
            });
        }
        Ok(total)
    }

    /// `to`'s pose in `from` at `nanos` (the chain's frames as [`TfBuffer::chain`] resolved
    /// them), or why there is none at that time.
    pub fn lookup(&self, chain: &Chain, nanos: i64) -> std::result::Result<Transform64, LookupGap> {
        let down = self.compose(&chain.to_target, nanos)?;
        let up = self.compose(&chain.to_from, nanos)?;
        let identity = Transform64 {
            rotation: DQuat::IDENTITY,
            translation: DVec3::ZERO,
        };
        Ok(match (up, down) {
            (None, None) => identity,
            (None, Some(down)) => down,
            (Some(up), None) => up.inverse(),
            (Some(up), Some(down)) => up.inverse().mul(&down),
        })
    }
}
