//! Putting a rank's part together: from the spheres it goes on owning,
//! which stay where they are in its arrays, and the records of those that
//! come to it (from rank 0 when the world is shared out, from its
//! neighbours at a rebuild). Only the spheres that change rank, and the
//! ghost copies, travel as records; the part's arrays and pair lists are
//! then rebuilt in the whole world's order, in one pass.

use super::record::{self, PairsTaken, RecordSource, SphereRecord};
use super::{walls_active, DomainError, Links, Owned};
use crate::clump::Clump;
use crate::contacts::{Adjacency, ContactResult, PairList};
use crate::domain::comm::Comm;
use crate::spheres::{Spheres, NO_CLUMP};
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};

/// A sphere of the part to come: one this rank keeps (its index in the
/// part as it was), or one that comes as a record (boxed: most rows are kept).
enum Row<S> {
    Kept(u32),
    Came(Box<SphereRecord<S>>),
}

/// What the part to come is made of, in the whole world's order, and
/// where each came from (`None`: owned here).
type Rows<S> = Vec<(Row<S>, Option<usize>)>;

impl<C: Comm> Links<C> {
    /// A rebuild: each sphere this rank owns goes to the rank whose slab
    /// holds its centre (a clump's members to that of the clump's centre).
    /// Those that stay are kept in place; the others are sent as records,
    /// with their contact states. The part is then put together as
    /// [`Links::settle`] does it, from the kept spheres and those that came.
    pub(super) fn migrate<L: ContactLaw>(&mut self, part: &mut World<L>) -> Result<(), DomainError> {
        let (here, ranks) = (self.comm.rank(), self.comm.size());
        let global = std::mem::take(&mut self.global);
        let clump_global = std::mem::take(&mut self.clump_global);
        let active = walls_active(part);
        let s = &part.spheres;
        let source = RecordSource::new(s, &part.sphere_pairs, &part.wall_pairs, &active, &global, &clump_global);
        let clump_rank: Vec<usize> = part.clumps.iter().map(|c| self.slabs.owner(&c.position)).collect();
        let mut kept = Kept::default();
        let mut leaving: Vec<Owned<L::State>> = (0..ranks).map(|_| Owned::default()).collect();
        for i in (0..s.len()).filter(|&i| self.owned[i]) {
            let rank = match s.clump[i] {
                NO_CLUMP => self.slabs.owner(&s.position[i]),
                c => clump_rank[c as usize],
            };
            match rank == here {
                true => kept.spheres.push(i as u32),
                false => leaving[rank].spheres.push(source.record(i, PairsTaken::WithState)),
            }
        }
        for (c, (clump, &rank)) in part.clumps.iter().zip(&clump_rank).enumerate() {
            let clump = record::clump_record(clump_global[c], clump, |m| global[m as usize]);
            match rank == here {
                true => kept.clumps.push(clump),
                false => leaving[rank].clumps.push(clump),
            }
        }
        let arrived = Owned::merged(self.exchange(leaving)?);
        let next = self.put_together(part, &source, kept, arrived)?;
        drop(source);
        self.install(part, next)
    }

    /// Puts together this rank's part from the records of the spheres and
    /// clumps it is to own (sorted by index in the whole world), when the
    /// world is shared out (`part` holds no sphere yet).
    pub(super) fn settle<L: ContactLaw>(
        &mut self,
        part: &mut World<L>,
        owned: Owned<L::State>,
    ) -> Result<(), DomainError> {
        let none = (Vec::new(), Vec::new());
        let active = walls_active(part);
        let source = RecordSource::new(&part.spheres, &part.sphere_pairs, &part.wall_pairs, &active, &none.0, &none.1);
        let next = self.put_together(part, &source, Kept::default(), owned)?;
        drop(source);
        self.install(part, next)
    }

