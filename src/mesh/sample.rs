//! Deterministic surface samples at a target spacing (the link sample sets of the distance
//! path).
//!
//! Candidates, in this order: the mesh's vertices (exactly on the surface, and the corners and
//! ridges a random set misses), area-uniform random points (seeded), and a deterministic fill
//! grid on every triangle larger than the fill resolution. A greedy pass keeps a candidate if
//! no kept sample lies within `MIN_SEPARATION · spacing` of it. Because every surface point is
//! within `FILL_COVER · spacing` of some candidate (the fill grid alone guarantees that) and
//! every rejected candidate is within the separation radius of a kept sample:
//!
//! * kept samples are pairwise at least `0.875 · spacing` apart, and
//! * every point of the surface is within `spacing` of a kept sample (up to f32 rounding).
//!
//! Vertices win where they are sparse enough; where they are dense they still win but are
//! thinned to the same separation. The random points come from [`rand::rngs::StdRng`]
//! (ChaCha12, portable across platforms); its stream is fixed for one `Cargo.lock`, a rand
//! upgrade may change which samples a seed gives but not the guarantees above.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::Vec3;
use rand::{Rng, SeedableRng};

use super::TriMesh;
use crate::{Error, Result};

/// Coverage radius of the candidate set, as a fraction of the spacing.
const FILL_COVER: f32 = 0.125;
/// Minimum distance between kept samples, as a fraction of the spacing
/// (`1 - FILL_COVER`, so that coverage stays within one spacing).
const MIN_SEPARATION: f32 = 1.0 - FILL_COVER;
/// Mean spacing of the random candidates, as a fraction of the spacing: dense enough that
/// they, not the fill grid, pick most samples (one random point per (spacing/4)²).
const RANDOM_SPACING: f32 = 0.25;
/// Refuse spacings that would need more candidates than this (memory, seconds): about 3 m²
/// of surface at the default 5 mm, 1.5 s of sampling; a real link needs under 100,000. (The
/// URDF fuzzer found a 1 m cylinder link that took 13 s under the former 20,000,000.)
const MAX_CANDIDATES: usize = 2_000_000;

impl TriMesh {
    /// Surface samples at target `spacing` metres, deterministic for a given `seed`: pairwise
    /// at least `0.875 · spacing` apart, and every surface point within `spacing` of a sample
    /// (see the module documentation). Returns an empty set for an invalid spacing (zero,
    /// negative, non-finite, or so fine that the candidates would exceed 20 million); use
    /// [`TriMesh::try_sample_surface`] to get the reason instead.
    pub fn sample_surface(&self, spacing: f32, seed: u64) -> Vec<Vec3> {
        self.try_sample_surface(spacing, seed).unwrap_or_default()
    }

