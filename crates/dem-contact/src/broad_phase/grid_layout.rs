//! Geometry of the uniform grid used by [`super::CellGrid`]: cell size,
//! number of cells, the cell of a point, and cell keys.
//!
//! Cell keys order cells lexicographically by (z, y, x), and the keys of the
//! cells of one x-row are consecutive integers, so the three cells
//! `x-1, x, x+1` of a row form one key interval.

/// Cells are this much wider than the cut-off, to absorb rounding in the
/// cell coordinates (relative error below ~1e-9 with at most 2^20 cells per
/// axis).
const CELL_SAFETY: f64 = 1.0 + 1e-6;
/// At most this many cells per axis: wider domains get wider cells.
const MAX_CELLS_PER_AXIS: u32 = 1 << 20;
/// Bits per axis of a sparse key (holds `MAX_CELLS_PER_AXIS + 1` values).
const KEY_BITS: u32 = 21;
/// The grid is stored densely while it has at most this many cells per
/// sphere (or `DENSE_MIN_CELLS` in all).
const DENSE_CELLS_PER_SPHERE: u64 = 8;
const DENSE_MIN_CELLS: u64 = 1 << 12;

/// Cell size, origin and extent of a grid covering a box of points.
#[derive(Clone, Copy, Debug)]
pub(super) struct GridLayout {
    origin: [f64; 3],
    cell_m: f64,
    dims: [u32; 3],
    dense: bool,
}

impl GridLayout {
    /// Grid over the box `lo..=hi` (m, finite) with cells at least
    /// `cutoff_m` (> 0) wide, for `count` points.
    pub(super) fn new(lo: [f64; 3], hi: [f64; 3], cutoff_m: f64, count: usize) -> Self {
        let extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let widest = extent[0].max(extent[1]).max(extent[2]);
        let cell_m = (cutoff_m * CELL_SAFETY).max(widest / f64::from(MAX_CELLS_PER_AXIS));
        // `as u32` saturates and maps NaN (inf / inf) to 0.
        let dims = extent.map(|e| ((e / cell_m) as u32).min(MAX_CELLS_PER_AXIS) + 1);
        let total = dims.iter().map(|&d| u64::from(d)).product::<u64>();
        let dense = total <= (count as u64 * DENSE_CELLS_PER_SPHERE).max(DENSE_MIN_CELLS);
        Self { origin: lo, cell_m, dims, dense }
    }

    /// Whether the grid is small enough to store one entry per cell.
    pub(super) fn is_dense(&self) -> bool {
        self.dense
    }

    /// Number of cells (meaningful when dense).
    pub(super) fn cell_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// Integer coordinates of the cell holding `p` (m), clamped to the grid.
    /// Clamping is monotone, so points in neighbouring cells stay in
    /// neighbouring (or equal) cells.
    #[inline]
    pub(super) fn coords(&self, p: [f64; 3]) -> [u32; 3] {
        let c = |a: usize| (((p[a] - self.origin[a]) / self.cell_m) as u32).min(self.dims[a] - 1);
        [c(0), c(1), c(2)]
    }

    /// Key of the cell at `c`: dense index or packed coordinates.
    #[inline]
    pub(super) fn key(&self, c: [u32; 3]) -> u64 {
        let [x, y, z] = c.map(u64::from);
        if self.dense {
            let [dx, dy, _] = self.dims.map(u64::from);
            x + dx * (y + dy * z)
        } else {
            x | (y << KEY_BITS) | (z << (2 * KEY_BITS))
        }
    }

    /// Calls `f(first_key, last_key)` for each of the (up to) nine x-rows of
    /// the 3×3×3 block of cells around `c`, restricted to the grid.
    #[inline]
    pub(super) fn for_each_neighbour_row(&self, c: [u32; 3], mut f: impl FnMut(u64, u64)) {
        let [x, y, z] = c;
        let x_lo = x.saturating_sub(1);
        let x_hi = (x + 1).min(self.dims[0] - 1);
        for zz in z.saturating_sub(1)..=(z + 1).min(self.dims[2] - 1) {
            for yy in y.saturating_sub(1)..=(y + 1).min(self.dims[1] - 1) {
                f(self.key([x_lo, yy, zz]), self.key([x_hi, yy, zz]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_domain_is_capped() {
        let g = GridLayout::new([0.0; 3], [1e12, 1.0, 1.0], 1e-3, 10);
        assert!(g.dims[0] <= MAX_CELLS_PER_AXIS + 1);
        assert!(!g.is_dense());
        assert_eq!(g.coords([1e12, 0.0, 0.0])[0], g.dims[0] - 1);
    }

    #[test]
    fn overflowing_extent_gives_one_cell() {
        let g = GridLayout::new([-1e308; 3], [1e308; 3], 1.0, 2);
        assert_eq!(g.dims, [1, 1, 1]);
        assert_eq!(g.coords([1e308, -1e308, 0.0]), [0, 0, 0]);
    }

    #[test]
    fn row_keys_are_consecutive() {
        for (lo, hi) in [([0.0; 3], [10.0; 3]), ([0.0; 3], [1e9, 1e9, 1e9])] {
            let g = GridLayout::new(lo, hi, 1.0, 100);
            let c = [3, 4, 5];
            let k = g.key(c);
            assert_eq!(g.key([2, 4, 5]) + 1, k);
            assert_eq!(g.key([4, 4, 5]), k + 1);
            assert!(g.key([0, 5, 5]) > g.key([g.dims[0] - 1, 4, 5]));
            let mut rows = 0;
            g.for_each_neighbour_row(c, |a, b| {
                assert_eq!(b - a, 2);
                rows += 1;
            });
            assert_eq!(rows, 9);
        }
    }
}
