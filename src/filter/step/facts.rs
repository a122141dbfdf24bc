//! Phase 6b of a step (after the commit, before the statistics), the facts: the standing
//! facts and the step's camera frames add their per-particle terms to the weighed
//! log-weights (slot N: the kept estimate), on the CPU ([`crate::filter::fact`]); and, after
//! the resampling, the cloud history the late frames are applied on.
//!
//! The history holds, for each past step within the window, the cloud as it was resampled
//! (row `i`: the particle `i` of that step), the kept estimate and the link poses, with the
//! ancestor of each particle in the step before. A particle's pose at a past stamp is found
//! by following its ancestors back (the cloud is not copied at each resampling); the kept
//! estimate's past is moved rigidly with it when the choice moves it to another particle.
//! Nothing is kept (and nothing changes) until a frame is given or a history asked for.
//!
//! The χ² gate applies only while the previous step was plausible: a cloud that the touch
//! itself contradicts (lost, or not yet found) is no reason to refuse the camera; the links'
//! gate always applies.

use std::collections::VecDeque;

use nalgebra::{Matrix6, Vector6};

use super::cloud_state::CloudState;
use super::scratch::Scratch;
use super::setup::Setup;
use crate::distance::{pair_distance, SetKind};
use crate::filter::estimate::weighted_mean;
use crate::filter::fact::{
    pose_error, to_matrix, Fact, FactContext, FrameVerdict, PoseObservation, Rejection,
    DEFAULT_HISTORY_S, LINK_GATE_SIGMAS, VISION_GATE_CHI2_6,
};
use crate::pose::Pose;
use crate::Result;

/// A frame within this of a history step (or later than the last one) is applied there;
/// one older than the history by more is too late.
const STAMP_TOLERANCE_S: f64 = 0.02;

/// One past step of the cloud.
#[derive(Debug, Default)]
struct Entry {
    t: f64,
    /// The cloud after that step's resampling, then (row N) the kept estimate.
    poses: Vec<Pose>,
    /// The link poses of that step.
    link_poses: Vec<Pose>,
    /// The row, in the step before, of each particle's ancestor (empty: the same row; after
    /// a recovery, row N: the kept estimate the cloud was re-drawn around).
    parents: Vec<u32>,
}

/// The facts, the queued frames and the cloud history.
#[derive(Default)]
pub(crate) struct Facts {
    /// Evaluated every step.
    pub standing: Vec<Box<dyn Fact>>,
    /// Frames for the next step.
    pub queued: Vec<PoseObservation>,
    /// Whether the history is kept, and over how many seconds.
    pub history_s: Option<f64>,
    /// Past steps, oldest first.
    entries: VecDeque<Entry>,
    /// The kept estimate as predicted this step (before the choice moved it).
    predicted_kept: Pose,
    /// The poses at a frame's stamp (N particles, then the kept estimate).
    at_stamp: Vec<Pose>,
    /// Normalised weights of the cloud before a frame.
    weights: Vec<f64>,
    /// What became of the last step's frames.
    pub verdicts: Vec<FrameVerdict>,
}

impl std::fmt::Debug for Facts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Facts")
            .field("standing", &self.standing.len())
            .field("queued", &self.queued.len())
            .field("history_steps", &self.entries.len())
            .finish()
    }
}

impl Facts {
    /// Queues a frame for the next step (checking it now); starts the history.
    pub fn observe(&mut self, frame: PoseObservation) -> Result<()> {
        frame.information()?;
        self.history_s.get_or_insert(DEFAULT_HISTORY_S);
        self.queued.push(frame);
        Ok(())
    }