    /// The part to come of the spheres `kept` of `part` (`source` gives
    /// their records) and `arrived`: sends copies of its spheres to the
    /// ranks whose spheres are within the ghost layer, receives theirs, and
    /// sets the links' indices for the new order.
    fn put_together<L: ContactLaw>(
        &mut self,
        part: &World<L>,
        source: &RecordSource<'_, L::State>,
        kept: Kept,
        arrived: Owned<L::State>,
    ) -> Result<NextPart<L::State>, DomainError> {
        let (here, ranks) = (self.comm.rank(), self.comm.size());
        let s = &part.spheres;
        let global_of = |row: &Row<L::State>| match row {
            Row::Kept(i) => source.global(*i as usize),
            Row::Came(r) => r.global,
        };
        let position_of = |row: &Row<L::State>| match row {
            Row::Kept(i) => (s.position[*i as usize], s.alive[*i as usize]),
            Row::Came(r) => (r.position, r.alive),
        };
        let kept_rows = kept.spheres.into_iter().map(Row::Kept).collect();
        let came_rows = arrived.spheres.into_iter().map(|r| Row::Came(Box::new(r))).collect();
        let owned_rows = record::merge_sorted(vec![kept_rows, came_rows], global_of);

        // The ghost copies: every owned sphere within another rank's box.
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for (x, _) in owned_rows.iter().map(position_of).filter(|(_, alive)| *alive) {
            lo = lo.inf(&x);
            hi = hi.sup(&x);
        }
        let layer = Vec3::repeat(self.ghost_layer_m);
        let boxes = self.gather(&[lo - layer, hi + layer])?;
        let inside = |x: &Vec3, b: &[Vec3; 2]| (0..3).all(|k| x[k] >= b[0][k] && x[k] <= b[1][k]);
        let mut outgoing: Vec<Vec<SphereRecord<L::State>>> = vec![Vec::new(); ranks];
        let mut sent_globals: Vec<Vec<u64>> = vec![Vec::new(); ranks];
        for row in &owned_rows {
            let (x, alive) = position_of(row);
            if !alive {
                continue;
            }
            for (rank, _) in boxes.iter().enumerate().filter(|&(rank, b)| rank != here && inside(&x, b)) {
                outgoing[rank].push(match row {
                    Row::Kept(i) => source.record(*i as usize, PairsTaken::WithState),
                    Row::Came(r) => (**r).clone(),
                });
                sent_globals[rank].push(global_of(row));
            }
        }
        let incoming = self.exchange(outgoing)?;
        let mut lists: Vec<Rows<L::State>> = vec![owned_rows.into_iter().map(|row| (row, None)).collect()];
        for (from, copies) in incoming.into_iter().enumerate() {
            lists.push(copies.into_iter().map(|r| (Row::Came(Box::new(r)), Some(from))).collect());
        }
        let rows = record::merge_sorted(lists, |(row, _)| global_of(row));

        // The links' indices in the new order.
        self.global = rows.iter().map(|(row, _)| global_of(row)).collect();
        self.owned = rows.iter().map(|(_, from)| from.is_none()).collect();
        self.global_of_id = (rows.iter().map(|(row, _)| row))
            .zip(&self.global)
            .map(|(row, &g)| match row {
                Row::Kept(i) => (s.id[*i as usize], g),
                Row::Came(r) => (r.id, g),
            })
            .collect();
        self.copies_held = vec![Vec::new(); ranks];
        for (i, (_, from)) in rows.iter().enumerate() {
            if let Some(from) = from {
                self.copies_held[*from].push(i as u32);
            }
        }
        let index_of = |g: &u64| self.global.binary_search(g).expect("an owned sphere is in the part") as u32;
        self.copies_sent = sent_globals.iter().map(|globals| globals.iter().map(index_of).collect()).collect();
        let mut clump_records = kept.clumps;
        clump_records.extend(arrived.clumps);
        clump_records.sort_by_key(|c| c.global);
        let (clumps, clump_global) = record::clumps_of(clump_records, &self.global);
        self.clump_global = clump_global;
        Ok(self.next_part(part, source, rows, clumps))
    }

