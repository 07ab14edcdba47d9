//! Uniform cell grid broad phase.

use super::grid_layout::GridLayout;
use super::reach::{sanitize_margin, sphere, sphere_count, within_reach};
use super::BroadPhase;
use crate::math::Vec3;
use rayon::prelude::*;
use std::ops::Range;

/// Spheres per parallel task of the pair search.
const CHUNK: usize = 1024;
/// Marks a sphere that takes no part (inactive or invalid).
const NO_CELL: [u32; 3] = [u32::MAX; 3];

/// Uniform-grid broad phase.
///
/// Cells are cubes at least one cut-off wide (largest diameter plus margin),
/// so the partners of a sphere lie in the 3×3×3 block of cells around its
/// own, whatever the spread of radii (many small spheres then share a cell).
/// The grid covers the bounding box of the valid spheres with at most 2^20
/// cells per axis: in a wider domain the cells grow. Spheres are sorted by
/// cell; while the grid has at most 8 cells per sphere it is stored densely
/// (counting sort, a row of cells found by indexing), otherwise only the
/// occupied cells exist, as a sorted key array searched by bisection. Memory
/// is O(N) either way, however large or empty the domain.
///
/// The pair search runs in parallel over chunks of sphere indices; each
/// chunk lists the partners `j > i` of its spheres in ascending order, and
/// the chunks are concatenated in order, so the output never depends on the
/// thread count.
///
/// Frees its work buffers after each call (they would cost ~80 bytes per
/// sphere between rebuilds).
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    /// Cell coordinates of every sphere, by sphere index.
    cell_of: Vec<[u32; 3]>,
    /// Sparse grid: (key, sphere) sorted; dense grid: unused.
    entries: Vec<(u64, u32)>,
    /// Sparse grid: cell key of each sorted sphere.
    sorted_keys: Vec<u64>,
    /// Dense grid: first sorted sphere of each cell, plus the total.
    cell_start: Vec<u32>,
    /// Sphere indices in cell order.
    sorted_idx: Vec<u32>,
    /// Centre (m) and radius (m) of each sorted sphere.
    sorted: Vec<[f64; 4]>,
}

impl CellGrid {
    /// A grid with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sorts the valid spheres by cell key into `sorted_idx` (ascending key,
    /// then ascending index) and fills the lookup table of the layout.
    fn sort_by_cell(&mut self, layout: &GridLayout, count: usize) {
        self.sorted_idx.clear();
        if layout.is_dense() {
            let cells = layout.cell_count();
            self.cell_start.clear();
            self.cell_start.resize(cells + 1, 0);
            for c in self.cell_of.iter().filter(|c| **c != NO_CELL) {
                self.cell_start[layout.key(*c) as usize] += 1;
            }
            // Inclusive prefix sum (end of each cell), then fill from the back
            // in descending index order: each entry ends at its cell's start
            // and every cell lists its spheres in ascending index order.
            let mut end = 0;
            for s in &mut self.cell_start {
                end += *s;
                *s = end;
            }
            self.sorted_idx.resize(count, 0);
            for (i, c) in self.cell_of.iter().enumerate().rev() {
                if *c != NO_CELL {
                    let s = &mut self.cell_start[layout.key(*c) as usize];
                    *s -= 1;
                    self.sorted_idx[*s as usize] = i as u32;
                }
            }
        } else {
            self.entries.clear();
            self.entries.extend(
                self.cell_of
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c != NO_CELL)
                    .map(|(i, c)| (layout.key(*c), i as u32)),
            );
            self.entries.par_sort_unstable();
            self.sorted_keys.clear();
            self.sorted_keys.extend(self.entries.iter().map(|e| e.0));
            self.sorted_idx.extend(self.entries.iter().map(|e| e.1));
        }
    }
}

/// Read-only view of a built grid, shared by the parallel pair search.
struct Lookup<'a> {
    layout: GridLayout,
    cell_start: &'a [u32],
    sorted_keys: &'a [u64],
}

impl Lookup<'_> {
    /// Range of sorted spheres whose cell key lies in `first..=last`.
    #[inline]
    fn span(&self, first: u64, last: u64) -> Range<usize> {
        if self.layout.is_dense() {
            self.cell_start[first as usize] as usize..self.cell_start[last as usize + 1] as usize
        } else {
            let start = self.sorted_keys.partition_point(|&k| k < first);
            let len = self.sorted_keys[start..].partition_point(|&k| k <= last);
            start..start + len
        }
    }
}

impl BroadPhase for CellGrid {
    fn name(&self) -> &'static str {
        "cell_grid"
    }

    fn find_pairs(
        &mut self,
        positions: &[Vec3],
        radii: &[f64],
        active: &[bool],
        margin_m: f64,
        pairs: &mut Vec<[u32; 2]>,
    ) {
        pairs.clear();
        let margin = sanitize_margin(margin_m);
        let n = sphere_count(positions, radii, active);

        // Bounding box and largest radius of the valid spheres.
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let (mut r_max, mut count) = (0.0f64, 0usize);
        for i in 0..n {
            if let Some((p, r)) = sphere(positions, radii, active, i) {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
                r_max = r_max.max(r);
                count += 1;
            }
        }
        let cutoff = 2.0 * r_max + margin;
        // Never NaN (finite radii, sanitized margin); with a cut-off of 0 no
        // distance can be below it.
        if count < 2 || cutoff <= 0.0 {
            return;
        }
        let layout = GridLayout::new(lo, hi, cutoff, count);

        self.cell_of.clear();
        self.cell_of.resize(n, NO_CELL);
        self.cell_of.par_iter_mut().enumerate().for_each(|(i, c)| {
            if let Some((p, _)) = sphere(positions, radii, active, i) {
                *c = layout.coords(p);
            }
        });
        self.sort_by_cell(&layout, count);
        self.sorted.clear();
        self.sorted_idx
            .par_iter()
            .map(|&i| {
                let p = &positions[i as usize];
                [p.x, p.y, p.z, radii[i as usize]]
            })
            .collect_into_vec(&mut self.sorted);

        let lookup = Lookup { layout, cell_start: &self.cell_start, sorted_keys: &self.sorted_keys };
        let (cell_of, sorted, sorted_idx) = (&self.cell_of, &self.sorted, &self.sorted_idx);
        let chunks: Vec<Vec<[u32; 2]>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let mut out = Vec::new();
                let mut partners = Vec::new();
                for i in chunk * CHUNK..((chunk + 1) * CHUNK).min(n) {
                    let cell = cell_of[i];
                    if cell == NO_CELL {
                        continue;
                    }
                    let p = &positions[i];
                    let (pi, ri) = ([p.x, p.y, p.z], radii[i]);
                    partners.clear();
                    layout.for_each_neighbour_row(cell, |first, last| {
                        for k in lookup.span(first, last) {
                            let j = sorted_idx[k];
                            if j as usize > i {
                                let [x, y, z, rj] = sorted[k];
                                if within_reach(pi, ri, [x, y, z], rj, margin) {
                                    partners.push(j);
                                }
                            }
                        }
                    });
                    partners.sort_unstable();
                    out.extend(partners.iter().map(|&j| [i as u32, j]));
                }
                out
            })
            .collect();
        pairs.reserve(chunks.iter().map(Vec::len).sum());
        for chunk in &chunks {
            pairs.extend_from_slice(chunk);
        }
        // Between rebuilds the buffers would hold ~80 bytes per sphere for
        // nothing; allocating them again costs far less than the search.
        *self = CellGrid::default();
    }
}
