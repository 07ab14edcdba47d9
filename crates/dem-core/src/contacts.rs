//! Persistent contact state, stored in arrays that follow the candidate-pair
//! list (no hash map in the hot loop).
//!
//! Between two broad-phase rebuilds the pair list is fixed: slot k holds the
//! pair, the law's state (`None` while the pair does not touch) and the last
//! step's result. A rebuild merges the new sorted list with the old one
//! (dem-contact's [`ContactStore`]), so state survives it, and pairs still
//! alive (a bond across a gap) are kept even if the broad phase did not
//! report them.

use dem_contact::{ContactStore, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The result of one contact in the last step: what the force sums and the
/// measures read (zero for a pair not in contact).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactResult {
    /// Force on body 1, N (body 2 gets the opposite).
    pub force_on_1: Vec3,
    /// Torque on body 1 about its centre and on body 2 about its centre
    /// (zero for a wall), N·m: the force's moment about the contact point
    /// plus the law's couple.
    pub torques: [Vec3; 2],
    /// Overlap, m (negative: gap of a bond).
    pub overlap_m: f64,
    /// Normal force, N, positive in compression.
    pub normal_force_n: f64,
    /// Magnitude of the shear force, N.
    pub shear_force_n: f64,
    /// The contact carried force this step (false: it has ended, or the pair does not touch).
    pub alive: bool,
}

/// Candidate pairs with their contact states.
///
/// The list keeps two invariants, which only the engine can change:
///
/// * the pairs are sorted ascending by (first, second) and unique: the
///   broad phase lists them so, and [`PairList::rebuild`] merges in order
///   (so [`PairList::find`] is a binary search). A sphere–sphere pair is
///   `[i, j]` with `i < j`; a sphere–wall pair is `[sphere, wall]`;
/// * slot k of the pairs, the states and the results is pair k: the three
///   arrays are of equal length, and only a rebuild changes it.
///
/// Outside dem-core they are read through [`PairList::pairs`],
/// [`PairList::states`] and [`PairList::results`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PairList<S> {
    /// Pair k: [sphere, sphere] or [sphere, wall].
    pub(crate) pairs: Vec<[u32; 2]>,
    /// Law state of pair k while in contact.
    pub(crate) states: Vec<Option<S>>,
    /// Result of pair k in the last step (saved, so measures taken right
    /// after a resume match those of an uninterrupted run).
    pub(crate) results: Vec<ContactResult>,
}

impl<S> Default for PairList<S> {
    fn default() -> Self {
        PairList { pairs: Vec::new(), states: Vec::new(), results: Vec::new() }
    }
}

impl<S> PairList<S> {
    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when there are no candidate pairs.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The pairs, sorted: pair k is `[sphere, sphere]` (`i < j`) or `[sphere, wall]`.
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// The law state of each pair (`None`: the pair does not touch).
    pub fn states(&self) -> &[Option<S>] {
        &self.states
    }

    /// The result of each pair in the last step (zero for a pair not in contact).
    pub fn results(&self) -> &[ContactResult] {
        &self.results
    }

    /// The slot of `pair` (`[i, j]`, `i < j`, or `[sphere, wall]`), if it is
    /// a candidate: a binary search of the sorted pairs.
    pub fn find(&self, pair: [u32; 2]) -> Option<usize> {
        self.pairs.binary_search(&pair).ok()
    }

    /// Calls `chunk(pairs, states, results)` on consecutive runs of `size`
    /// pairs, in parallel (each run is one task and touches only its
    /// slots), and joins the lists the calls return in pair order.
    pub(crate) fn collect_chunks<T: Send>(
        &mut self,
        size: usize,
        chunk: impl Fn(&[[u32; 2]], &mut [Option<S>], &mut [ContactResult]) -> Vec<T> + Sync + Send,
    ) -> Vec<T>
    where
        S: Send,
    {
        let chunks = self.pairs.par_chunks(size).zip(self.states.par_chunks_mut(size));
        chunks
            .zip(self.results.par_chunks_mut(size))
            .flat_map_iter(|((pairs, states), results)| chunk(pairs, states, results))
            .collect()
    }

    /// No pairs, with room for `capacity`.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        PairList {
            pairs: Vec::with_capacity(capacity),
            states: Vec::with_capacity(capacity),
            results: Vec::with_capacity(capacity),
        }
    }

    /// Appends `pair` with `state` and `result` (the list must stay sorted:
    /// pairs are appended in order).
    pub(crate) fn push(&mut self, pair: [u32; 2], state: Option<S>, result: ContactResult) {
        self.pairs.push(pair);
        self.states.push(state);
        self.results.push(result);
    }

    /// Number of pairs holding a contact state.
    pub fn active_count(&self) -> usize {
        self.states.iter().filter(|s| s.is_some()).count()
    }

    /// Replaces the candidates by `new_pairs` (sorted, unique), carrying over
    /// the state of every pair in both lists, and keeping old pairs that
    /// still hold state. `keep(pair)` may veto an old pair (e.g. a deleted sphere).
    ///
    /// The merge is dem-contact's [`ContactStore::rebuild_with`] (in place:
    /// the states are never held twice, and at a million spheres they are
    /// most of the memory). The engine keeps every unlisted pair that holds a
    /// state, not only those [`dem_contact::ContactLaw::keeps_contact`]
    /// names: it ends a state as soon as the law says the contact has ended,
    /// so a state held is a live contact.
    pub fn rebuild(&mut self, new_pairs: Vec<[u32; 2]>, keep: impl Fn(&[u32; 2]) -> bool) {
        self.results = Vec::new();
        let mut store = ContactStore::from_parts(std::mem::take(&mut self.pairs), std::mem::take(&mut self.states));
        store.rebuild_with(&new_pairs, |pair, _| keep(pair));
        (self.pairs, self.states) = store.into_parts();
        self.results = vec![ContactResult::default(); self.pairs.len()];
    }
}