    /// The arrays, pair lists and clumps of the part to come, made of `rows`
    /// (the links' indices already set for them).
    fn next_part<L: ContactLaw>(
        &self,
        part: &World<L>,
        source: &RecordSource<'_, L::State>,
        rows: Rows<L::State>,
        clumps: Vec<Clump>,
    ) -> NextPart<L::State> {
        let local_clump = |g: u32| self.clump_global.binary_search(&g).ok().map(|k| k as u32);
        let index_here = |g: u64| self.global.binary_search(&g).ok().map(|k| k as u32);
        // Room for every row and pair at once: the lists are large, and
        // growing them would copy them and touch fresh pages again and again.
        let (mut sphere_count, mut wall_count) = (0, 0);
        for (row, _) in &rows {
            match row {
                Row::Kept(i) => {
                    sphere_count += source.sphere_states(*i as usize).count();
                    wall_count += source.wall_states(*i as usize).count();
                }
                Row::Came(r) => {
                    sphere_count += r.sphere_pairs.len();
                    wall_count += r.wall_pairs.len();
                }
            }
        }
        let mut spheres = Spheres::with_capacity(&part.spheres.columns, rows.len());
        let mut sphere_pairs = PairList::with_capacity(sphere_count);
        let mut wall_pairs = PairList::with_capacity(wall_count);
        let mut held_before = Vec::with_capacity(rows.len());
        for (k, (row, _)) in rows.into_iter().enumerate() {
            let k = k as u32;
            match row {
                Row::Kept(i) => {
                    let i = i as usize;
                    let clump = match part.spheres.clump[i] {
                        NO_CLUMP => None,
                        c => local_clump(source.clump_global(c as usize)),
                    };
                    record::push_sphere(&mut spheres, &part.spheres, i, clump);
                    held_before.push(source.states_held(i));
                    let none = ContactResult::default();
                    for (j, state) in source.sphere_states(i) {
                        if let Some(j) = index_here(source.global(j as usize)) {
                            sphere_pairs.push([k, j], Some(state.clone()), none);
                        }
                    }
                    for (w, state) in source.wall_states(i) {
                        wall_pairs.push([k, w], Some(state.clone()), none);
                    }
                }
                Row::Came(r) => {
                    record::push_record(&mut spheres, &r, local_clump);
                    held_before.push(r.states_held);
                    record::push_pairs(&mut sphere_pairs, &mut wall_pairs, k, *r, index_here);
                }
            }
        }
        NextPart { spheres, sphere_pairs, wall_pairs, clumps, held_before }
    }

    /// Makes `next` the part, rebuilds its pairs, and refuses it when an
    /// owned sphere holds fewer states than it did before (a partner beyond
    /// the ghost layer).
    fn install<L: ContactLaw>(&mut self, part: &mut World<L>, next: NextPart<L::State>) -> Result<(), DomainError> {
        part.spheres = next.spheres;
        part.sphere_pairs = next.sphere_pairs;
        part.wall_pairs = next.wall_pairs;
        part.clumps = next.clumps;
        part.adjacency = Adjacency::default();
        part.rebuild_pairs_of(Some(&self.owned));
        let held = record::states_held(&part.spheres, &part.sphere_pairs, &part.wall_pairs, &walls_active(part));
        let lost = (next.held_before.iter().enumerate())
            .find(|&(i, &before)| self.owned[i] && held[i] < before)
            .map(|(i, _)| part.spheres.id[i]);
        // Every rank refuses alike, with the first rank's finding.
        match self.gather(&lost)?.into_iter().flatten().next() {
            Some(id) => {
                Err(DomainError::BeyondGhostLayer { id, ghost_layer_m: self.ghost_layer_m, step: part.step_count })
            }
            None => Ok(()),
        }
    }
}

/// The spheres (indices in the part) and clumps (as records) that a rank
/// goes on owning at a rebuild.
#[derive(Default)]
struct Kept {
    spheres: Vec<u32>,
    clumps: Vec<record::ClumpRecord>,
}

/// A part put together, before its pairs are rebuilt: and, for each
/// sphere, the pairs with a state it was a body of before.
struct NextPart<S> {
    spheres: Spheres,
    sphere_pairs: PairList<S>,
    wall_pairs: PairList<S>,
    clumps: Vec<Clump>,
    held_before: Vec<u32>,
}
