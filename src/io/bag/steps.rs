//! Choosing the steps of a bag (the tracker rate) and assembling their readings: joint
//! subsets of several publishers merged by name (each joint fresh within a staleness), the
//! palm from TF, header-less tactile readings matched to the step nearest them, the latest
//! stamped tactile and truth samples.
//!
//! Header-less readings (`std_msgs` Bool / Float32 / Float64) carry only the MCAP log time,
//! which a recorder stamps when the message arrives: 1-3 ms after the measurement. Taken as
//! "the latest at or before the step" every such reading would count one step late. So the
//! latency is subtracted, and a reading counts for the step nearest it when it lies within
//! the window (several: the nearest, the earlier on a tie); a step with none in its window
//! keeps the latest reading before it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::hand::HandModel;
use crate::io::reading::{JointNames, Reading};
use crate::io::ros::RosType;
use crate::io::tf::{Chain, LookupGap};
use crate::io::time::{nanos_to_seconds, origin_of, MAX_NANOS};
use crate::pose::Pose;
use crate::{Error, Result};

use super::decode::{latest, JointSample, Stamped, Topics};
use super::{BagOptions, BagReport};

/// Words in a topic name that mark it as tactile-like (listed when no sensor reads it).
const TACTILE_WORDS: [&str; 3] = ["tactile", "touch", "contact"];

/// How joint messages merge and when header-less tactile readings count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOptions {
    /// Subtracted from a header-less tactile reading's log time, ns (`--tactile-latency-ms`,
    /// default 0).
    pub tactile_latency_ns: i64,
    /// A header-less reading counts for the step nearest it when it lies within this, ns
    /// (`--tactile-window-ms`); `None`: half the step period, or half the median period of
    /// the joint stamps at `rate_hz = 0`.
    pub tactile_window_ns: Option<i64>,
    /// A joint whose latest value is older than this at a step is stale, ns
    /// (`--joint-staleness-ms`, default 100 ms): the step is an error naming it, unless
    /// `hold_missing`.
    pub joint_staleness_ns: i64,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self {
            tactile_latency_ns: 0,
            tactile_window_ns: None,
            joint_staleness_ns: 100_000_000,
        }
    }
}

/// What choosing the steps skipped and found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReport {
    /// JointState messages carrying none of the hand's actuated joints (another
    /// publisher's), skipped.
    pub foreign_joint_messages: usize,
    /// Steps skipped before every actuated joint had been received (without `hold_missing`).
    pub skipped_before_joints: usize,
    /// The window of the header-less tactile readings, ns.
    pub tactile_window_ns: i64,
    /// Tactile-like topics that no sensor reads, with their types: Bool, Float32, Float64
    /// or WrenchStamped, or a name containing "tactile", "touch" or "contact".
    pub unread_tactile: Vec<(String, String)>,
}

/// The joint messages the tracker steps on (indices into `stamps`, ascending).
pub fn step_indices(stamps: &[i64], rate_hz: f64) -> Vec<usize> {
    if stamps.is_empty() {
        return Vec::new();
    }
    if rate_hz <= 0.0 {
        return (0..stamps.len()).collect();
    }
    let period = ((1e9 / rate_hz).round() as i64).max(1);
    let first = stamps[0];
    let last = *stamps.last().expect("non-empty");
    let mut steps: Vec<usize> = Vec::new();
    let mut i = 0;
    let mut k: i64 = 0;
    loop {
        let tick = first + k * period;
        while i + 1 < stamps.len() && (stamps[i + 1] - tick).abs() < (stamps[i] - tick).abs() {
            i += 1;
        }
        if steps.last() != Some(&i) {
            steps.push(i);
        }
        if tick >= last {
            break;
        }
        // Skip ticks inside a gap: none of them can pick a message after `i`.
        let next = if i + 1 < stamps.len() {
            ((stamps[i] + stamps[i + 1]) / 2 - first) / period
        } else {
            k + 1
        };
        k = (k + 1).max(next);
    }
    steps
}