    /// [`TriMesh::sample_surface`], refusing an invalid spacing with [`Error::InvalidInput`].
    pub fn try_sample_surface(&self, spacing: f32, seed: u64) -> Result<Vec<Vec3>> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::invalid(
                "spacing",
                format!("{spacing} m: the sample spacing must be a positive length"),
            ));
        }
        let cover = FILL_COVER * spacing;
        let proper: Vec<usize> = (0..self.triangles.len())
            .filter(|&t| !self.is_zero_area(t))
            .collect();
        let fill_steps: Vec<usize> = proper.iter().map(|&t| self.fill_steps(t, cover)).collect();
        let fill_count: usize = fill_steps.iter().map(|&n| (n + 1) * (n + 2) / 2).sum();
        let area: f64 = proper.iter().map(|&t| self.triangle_area(t)).sum();
        let random_spacing = RANDOM_SPACING * spacing;
        let random_count = (area / f64::from(random_spacing * random_spacing)).ceil();
        if fill_count as f64 + random_count > MAX_CANDIDATES as f64 {
            return Err(Error::invalid(
                "spacing",
                format!(
                    "{spacing} m is too fine for mesh {} ({area:.3e} m²): it would need more \
                     than {MAX_CANDIDATES} candidate points",
                    self.name
                ),
            ));
        }

        let mut thinning = Thinning::new(MIN_SEPARATION * spacing);
        // 1. Vertices used by a proper triangle, in index order.
        let mut used = vec![false; self.positions.len()];
        for &t in &proper {
            for i in self.triangles[t] {
                used[i as usize] = true;
            }
        }
        for (p, _) in self.positions.iter().zip(&used).filter(|(_, &u)| u) {
            thinning.offer(*p);
        }
        // 2. Area-uniform random points.
        if area > 0.0 {
            let mut cumulative = Vec::with_capacity(proper.len());
            let mut running = 0.0;
            for &t in &proper {
                running += self.triangle_area(t);
                cumulative.push(running);
            }
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            for _ in 0..random_count as usize {
                let target = rng.random::<f64>() * running;
                let k = cumulative
                    .partition_point(|&c| c <= target)
                    .min(proper.len() - 1);
                let (mut u, mut v) = (rng.random::<f32>(), rng.random::<f32>());
                if u + v > 1.0 {
                    (u, v) = (1.0 - u, 1.0 - v);
                }
                thinning.offer(self.barycentric(proper[k], u, v));
            }
        }
        // 3. Fill grid: guarantees coverage where the random points left holes.
        for (&t, &n) in proper.iter().zip(&fill_steps) {
            if n < 2 {
                continue; // the corners alone cover it, and they were offered in step 1
            }
            for i in 0..=n {
                for j in 0..=(n - i) {
                    thinning.offer(self.barycentric(t, i as f32 / n as f32, j as f32 / n as f32));
                }
            }
        }
        Ok(thinning.kept)
    }

    /// Grid steps per edge so that every point of triangle `t` is within `cover` of a grid
    /// node: a sub-triangle of longest edge `e` has every point within `e / √3` of a corner.
    fn fill_steps(&self, t: usize, cover: f32) -> usize {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize]);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        (longest / (3f32.sqrt() * cover)).ceil().max(1.0) as usize
    }

    /// Area of triangle `t`, m², f64.
    fn triangle_area(&self, t: usize) -> f64 {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize].as_dvec3());
        0.5 * (b - a).cross(c - a).length()
    }

    /// The point `a + u (b - a) + v (c - a)` of triangle `t`.
    fn barycentric(&self, t: usize, u: f32, v: f32) -> Vec3 {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize]);
        a + u * (b - a) + v * (c - a)
    }
}

/// A fast hasher for grid cells (SipHash dominated the run time; the keys are not
/// adversarial): multiply-rotate per written word.
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_i64(&mut self, value: i64) {
        self.write_u64(value as u64);
    }
    fn write_u64(&mut self, value: u64) {
        self.0 = (self.0.rotate_left(23) ^ value).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// Grid cell → indices of the kept samples in it.
type CellMap = HashMap<(i64, i64, i64), Vec<u32>, BuildHasherDefault<CellHasher>>;

/// Greedy thinning on a hash grid: keeps a point unless a kept one is closer than `radius`.
struct Thinning {
    radius: f32,
    grid: CellMap,
    kept: Vec<Vec3>,
}

impl Thinning {
    fn new(radius: f32) -> Self {
        Thinning {
            radius,
            grid: CellMap::default(),
            kept: Vec::new(),
        }
    }

    fn cell(&self, p: Vec3) -> (i64, i64, i64) {
        let c = (p / self.radius).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }

    /// Keeps `p` if no kept sample is within the radius.
    fn offer(&mut self, p: Vec3) {
        let (cx, cy, cz) = self.cell(p);
        let radius_sq = self.radius * self.radius;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        if list
                            .iter()
                            .any(|&k| self.kept[k as usize].distance_squared(p) < radius_sq)
                        {
                            return;
                        }
                    }
                }
            }
        }
        self.grid
            .entry((cx, cy, cz))
            .or_default()
            .push(self.kept.len() as u32);
        self.kept.push(p);
    }
}
