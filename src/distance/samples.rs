//! Sample sets: points rigidly attached to one hand link (a link's surface samples or a
//! tactile sensor's patch), with the bounding sphere that culls a pair and the Morton-ordered
//! clusters that the CPU pair loop bounds in one go. A pair distance
//! ([`super::pair_distance()`]) is a minimum over one set's points.

use glam::Vec3;

use crate::{Error, Result};

/// Whether a sample set contributes the link term or the sensor term.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetKind {
    /// A hand link: `log Φ(d/σ_l)` (paper eq. 8).
    Link,
    /// A tactile sensor patch: `−½(d/σ_s)²` while active (paper eq. 10), nothing otherwise.
    Sensor,
}

/// Points rigidly attached to one hand link.
#[derive(Clone, Debug)]
pub struct SampleSet {
    /// Link or sensor name.
    pub name: String,
    /// Link term or sensor term.
    pub kind: SetKind,
    /// Index of the hand link that carries the points (`HandModel::links`).
    pub link: usize,
    /// The points in the link frame, metres.
    pub points: Vec<Vec3>,
    /// Bounding sphere centre of `points` in the link frame.
    pub centre: Vec3,
    /// Bounding sphere radius of `points`.
    pub radius: f32,
    /// Sample indices in a spatially coherent order (Morton order of the points); each
    /// cluster is a contiguous run of it. `points` keeps its order (sample indices are
    /// reported against it); only the CPU pair loop reads the clusters.
    pub cluster_order: Vec<u32>,
    /// Compact groups of at most [`SampleSet::CLUSTER_SIZE`] samples with bounding spheres:
    /// one grid bound at a cluster centre rules out all its samples at once.
    pub clusters: Vec<SampleCluster>,
}

/// A run `start..end` of [`SampleSet::cluster_order`] and its bounding sphere (link frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleCluster {
    /// Sphere centre, link frame, metres.
    pub centre: Vec3,
    /// Sphere radius (covers every member, rounding included), metres.
    pub radius: f32,
    /// First index into `cluster_order`.
    pub start: u32,
    /// One past the last index into `cluster_order`.
    pub end: u32,
}

/// Centre and conservative radius of the sphere around the box of `points`.
fn bounding_sphere(points: impl Iterator<Item = Vec3> + Clone) -> (Vec3, f32) {
    let (min, max) = points
        .clone()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p), hi.max(p))
        });
    let centre = 0.5 * (min + max);
    let radius = points.map(|p| p.distance(centre)).fold(0.0f32, f32::max);
    // Cover the rounding of `distance` so culling stays conservative.
    (centre, radius * (1.0 + 1e-6) + 1e-7)
}

/// Spreads the low 10 bits of `v` to every third bit (for a 30-bit Morton code).
fn spread_bits(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | (x << 16)) & 0x030000ff;
    x = (x | (x << 8)) & 0x0300f00f;
    x = (x | (x << 4)) & 0x030c30c3;
    (x | (x << 2)) & 0x09249249
}

/// Clusters of consecutive samples in Morton order (ties by index: deterministic).
fn build_clusters(points: &[Vec3], size: usize) -> (Vec<u32>, Vec<SampleCluster>) {
    let (min, max) = points
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let scale = 1023.0 / (max - min).max_element().max(f32::MIN_POSITIVE);
    let code = |p: Vec3| {
        let q = ((p - min) * scale)
            .round()
            .clamp(Vec3::ZERO, Vec3::splat(1023.0));
        spread_bits(q.x as u32) | (spread_bits(q.y as u32) << 1) | (spread_bits(q.z as u32) << 2)
    };
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_by_key(|&k| (code(points[k as usize]), k));
    let clusters = order
        .chunks(size)
        .enumerate()
        .map(|(c, members)| {
            let (centre, radius) = bounding_sphere(members.iter().map(|&k| points[k as usize]));
            let start = (c * size) as u32;
            SampleCluster {
                centre,
                radius,
                start,
                end: start + members.len() as u32,
            }
        })
        .collect();
    (order, clusters)
}

impl SampleSet {
    /// Samples per cluster: small enough that a cluster's sphere stays tight (about two
    /// sample spacings), large enough that one bound replaces many.
    pub const CLUSTER_SIZE: usize = 12;

    /// A set over `points` with its bounding sphere (box centre, farthest point), refusing an
    /// empty set or a non-finite point.
    pub fn new(name: &str, kind: SetKind, link: usize, points: Vec<Vec3>) -> Result<Self> {
        let what = match kind {
            SetKind::Link => format!("link '{name}'"),
            SetKind::Sensor => format!("sensor '{name}'"),
        };
        if points.is_empty() {
            return Err(Error::invalid(what, "has no sample points"));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(
                what,
                format!("sample point {i} is not finite"),
            ));
        }
        let (centre, radius) = bounding_sphere(points.iter().copied());
        let (cluster_order, clusters) = build_clusters(&points, Self::CLUSTER_SIZE);
        Ok(Self {
            name: name.to_owned(),
            kind,
            link,
            points,
            centre,
            radius,
            cluster_order,
            clusters,
        })
    }
}