/// The readings of the steps at `options.rate_hz` (joint subsets merged, the palm from TF,
/// the tactile and truth samples of each step) and the report of the reading; steps outside
/// the TF chain's stamps are skipped and counted.
pub(super) fn choose_steps(
    path: &Path,
    hand: &HandModel,
    names: &JointNames,
    options: &BagOptions,
    topics: Topics,
) -> Result<(Vec<Reading>, BagReport)> {
    let palm_frame = options
        .palm_frame
        .clone()
        .unwrap_or_else(|| hand.links[0].name.clone());
    let chain = if palm_frame == options.world_frame {
        None
    } else {
        Some(topics.tf.chain(&options.world_frame, &palm_frame)?)
    };
    let field = format!("{}: topic '{}'", path.display(), options.joints_topic);
    // Another publisher's messages (an arm's) carry none of the hand's joints: not steps.
    let hand_messages: Vec<&JointSample> = topics
        .joints
        .iter()
        .filter(|j| j.values.is_empty() || j.values.iter().any(Option::is_some))
        .collect();
    check_every_joint_received(names, &field, &topics, &hand_messages)?;
    let mut stamps: Vec<i64> = hand_messages.iter().map(|j| j.nanos).collect();
    stamps.dedup();
    let origin = origin_of(stamps[0]);
    if stamps.last().expect("non-empty") - origin > MAX_NANOS {
        return Err(Error::invalid(
            field,
            "the recording spans more than 2^50 ns (13 days)",
        ));
    }
    let steps: Vec<i64> = step_indices(&stamps, options.rate_hz)
        .into_iter()
        .map(|i| stamps[i])
        .collect();
    let window = tactile_window(options, &stamps);
    let mut report = BagReport {
        joint_messages: topics.joints.len(),
        ignored_joints: topics.ignored.clone(),
        chain: chain
            .as_ref()
            .map_or(format!("{palm_frame} (the world frame)"), |c| {
                c.description().to_owned()
            }),
        has_truth: topics.has_truth,
        steps: StepReport {
            foreign_joint_messages: topics.joints.len() - hand_messages.len(),
            tactile_window_ns: window,
            unread_tactile: unread_tactile(&topics, options),
            ..StepReport::default()
        },
        ..BagReport::default()
    };
    let tactile = StepTactile {
        topics: &topics,
        options,
        steps: &steps,
        window,
    };
    let mut fresh = FreshJoints::new(names);
    let mut merged = 0;
    let mut readings = Vec::new();
    for (k, &nanos) in steps.iter().enumerate() {
        // Every message stamped up to the step updates its joints, in stamp order.
        while merged < hand_messages.len() && hand_messages[merged].nanos <= nanos {
            fresh.merge(hand_messages[merged]);
            merged += 1;
        }
        let at = || format!("{field} at {:.6} s", nanos_to_seconds(nanos - origin));
        let Some(joints) = fresh.at(names, nanos, options, at)? else {
            report.steps.skipped_before_joints += 1;
            continue;
        };
        let Some(palm_world) = palm_at(&topics, chain.as_ref(), nanos, &mut report) else {
            continue;
        };
        readings.push(Reading {
            t: nanos_to_seconds(nanos - origin),
            stamp_ns: nanos,
            joints,
            palm_world,
            tactile: tactile.at(k),
            truth: latest(&topics.truth, nanos),
            line: None,
        });
    }
    report.never_received = fresh.never_seen_held;
    if readings.is_empty() {
        return Err(no_readings(path, &topics, chain.as_ref(), &stamps, &report));
    }
    Ok((readings, report))
}

/// An error, before any step, naming the actuated joints that no message gives (also with
/// `hold_missing`: a hand held open for the whole recording tracks nothing), the names the
/// messages carry and the prefix they seem to have.
fn check_every_joint_received(
    names: &JointNames,
    field: &str,
    topics: &Topics,
    hand_messages: &[&JointSample],
) -> Result<()> {
    let mut given = vec![false; names.actuated().len()];
    for message in hand_messages {
        for (slot, value) in message.values.iter().enumerate() {
            given[slot] |= value.is_some();
        }
    }
    let missing = names.missing(&given);
    if missing.is_empty() {
        return Ok(());
    }
    let mut carried = topics.ignored.clone();
    carried.extend(
        names
            .actuated()
            .iter()
            .zip(&given)
            .filter(|(_, &g)| g)
            .map(|(n, _)| n.clone()),
    );
    Err(names.never_received_error(field, &missing, &carried))
}

