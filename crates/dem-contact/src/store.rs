//! Contact states that survive broad-phase rebuilds.
//!
//! A law's state (springs, bond) must follow its pair from one candidate
//! list to the next. [`ContactStore`] keeps the pairs sorted, each with its
//! state (`None` while the pair has none: it does not touch, or has not yet
//! touched), in two arrays that follow the list, so the contact loop reads
//! them in order (no hash map). After each broad-phase rebuild,
//! [`ContactStore::rebuild`] merges the new candidate list:
//!
//! * a pair still listed keeps its state;
//! * a pair no longer listed is kept if the law says its state must persist
//!   ([`ContactLaw::keeps_contact`]: an intact bond, which holds across a gap
//!   wider than the skin), and dropped otherwise;
//! * a new pair starts with no state.
//!
//! Between rebuilds, the caller creates a state when a pair first touches
//! ([`ContactLaw::new_contact`]), advances it ([`ContactLaw::compute`]), and
//! sets it back to `None` when the law says the contact has ended
//! ([`crate::LawOutput::alive`] false).
//!
//! The merge works in place (a forward pass drops, a backward pass inserts):
//! the states are never held twice, which matters when they are most of the
//! memory (a million spheres).

use crate::law::ContactLaw;

/// Candidate pairs with their contact states, sorted by pair.
///
/// Pairs are `[u32; 2]` ordered lexicographically and unique; the store
/// does not require `pair[0] < pair[1]` (a sphere–wall pair may be
/// `[sphere, wall]`). Slot `k` holds pair `k` and its state.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactStore<S> {
    pairs: Vec<[u32; 2]>,
    states: Vec<Option<S>>,
}

impl<S> Default for ContactStore<S> {
    fn default() -> Self {
        ContactStore { pairs: Vec::new(), states: Vec::new() }
    }
}

/// True when `pairs` is sorted ascending without duplicates.
fn strictly_sorted(pairs: &[[u32; 2]]) -> bool {
    pairs.windows(2).all(|w| w[0] < w[1])
}

impl<S> ContactStore<S> {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// A store of `pairs` with their `states` (slot by slot), e.g. saved
    /// with [`ContactStore::into_parts`].
    ///
    /// Bad input is repaired, not refused: missing states are `None`, extra
    /// states are dropped, unsorted pairs are sorted (each keeping its
    /// state), and of a repeated pair the first slot is kept. Valid parts
    /// are taken as they are, after one pass that checks them.
    pub fn from_parts(mut pairs: Vec<[u32; 2]>, mut states: Vec<Option<S>>) -> Self {
        states.resize_with(pairs.len(), || None);
        if !strictly_sorted(&pairs) {
            let mut slots: Vec<([u32; 2], Option<S>)> = pairs.into_iter().zip(states).collect();
            // Stable: of equal pairs, the first slot comes first.
            slots.sort_by_key(|(pair, _)| *pair);
            slots.dedup_by_key(|(pair, _)| *pair);
            (pairs, states) = slots.into_iter().unzip();
        }
        ContactStore { pairs, states }
    }

    /// The pairs and their states, slot by slot.
    pub fn into_parts(self) -> (Vec<[u32; 2]>, Vec<Option<S>>) {
        (self.pairs, self.states)
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when the store holds no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The pairs, sorted.
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// The state of each pair (`None`: no contact state).
    pub fn states(&self) -> &[Option<S>] {
        &self.states
    }

    /// The pairs, and their states to change (create, advance, end), in
    /// one borrow: slot `k` of both is pair `k`.
    pub fn slots_mut(&mut self) -> (&[[u32; 2]], &mut [Option<S>]) {
        (&self.pairs, &mut self.states)
    }

    /// The state of `pair`, if the store lists the pair and it holds one.
    pub fn get(&self, pair: [u32; 2]) -> Option<&S> {
        let k = self.pairs.binary_search(&pair).ok()?;
        self.states[k].as_ref()
    }

    /// Number of pairs holding a state.
    pub fn state_count(&self) -> usize {
        self.states.iter().filter(|s| s.is_some()).count()
    }

    /// Merges a new candidate list (from [`crate::broad_phase::BroadPhase::find_pairs`])
    /// as the [module documentation](self) says: listed pairs keep their
    /// state, unlisted pairs are kept while `law.keeps_contact` says so, new
    /// pairs start without state.
    ///
    /// `candidates` should be sorted and unique, as `find_pairs` gives them;
    /// any other list is sorted and deduplicated first (in a copy).
    pub fn rebuild<L: ContactLaw<State = S>>(&mut self, candidates: &[[u32; 2]], law: &L) {
        self.rebuild_with(candidates, |_, state| law.keeps_contact(state));
    }

    /// [`ContactStore::rebuild`] with the rule for unlisted pairs given by
    /// `keep(pair, state)`, called once for each pair that holds a state
    /// and is not in `candidates` (true: keep the pair and its state).
    pub fn rebuild_with(&mut self, candidates: &[[u32; 2]], keep: impl FnMut(&[u32; 2], &S) -> bool) {
        if strictly_sorted(candidates) {
            self.merge(candidates, keep);
        } else {
            let mut sorted = candidates.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            self.merge(&sorted, keep);
        }
    }

    fn merge(&mut self, candidates: &[[u32; 2]], keep: impl FnMut(&[u32; 2], &S) -> bool) {
        let kept = self.drop_stale(candidates, keep);
        self.insert_new(candidates, kept);
    }

    /// Forward pass: keeps, in order, the old pairs that are in `candidates`
    /// or hold a state `keep` accepts; returns how many.
    fn drop_stale(&mut self, candidates: &[[u32; 2]], mut keep: impl FnMut(&[u32; 2], &S) -> bool) -> usize {
        let mut kept = 0;
        let mut n = 0;
        for k in 0..self.pairs.len() {
            let p = self.pairs[k];
            while n < candidates.len() && candidates[n] < p {
                n += 1;
            }
            let listed = n < candidates.len() && candidates[n] == p;
            if listed || self.states[k].as_ref().is_some_and(|s| keep(&p, s)) {
                self.pairs.swap(kept, k);
                self.states.swap(kept, k);
                kept += 1;
            }
        }
        self.pairs.truncate(kept);
        self.states.truncate(kept);
        kept
    }

    /// Backward pass: merges the `candidates` not yet in the first `kept`
    /// (sorted) pairs into the list, from the end, without a second buffer.
    fn insert_new(&mut self, candidates: &[[u32; 2]], kept: usize) {
        let (mut i, mut added) = (0, 0);
        for p in candidates {
            while i < kept && self.pairs[i] < *p {
                i += 1;
            }
            if !(i < kept && self.pairs[i] == *p) {
                added += 1;
            }
        }
        let total = kept + added;
        self.pairs.reserve_exact(added);
        self.states.reserve_exact(added);
        self.pairs.resize(total, [0, 0]);
        self.states.resize_with(total, || None);
        // Slots in [old, write) are free and hold None.
        let (mut old, mut next_new, mut write) = (kept, candidates.len(), total);
        while next_new > 0 {
            let p = candidates[next_new - 1];
            write -= 1;
            if old > 0 && self.pairs[old - 1] >= p {
                if self.pairs[old - 1] == p {
                    next_new -= 1;
                }
                old -= 1;
                self.pairs[write] = self.pairs[old];
                self.states.swap(write, old);
            } else {
                self.pairs[write] = p;
                self.states[write] = None;
                next_new -= 1;
            }
        }
    }
}

#[cfg(test)]
mod tests;
