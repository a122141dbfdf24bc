//! A finer bounds grid near the surface, built lazily: each node of the coarse bounds grid
//! (`grid.rs`) owns the cube of points whose nearest node it is, and that cube, split into
//! `sub³` sub-cubes, gets the exact signed distance at every sub-cube's centre the first
//! time a sample that the coarse bound could not decide falls into it.
//!
//! The bound is the coarse one's (the signed distance is 1-Lipschitz): a point `p` with
//! fine node `f` gives `sd(f) − |p − f| − EPS <= sd(p) <= sd(f) + |p − f| + EPS`, with
//! `|p − f|` at most half a sub-cube's diagonal (0.8 mm for the bottle's 3.8 mm cell split
//! 4 ways, against 3.3 mm for the coarse grid). Any node gives a valid bound, so a point
//! clamped at the grid's edge is bounded too, only less tightly. The pair loop
//! (`super::fast`) intersects it with its other bounds: the distances found stay the same,
//! but far fewer samples need a search, and those that do get a smaller radius.
//!
//! Only nodes near the object are ever computed (a sample's other bounds must leave its
//! minimum undecided), each the first time a sample needs it: a cube is allocated on first
//! use (all values unknown, NaN), and a value is computed where it is unknown. Two threads
//! may compute the same value at once; both store the same bits (the value depends on the
//! node alone), so results never depend on the threads.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;

use glam::Vec3A;

use super::query::BOUNDS_EPS;
use super::DistanceField;

/// Sub-cubes per coarse cell along each axis.
pub const FINE_SUBDIVISION: u32 = 4;

/// The lazily filled fine grid of one [`DistanceField`] (module docs).
pub struct FineGrid {
    /// Sub-cubes per axis of a coarse cell.
    sub: u32,
    /// Per coarse node (the coarse grid's index), the `sub³` fine values of its cube as
    /// `f32` bits, `a + sub * (b + sub * c)`, NaN until computed.
    cubes: Vec<OnceLock<Box<[AtomicU32]>>>,
}

impl std::fmt::Debug for FineGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FineGrid")
            .field("sub", &self.sub)
            .field("cubes", &self.cubes.len())
            .field("filled", &self.filled())
            .finish()
    }
}

impl FineGrid {
    /// An empty fine grid over `field`'s coarse grid with [`FINE_SUBDIVISION`].
    pub fn new(field: &DistanceField) -> Self {
        Self::with_subdivision(field, FINE_SUBDIVISION)
    }

    /// An empty fine grid that splits each coarse cell `sub` ways per axis (at least 1).
    pub fn with_subdivision(field: &DistanceField, sub: u32) -> Self {
        let nodes = field.grid_values.len();
        Self {
            sub: sub.max(1),
            cubes: (0..nodes).map(|_| OnceLock::new()).collect(),
        }
    }

    /// Fine values computed so far.
    pub fn filled(&self) -> usize {
        self.cubes
            .iter()
            .filter_map(OnceLock::get)
            .flat_map(|cube| cube.iter())
            .filter(|v| !f32::from_bits(v.load(Ordering::Relaxed)).is_nan())
            .count()
    }

    /// The centre of fine sub-cube `(a, b, c)` of coarse node `(i, j, k)`: the one
    /// expression both the filling and the lookup evaluate, so the same bits.
    #[inline(always)]
    fn node(&self, field: &DistanceField, coarse: [u32; 3], fine: [u32; 3]) -> Vec3A {
        let grid = &field.grid;
        let sub = self.sub as f32;
        let offset = |n: u32, f: u32| n as f32 - 0.5 + (f as f32 + 0.5) / sub;
        let local = Vec3A::new(
            offset(coarse[0], fine[0]),
            offset(coarse[1], fine[1]),
            offset(coarse[2], fine[2]),
        );
        Vec3A::from_array(grid.origin) + local * grid.cell
    }

    /// A cube of unknown values.
    fn unknown_cube(&self) -> Box<[AtomicU32]> {
        let sub = self.sub as usize;
        (0..sub * sub * sub)
            .map(|_| AtomicU32::new(f32::NAN.to_bits()))
            .collect()
    }

    /// The fine bounds (lower, upper) of the distance at a plain point, as the weighing reads
    /// them (tests, reports); `None` outside the grid.
    pub fn bounds(&self, field: &DistanceField, p: glam::Vec3) -> Option<(f32, f32)> {
        self.bounds_a(field, p.into())
    }

    /// Bounds `(lo, hi)` with `lo <= sd(p) <= hi` from the fine node nearest to `p` in the
    /// cube of `p`'s coarse node (filled now if it was not); `None` outside the coarse grid
    /// (the caller keeps its own bounds) or where a fine value is not finite.
    #[inline]
    pub(crate) fn bounds_a(&self, field: &DistanceField, p: Vec3A) -> Option<(f32, f32)> {
        let (coarse, index, rel) = field.grid_node_a(p)?;
        let sub = self.sub;
        let cube = self.cubes[index].get_or_init(|| self.unknown_cube());
        let top = (sub - 1) as f32;
        // Where `p` sits in its node's cube, in sub-cubes (clamped: any node bounds `p`).
        let local = ((rel + 0.5
            - Vec3A::new(coarse[0] as f32, coarse[1] as f32, coarse[2] as f32))
            * sub as f32)
            .max(Vec3A::ZERO)
            .min(Vec3A::splat(top));
        let fine = [local.x as u32, local.y as u32, local.z as u32];
        let node = self.node(field, coarse, fine);
        let slot = &cube[(fine[0] + sub * (fine[1] + sub * fine[2])) as usize];
        let mut g = f32::from_bits(slot.load(Ordering::Relaxed));
        if g.is_nan() {
            g = field.signed_distance(node.into());
            slot.store(g.to_bits(), Ordering::Relaxed);
        }
        if !g.is_finite() {
            return None;
        }
        let e = (p - node).length();
        Some((g - e - BOUNDS_EPS, g + e + BOUNDS_EPS))
    }
}