/// One entry of a sphere's row in [`Adjacency`]: a pair and which of its
/// two bodies the sphere is, in four bytes (the side in the top bit).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdjacencyEntry(u32);

impl AdjacencyEntry {
    const SECOND_BODY: u32 = 1 << 31;

    fn new(pair: usize, side: usize) -> Self {
        let pair = u32::try_from(pair).ok().filter(|&k| k < Self::SECOND_BODY);
        let pair = pair.expect("fewer than 2^31 candidate pairs");
        AdjacencyEntry(if side == 0 { pair } else { pair | Self::SECOND_BODY })
    }

    /// Index of the pair.
    #[inline(always)]
    pub fn pair(self) -> usize {
        (self.0 & !Self::SECOND_BODY) as usize
    }

    /// 0 when the sphere is the pair's first body, 1 when it is the second.
    #[inline(always)]
    pub fn side(self) -> usize {
        (self.0 >> 31) as usize
    }
}

/// For each sphere, the pairs it belongs to (compressed rows), in pair order,
/// so that forces are summed per sphere in a fixed order, in parallel.
#[derive(Clone, Debug, Default)]
pub struct Adjacency {
    /// Entries of sphere i are `entries[offsets[i]..offsets[i + 1]]`.
    pub(crate) offsets: Vec<u32>,
    /// The pairs of each sphere, row after row.
    pub(crate) entries: Vec<AdjacencyEntry>,
}

impl Adjacency {
    /// Builds the rows of `sphere_count` spheres from sphere–sphere pairs.
    pub fn build(sphere_count: usize, pairs: &[[u32; 2]]) -> Self {
        let mut counts = vec![0u32; sphere_count + 1];
        for p in pairs {
            counts[p[0] as usize + 1] += 1;
            counts[p[1] as usize + 1] += 1;
        }
        for i in 0..sphere_count {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut entries = vec![AdjacencyEntry(0); 2 * pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            for (side, &s) in p.iter().enumerate() {
                let slot = &mut fill[s as usize];
                entries[*slot as usize] = AdjacencyEntry::new(k, side);
                *slot += 1;
            }
        }
        Adjacency { offsets: counts, entries }
    }

    /// Entries of sphere `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[AdjacencyEntry] {
        &self.entries[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rebuild_keeps_state_of_surviving_and_bonded_pairs() {
        let mut list: PairList<u8> = PairList::default();
        list.rebuild(vec![[0, 1], [0, 2], [1, 3]], |_| true);
        list.states[0] = Some(7); // [0,1] touching
        list.states[2] = Some(9); // [1,3] bonded across a gap
        list.rebuild(vec![[0, 1], [2, 3]], |_| true);
        assert_eq!(list.pairs, vec![[0, 1], [1, 3], [2, 3]]);
        assert_eq!(list.states, vec![Some(7), Some(9), None]);
        list.rebuild(vec![[2, 3]], |p| p[1] != 3);
        assert_eq!(list.pairs, vec![[0, 1], [2, 3]]);
        assert_eq!(list.states, vec![Some(7), None]);
        assert_eq!(list.results, vec![ContactResult::default(); 2]);
        assert_eq!((list.find([2, 3]), list.find([1, 3]), list.find([3, 2])), (Some(1), None, None));
    }

    #[test]
    fn a_candidate_pair_costs_240_bytes() {
        // The memory budget of issue 5 (1 KiB per sphere at 1e6 spheres with
        // about 2.5 candidate pairs each) rests on these sizes.
        use dem_contact::law::CohesiveState;
        use std::mem::size_of;
        assert_eq!(size_of::<Option<CohesiveState>>(), 120);
        assert_eq!(size_of::<ContactResult>(), 104);
        // The pair itself, its state, its result and its two adjacency entries.
        let per_pair = size_of::<[u32; 2]>()
            + size_of::<Option<CohesiveState>>()
            + size_of::<ContactResult>()
            + 2 * size_of::<AdjacencyEntry>();
        assert_eq!(per_pair, 240);
    }

    #[test]
    fn adjacency_lists_each_pair_twice() {
        let a = Adjacency::build(4, &[[0, 1], [0, 3], [1, 2]]);
        let row = |i: usize| -> Vec<(usize, usize)> { a.of(i).iter().map(|e| (e.pair(), e.side())).collect() };
        assert_eq!(row(0), [(0, 0), (1, 0)]);
        assert_eq!(row(1), [(0, 1), (2, 0)]);
        assert_eq!(row(3), [(1, 1)]);
    }
}