/// The latest value and stamp of every actuated joint over the messages merged so far.
struct FreshJoints {
    values: Vec<f32>,
    stamps: Vec<Option<i64>>,
    /// Joints held at rest before any message gave them (`hold_missing`).
    never_seen_held: BTreeSet<String>,
}

impl FreshJoints {
    fn new(names: &JointNames) -> Self {
        Self {
            values: names.rest(),
            stamps: vec![None; names.actuated().len()],
            never_seen_held: BTreeSet::new(),
        }
    }

    /// The message's joints become the latest ones.
    fn merge(&mut self, message: &JointSample) {
        for (slot, value) in message.values.iter().enumerate() {
            if let Some(v) = value {
                self.values[slot] = *v;
                self.stamps[slot] = Some(message.nanos);
            }
        }
    }

    /// The joints of a step at `nanos`: `None` while some joint has not been received yet
    /// (the step is skipped); an error naming the joints older than the staleness. With
    /// `hold_missing` every step gets the latest values (rest for joints not yet received).
    fn at(
        &mut self,
        names: &JointNames,
        nanos: i64,
        options: &BagOptions,
        field: impl Fn() -> String,
    ) -> Result<Option<Vec<f32>>> {
        let slots = names.actuated().iter().zip(&self.stamps);
        if options.hold_missing {
            for (name, _) in slots.filter(|(_, s)| s.is_none()) {
                self.never_seen_held.insert(name.clone());
            }
            return Ok(Some(self.values.clone()));
        }
        if self.stamps.iter().any(Option::is_none) {
            return Ok(None);
        }
        let staleness = options.steps.joint_staleness_ns;
        let stale: Vec<String> = slots
            .filter_map(|(name, s)| {
                let age = nanos.saturating_sub(s.expect("every joint received"));
                (age > staleness).then(|| format!("{name} ({:.1} ms old)", age as f64 / 1e6))
            })
            .collect();
        if !stale.is_empty() {
            return Err(Error::invalid(
                field(),
                format!(
                    "stale actuated joints: {} (older than --joint-staleness-ms {}; \
                     --hold-missing holds their last values)",
                    stale.join(", "),
                    staleness as f64 / 1e6
                ),
            ));
        }
        Ok(Some(self.values.clone()))
    }
}

/// The window of header-less tactile readings: the option, else half the step period, or
/// half the median period of the joint stamps at `rate_hz = 0`.
fn tactile_window(options: &BagOptions, stamps: &[i64]) -> i64 {
    if let Some(window) = options.steps.tactile_window_ns {
        return window;
    }
    if options.rate_hz > 0.0 {
        return (0.5e9 / options.rate_hz).round() as i64;
    }
    let mut periods: Vec<i64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
    periods.sort_unstable();
    periods.get(periods.len() / 2).map_or(0, |p| p / 2)
}

/// The tactile topics of the file that look tactile but that no sensor reads.
fn unread_tactile(topics: &Topics, options: &BagOptions) -> Vec<(String, String)> {
    let read: BTreeSet<&str> = options.tactile.iter().map(|(_, t)| t.as_str()).collect();
    let other = [
        options.joints_topic.as_str(),
        options.truth_topic.as_str(),
        "/tf",
        "/tf_static",
    ];
    topics
        .seen_topics
        .iter()
        .filter(|(topic, kind)| {
            let typed = matches!(
                RosType::from_name(kind),
                Some(RosType::Bool | RosType::Float32 | RosType::Float64 | RosType::WrenchStamped)
            );
            let lower = topic.to_lowercase();
            let named = TACTILE_WORDS.iter().any(|w| lower.contains(w));
            !read.contains(topic.as_str()) && !other.contains(&topic.as_str()) && (typed || named)
        })
        .map(|(t, k)| (t.clone(), k.clone()))
        .collect()
}