    /// Adds the facts' terms to `scratch.output.log_weights` (the committed cloud and the
    /// kept estimate at `link_poses`, time `t`). Returns whether a frame was rejected this
    /// step (`None`: no frame).
    pub fn apply(
        &mut self,
        setup: &Setup,
        state: &CloudState,
        scratch: &mut Scratch,
        link_poses: &[Pose],
        t: f64,
        gate: bool,
    ) -> Option<bool> {
        let n = setup.particles();
        self.predicted_kept = state.kept;
        self.verdicts.clear();
        let centroid = setup.object.centroid;
        let lw = &mut scratch.output.log_weights;
        if !self.standing.is_empty() {
            let context = FactContext {
                t,
                link_poses_world: link_poses,
                centroid,
            };
            for fact in &self.standing {
                for (w, p) in lw[..n].iter_mut().zip(&state.cloud.poses) {
                    *w += fact.log_likelihood(p, &context);
                }
                lw[n] += fact.log_likelihood(&state.kept, &context);
            }
        }
        if self.queued.is_empty() {
            return None;
        }
        let mut frames = std::mem::take(&mut self.queued);
        frames.sort_by(|a, b| a.stamp.total_cmp(&b.stamp));
        let mut rejected = false;
        for frame in &frames {
            let verdict = self.apply_frame(setup, state, scratch, (link_poses, t, gate), frame);
            rejected |= verdict.rejection.is_some();
            self.verdicts.push(verdict);
        }
        Some(rejected)
    }

    /// One frame: the poses at its stamp, the gates, and its term if it passes.
    fn apply_frame(
        &mut self,
        setup: &Setup,
        state: &CloudState,
        scratch: &mut Scratch,
        (link_poses, t, gate): (&[Pose], f64, bool),
        frame: &PoseObservation,
    ) -> FrameVerdict {
        let n = setup.particles();
        let centroid = setup.object.centroid;
        let mut verdict = FrameVerdict {
            stamp: frame.stamp,
            mahalanobis2: f64::NAN,
            rejection: None,
        };
        let Some(links) = self.poses_at(frame.stamp, t, state, link_poses) else {
            verdict.rejection = Some(Rejection::TooLate(t - frame.stamp));
            return verdict;
        };
        let links = links.to_vec();
        cloud_weights(scratch, state, n, &mut self.weights);
        let information = frame.information().unwrap_or_else(|_| Matrix6::zeros());
        let d2 = self.gate_distance2(&frame.covariance, &frame.pose, centroid, n);
        verdict.mahalanobis2 = d2;
        if gate && (d2.is_nan() || d2 > VISION_GATE_CHI2_6) {
            verdict.rejection = Some(Rejection::Gate(d2));
            return verdict;
        }
        if let Some((link, depth)) = deepest_link(setup, &links, &frame.pose) {
            if depth < -LINK_GATE_SIGMAS * frame.max_position_sigma() {
                verdict.rejection = Some(Rejection::Link(link, depth));
                return verdict;
            }
        }
        let lw = &mut scratch.output.log_weights;
        for (w, p) in lw[..=n].iter_mut().zip(&self.at_stamp) {
            let e = pose_error(p, &frame.pose, centroid);
            *w += (-0.5 * e.dot(&(information * e))) as f32;
        }
        verdict
    }

