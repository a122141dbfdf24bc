//! Choosing the steps of a bag (the tracker rate) and assembling their readings: joints held
//! across messages, the palm from TF, the latest tactile and truth samples.

use std::collections::BTreeMap;
use std::path::Path;

use crate::hand::HandModel;
use crate::io::reading::{JointHold, JointNames, Reading};
use crate::io::tf::{Chain, LookupGap};
use crate::io::time::{nanos_to_seconds, origin_of, MAX_NANOS};
use crate::pose::Pose;
use crate::{Error, Result};

use super::decode::{latest, Topics};
use super::{BagOptions, BagReport};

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

/// The readings of the steps at `options.rate_hz` (joints held across messages, the palm
/// from TF, the latest tactile and truth samples) and the report of the reading; steps
/// outside the TF chain's stamps are skipped and counted.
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
    let stamps: Vec<i64> = topics.joints.iter().map(|j| j.nanos).collect();
    let origin = origin_of(stamps[0]);
    if stamps.last().expect("non-empty") - origin > MAX_NANOS {
        return Err(Error::invalid(
            format!("{}: topic '{}'", path.display(), options.joints_topic),
            "the recording spans more than 2^50 ns (13 days)",
        ));
    }
    let mut report = BagReport {
        joint_messages: stamps.len(),
        ignored_joints: topics.ignored.clone(),
        chain: chain
            .as_ref()
            .map_or(format!("{palm_frame} (the world frame)"), |c| {
                c.description().to_owned()
            }),
        has_truth: topics.has_truth,
        ..BagReport::default()
    };
    let mut hold = JointHold::new(names);
    let mut merged = 0;
    let mut joints = Vec::new();
    let mut readings = Vec::new();
    for i in step_indices(&stamps, options.rate_hz) {
        // Every message stamped up to the step updates the held joints, in stamp order
        // (partial messages of several publishers with one stamp all count).
        while merged < stamps.len() && stamps[merged] <= stamps[i] {
            let sample = &topics.joints[merged];
            let field = format!(
                "{}: topic '{}' at {:.6} s",
                path.display(),
                options.joints_topic,
                nanos_to_seconds(sample.nanos - origin)
            );
            joints = hold.merge(names, &sample.values, options.hold_missing, &field)?;
            merged += 1;
        }
        let nanos = stamps[i];
        let Some(palm_world) = palm_at(&topics, chain.as_ref(), nanos, &mut report) else {
            continue;
        };
        readings.push(Reading {
            t: nanos_to_seconds(nanos - origin),
            stamp_ns: nanos,
            joints: joints.clone(),
            palm_world,
            tactile: tactile_at(&topics, options, nanos),
            truth: latest(&topics.truth, nanos),
            line: None,
        });
    }
    report.never_received = hold.never_seen_held;
    if readings.is_empty() {
        return Err(no_readings(path, &topics, chain.as_ref(), &stamps, &report));
    }
    Ok((readings, report))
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

/// Every tactile sensor's latest contact at or before `nanos` (none yet: no contact).
fn tactile_at(topics: &Topics, options: &BagOptions, nanos: i64) -> BTreeMap<String, bool> {
    options
        .tactile
        .iter()
        .map(|(sensor, _)| {
            let active = latest(&topics.tactile[sensor], nanos).unwrap_or(false);
            (sensor.clone(), active)
        })
        .collect()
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