/// The tactile readings of the steps.
struct StepTactile<'a> {
    topics: &'a Topics,
    options: &'a BagOptions,
    /// The stamps of every step chosen (before TF or joint gaps skip some).
    steps: &'a [i64],
    window: i64,
}

impl StepTactile<'_> {
    /// Every sensor's contact at step `k` (no reading yet: no contact).
    fn at(&self, k: usize) -> BTreeMap<String, bool> {
        self.options
            .tactile
            .iter()
            .map(|(sensor, _)| {
                let samples = &self.topics.tactile[sensor];
                let active = if self.topics.headerless.contains(sensor) {
                    self.headerless(samples, k)
                } else {
                    latest(samples, self.steps[k])
                };
                (sensor.clone(), active.unwrap_or(false))
            })
            .collect()
    }

    /// A header-less sensor's reading at step `k` (module docs): of the readings (log time
    /// less the latency) whose nearest step is `k` and that lie within the window, the
    /// nearest; none: the latest at or before the step.
    fn headerless(&self, samples: &[Stamped<bool>], k: usize) -> Option<bool> {
        let latency = self.options.steps.tactile_latency_ns;
        let s = self.steps[k];
        let time = |x: &Stamped<bool>| x.nanos.saturating_sub(latency);
        // Twice the midpoints to the neighbouring steps: a reading on a midpoint belongs to
        // the earlier step.
        let before = k
            .checked_sub(1)
            .map(|j| i128::from(self.steps[j]) + i128::from(s));
        let after = self
            .steps
            .get(k + 1)
            .map(|&n| i128::from(s) + i128::from(n));
        let nearest_is_k = |t: i64| {
            let t2 = 2 * i128::from(t);
            before.is_none_or(|b| t2 > b) && after.is_none_or(|a| t2 <= a)
        };
        let start = samples.partition_point(|x| time(x) < s.saturating_sub(self.window));
        let end = samples.partition_point(|x| time(x) <= s.saturating_add(self.window));
        samples[start..end]
            .iter()
            .filter(|x| nearest_is_k(time(x)))
            .min_by_key(|x| time(x).abs_diff(s))
            .map(|x| x.value)
            .or_else(|| {
                let after = samples.partition_point(|x| time(x) <= s);
                after.checked_sub(1).map(|i| samples[i].value)
            })
    }
}

/// The palm's pose in the world at `nanos` through `chain` (identity without one); `None`,
/// counted in `report`, for a step before or after the chain's stamps.
fn palm_at(
    topics: &Topics,
    chain: Option<&Chain>,
    nanos: i64,
    report: &mut BagReport,
) -> Option<Pose> {
    match chain {
        None => Some(Pose::IDENTITY),
        Some(chain) => match topics.tf.lookup(chain, nanos) {
            Ok(t) => Some(t.to_pose()),
            Err(LookupGap::Before { .. }) => {
                report.skipped_before_tf += 1;
                None
            }
            Err(LookupGap::After { .. }) => {
                report.skipped_after_tf += 1;
                None
            }
        },
    }
}

/// The error of a bag whose joint messages all lie outside the TF chain's stamps, with both
/// ranges.
fn no_readings(
    path: &Path,
    topics: &Topics,
    chain: Option<&Chain>,
    stamps: &[i64],
    report: &BagReport,
) -> Error {
    let origin = origin_of(stamps[0]);
    let range = chain
        .and_then(|c| topics.tf.coverage(c))
        .map_or(String::new(), |(a, b)| {
            format!(
                " (the chain has transforms from {:.6} s to {:.6} s; joints from {:.6} s to {:.6} s)",
                nanos_to_seconds(a - origin),
                nanos_to_seconds(b - origin),
                nanos_to_seconds(stamps[0] - origin),
                nanos_to_seconds(stamps[stamps.len() - 1] - origin)
            )
        });
    Error::invalid(
        format!("{}: TF chain {}", path.display(), report.chain),
        format!("no joint message lies within the chain's stamps{range}"),
    )
}