    /// Fills `at_stamp` with the particles and the kept estimate at `stamp` (the current
    /// ones when it is this step's) and returns the link poses then; `None`: too late.
    fn poses_at<'a>(
        &'a mut self,
        stamp: f64,
        t: f64,
        state: &CloudState,
        link_poses: &'a [Pose],
    ) -> Option<&'a [Pose]> {
        self.at_stamp.clear();
        let oldest = self.entries.front().map_or(t, |e| e.t);
        if stamp < oldest - STAMP_TOLERANCE_S {
            return None;
        }
        // The candidate nearest the stamp: this step, or a history step.
        let best = self
            .entries
            .iter()
            .enumerate()
            .map(|(k, e)| (k, (e.t - stamp).abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, d)| d < (t - stamp).abs());
        match best {
            None => {
                self.at_stamp.extend_from_slice(&state.cloud.poses);
                self.at_stamp.push(state.kept);
                Some(link_poses)
            }
            Some((k, _)) => {
                self.trace_back(k, state.cloud.poses.len());
                Some(&self.entries[k].link_poses)
            }
        }
    }

    /// `at_stamp` from history step `k`: each particle's ancestor there, then the kept
    /// estimate (row N, which has no ancestor but itself).
    fn trace_back(&mut self, k: usize, n: usize) {
        let last = self.entries.len() - 1;
        for i in 0..=n {
            let mut row = i;
            for e in self.entries.range(k + 1..=last).rev() {
                if let Some(&p) = e.parents.get(row) {
                    row = p as usize;
                }
            }
            self.at_stamp.push(self.entries[k].poses[row]);
        }
    }

    /// The Mahalanobis distance² of `measured` to the weighted cloud in `at_stamp[..n]`
    /// (covariance: the cloud's plus the frame's).
    fn gate_distance2(
        &self,
        frame_covariance: &[[f32; 6]; 6],
        measured: &Pose,
        centroid: glam::Vec3,
        n: usize,
    ) -> f64 {
        let poses = &self.at_stamp[..n];
        let rotation = weighted_mean(poses, &self.weights).rotation;
        let c = poses
            .iter()
            .zip(&self.weights)
            .map(|(p, &w)| p.transform_point(centroid).as_dvec3() * w)
            .sum::<glam::DVec3>()
            .as_vec3();
        let mean = Pose::new(rotation, c - rotation * centroid);
        let mut cloud = Matrix6::<f64>::zeros();
        for (p, &w) in poses.iter().zip(&self.weights) {
            if w > 0.0 {
                let e = pose_error(p, &mean, centroid);
                cloud += e * e.transpose() * w;
            }
        }
        let e: Vector6<f64> = pose_error(measured, &mean, centroid);
        match (cloud + to_matrix(frame_covariance)).cholesky() {
            Some(ch) => e.dot(&ch.solve(&e)),
            None => f64::NAN,
        }
    }

    /// After the resampling (or the recovery): this step joins the history, which forgets
    /// the steps older than its window.
    pub fn record(
        &mut self,
        t: f64,
        state: &CloudState,
        scratch: &Scratch,
        link_poses: &[Pose],
        recovered: bool,
    ) {
        let Some(window) = self.history_s else {
            return;
        };
        // The kept estimate's past moves with it when the choice moved it.
        if state.kept != self.predicted_kept {
            let shift = state.kept * self.predicted_kept.inverse();
            let n = state.cloud.poses.len();
            for e in &mut self.entries {
                e.poses[n] = shift * e.poses[n];
            }
        }
        let resampled = !recovered && state.carried_log_weights.is_empty();
        let mut recycled = None;
        while self.entries.len() > 1 && t - self.entries[1].t >= window {
            recycled = self.entries.pop_front();
        }
        let mut entry = recycled.unwrap_or_default();
        entry.t = t;
        entry.poses.clear();
        entry.poses.extend_from_slice(&state.cloud.poses);
        entry.poses.push(state.kept);
        entry.link_poses.clear();
        entry.link_poses.extend_from_slice(link_poses);
        entry.parents.clear();
        if recovered && !self.entries.is_empty() {
            // The re-drawn cloud descends from the kept estimate it was drawn around.
            let n = state.cloud.poses.len();
            entry.parents.resize(n, n as u32);
        } else if resampled && !self.entries.is_empty() {
            entry
                .parents
                .extend(scratch.ancestors.iter().map(|&a| a as u32));
        }
        self.entries.push_back(entry);
    }
}

/// The cloud's normalised weights before the frame: this step's log-weights (with the facts
/// so far) plus those carried.
fn cloud_weights(scratch: &Scratch, state: &CloudState, n: usize, out: &mut Vec<f64>) {
    out.clear();
    let carried = &state.carried_log_weights;
    out.extend(
        scratch.output.log_weights[..n]
            .iter()
            .enumerate()
            .map(|(i, &w)| f64::from(w) + carried.get(i).map_or(0.0, |&c| f64::from(c))),
    );
    let top = out.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        out.iter_mut().for_each(|w| *w = 1.0 / n as f64);
        return;
    }
    out.iter_mut().for_each(|w| *w = (*w - top).exp());
    let total: f64 = out.iter().sum();
    out.iter_mut().for_each(|w| *w /= total);
}

/// The link set deepest inside the object placed at `object_world` (name, distance in
/// metres), links at `link_poses`.
fn deepest_link(setup: &Setup, link_poses: &[Pose], object_world: &Pose) -> Option<(String, f32)> {
    let scene = &setup.scene;
    let inverse = object_world.inverse();
    scene
        .sets
        .iter()
        .filter(|s| s.kind == SetKind::Link)
        .filter_map(|s| {
            let link = link_poses.get(s.link)?;
            let d = pair_distance(&scene.field, &(inverse * *link), s, scene.params.d_max);
            Some((s.name.clone(), d.distance))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}
