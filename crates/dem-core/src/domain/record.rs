//! A sphere as it travels between ranks: every per-sphere quantity of
//! [`Spheres`], its index in the whole world, and the pairs it is the first
//! body of, with their contact states (and, when the whole world is put
//! together, their last results).

use crate::clump::Clump;
use crate::contacts::{ContactResult, PairList};
use crate::spheres::{Motion, Spheres, NO_CLUMP};
use crate::user_columns::UserColumns;
use dem_contact::Vec3;
use serde::{Deserialize, Serialize};

/// One pair of a travelling sphere: the partner (the other sphere's index
/// in the whole world, or the wall's index), the state and the last result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct PairRecord<S> {
    pub partner: u64,
    pub state: Option<S>,
    pub result: ContactResult,
}

/// One sphere and the pairs it is body 1 of.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SphereRecord<S> {
    /// Index in the whole world (the order of every per-sphere sum).
    pub global: u64,
    pub id: u64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    pub force: Vec3,
    pub torque: Vec3,
    pub radius: f64,
    pub mass: f64,
    pub body_mass: f64,
    pub inertia: f64,
    pub material: u32,
    /// Index in the whole world of its clump, or [`NO_CLUMP`].
    pub clump: u32,
    pub member_slot: u32,
    pub motion: Motion,
    pub alive: bool,
    pub columns: Vec<f64>,
    /// Sphere pairs [this, partner], partner after this one in the whole world.
    pub sphere_pairs: Vec<PairRecord<S>>,
    /// Wall pairs [this, wall].
    pub wall_pairs: Vec<PairRecord<S>>,
    /// Pairs with a state that this sphere is either body of (a check that
    /// none is lost on the way: see [`crate::domain`]).
    pub states_held: u32,
}

/// A clump as it travels with its members (they always go to the clump's
/// rank): its index in the whole world, and the clump with the members
/// named by their indices in the whole world.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct ClumpRecord {
    pub global: u32,
    pub clump: Clump,
}

/// Which pairs a record takes along.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum PairsTaken {
    /// Those with a state (enough to go on stepping).
    WithState,
    /// All candidates, with their results (for the whole world's copy).
    All,
}

/// The pairs of `list` in `slots` (those of one first body), with partners
/// renamed by `partner_name`.
fn pairs_of<S: Clone>(
    list: &PairList<S>,
    slots: std::ops::Range<usize>,
    taken: PairsTaken,
    partner_name: impl Fn(u32) -> u64,
) -> Vec<PairRecord<S>> {
    slots
        .filter(|&k| taken == PairsTaken::All || list.states[k].is_some())
        .map(|k| PairRecord {
            partner: partner_name(list.pairs[k][1]),
            state: list.states[k].clone(),
            result: if taken == PairsTaken::All { list.results[k] } else { ContactResult::default() },
        })
        .collect()
}

/// Where the pairs of each sphere of `count` as first body start in
/// `pairs` (sorted, so they are consecutive): sphere i's are the slots
/// `starts[i]..starts[i + 1]`.
fn first_body_starts(count: usize, pairs: &[[u32; 2]]) -> Vec<usize> {
    let mut starts = vec![0; count + 1];
    for p in pairs {
        starts[p[0] as usize + 1] += 1;
    }
    for i in 0..count {
        starts[i + 1] += starts[i];
    }
    starts
}

/// What the records of a world's spheres are made from.
pub(crate) struct RecordSource<'a, S> {
    spheres: &'a Spheres,
    sphere_pairs: &'a PairList<S>,
    wall_pairs: &'a PairList<S>,
    sphere_starts: Vec<usize>,
    wall_starts: Vec<usize>,
    /// Index in the whole world of each sphere of `spheres`.
    global: &'a [u64],
    /// Index in the whole world of each clump (by the index in `spheres.clump`).
    clump_global: &'a [u32],
    /// Pairs with state each sphere is a body of ([`states_held`]).
    states_held: Vec<u32>,
}

impl<'a, S: Clone> RecordSource<'a, S> {
    /// The source of records of the spheres of these lists, whose indices
    /// in the whole world `global` and `clump_global` give (`wall_active`:
    /// whether each wall is in place).
    pub fn new(
        spheres: &'a Spheres,
        sphere_pairs: &'a PairList<S>,
        wall_pairs: &'a PairList<S>,
        wall_active: &[bool],
        global: &'a [u64],
        clump_global: &'a [u32],
    ) -> Self {
        let n = spheres.len();
        RecordSource {
            spheres,
            sphere_pairs,
            wall_pairs,
            sphere_starts: first_body_starts(n, &sphere_pairs.pairs),
            wall_starts: first_body_starts(n, &wall_pairs.pairs),
            global,
            clump_global,
            states_held: states_held(spheres, sphere_pairs, wall_pairs, wall_active),
        }
    }

    /// The record of sphere `i`.
    pub fn record(&self, i: usize, taken: PairsTaken) -> SphereRecord<S> {
        let s = self.spheres;
        let sphere_slots = self.sphere_starts[i]..self.sphere_starts[i + 1];
        let wall_slots = self.wall_starts[i]..self.wall_starts[i + 1];
        SphereRecord {
            global: self.global[i],
            id: s.id[i],
            position: s.position[i],
            velocity: s.velocity[i],
            angular_velocity: s.angular_velocity[i],
            force: s.force[i],
            torque: s.torque[i],
            radius: s.radius[i],
            mass: s.mass[i],
            body_mass: s.body_mass[i],
            inertia: s.inertia[i],
            material: s.material[i],
            clump: match s.clump[i] {
                NO_CLUMP => NO_CLUMP,
                c => self.clump_global[c as usize],
            },
            member_slot: s.member_slot[i],
            motion: s.motion[i],
            alive: s.alive[i],
            columns: s.columns.row(i).to_vec(),
            sphere_pairs: pairs_of(self.sphere_pairs, sphere_slots, taken, |j| self.global[j as usize]),
            wall_pairs: pairs_of(self.wall_pairs, wall_slots, taken, u64::from),
            states_held: self.states_held[i],
        }
    }
}

impl<S> RecordSource<'_, S> {
    /// Index in the whole world of sphere `i`.
    pub fn global(&self, i: usize) -> u64 {
        self.global[i]
    }

    /// Index in the whole world of clump `c`.
    pub fn clump_global(&self, c: usize) -> u32 {
        self.clump_global[c]
    }

    /// Pairs with a state that sphere `i` is a body of ([`states_held`]).
    pub fn states_held(&self, i: usize) -> u32 {
        self.states_held[i]
    }

    /// The sphere pairs with a state that sphere `i` is the first body of:
    /// the partner's index here, and the state, by partner.
    pub fn sphere_states(&self, i: usize) -> impl Iterator<Item = (u32, &S)> {
        states_in(self.sphere_pairs, self.sphere_starts[i]..self.sphere_starts[i + 1])
    }

    /// The wall pairs with a state of sphere `i`: the wall, and the state, by wall.
    pub fn wall_states(&self, i: usize) -> impl Iterator<Item = (u32, &S)> {
        states_in(self.wall_pairs, self.wall_starts[i]..self.wall_starts[i + 1])
    }
}

/// The second bodies and states of the pairs of `list` in `slots` that have a state.
fn states_in<S>(list: &PairList<S>, slots: std::ops::Range<usize>) -> impl Iterator<Item = (u32, &S)> {
    slots.filter_map(move |k| list.states[k].as_ref().map(|state| (list.pairs[k][1], state)))
}

/// Pairs with a state that each sphere of `spheres` is a body of, of those
/// that a rebuild keeps: between live spheres, or of a live sphere and a
/// wall in place (`wall_active`). A removed wall's contacts end at the
/// rebuild, as on one rank.
pub(crate) fn states_held<S>(
    spheres: &Spheres,
    sphere_pairs: &PairList<S>,
    wall_pairs: &PairList<S>,
    wall_active: &[bool],
) -> Vec<u32> {
    let alive = &spheres.alive;
    let mut held = vec![0u32; spheres.len()];
    for (p, state) in sphere_pairs.pairs.iter().zip(&sphere_pairs.states) {
        let [i, j] = p.map(|v| v as usize);
        if state.is_some() && alive[i] && alive[j] {
            held[i] += 1;
            held[j] += 1;
        }
    }
    for (p, state) in wall_pairs.pairs.iter().zip(&wall_pairs.states) {
        let i = p[0] as usize;
        if state.is_some() && alive[i] && wall_active[p[1] as usize] {
            held[i] += 1;
        }
    }
    held
}

/// Spheres made of `records` (in their order), with `columns`' names;
/// `local_clump` gives the index here of a clump by its index in the whole
/// world (`None`: the clump is not here, as for a ghost member).
pub(crate) fn spheres_of<S>(
    records: &[SphereRecord<S>],
    columns: &UserColumns,
    local_clump: impl Fn(u32) -> Option<u32>,
) -> Spheres {
    let mut s = Spheres { columns: columns.without_rows(), ..Spheres::default() };
    for r in records {
        push_record(&mut s, r, &local_clump);
    }
    s
}

/// Appends the sphere of record `r` to `s` ([`spheres_of`]).
pub(crate) fn push_record<S>(s: &mut Spheres, r: &SphereRecord<S>, local_clump: impl Fn(u32) -> Option<u32>) {
    s.id.push(r.id);
    s.position.push(r.position);
    s.velocity.push(r.velocity);
    s.angular_velocity.push(r.angular_velocity);
    s.force.push(r.force);
    s.torque.push(r.torque);
    s.radius.push(r.radius);
    s.mass.push(r.mass);
    s.body_mass.push(r.body_mass);
    s.inertia.push(r.inertia);
    s.material.push(r.material);
    let clump = if r.clump == NO_CLUMP { None } else { local_clump(r.clump) };
    s.clump.push(clump.unwrap_or(NO_CLUMP));
    s.member_slot.push(if clump.is_some() { r.member_slot } else { 0 });
    s.motion.push(r.motion);
    s.alive.push(r.alive);
    s.columns.push_values(&r.columns);
}

/// Appends sphere `i` of `from` to `s`, in clump `clump` (its index in `s`'s
/// world; `None` for a sphere of no clump, or a member whose clump is not there).
pub(crate) fn push_sphere(s: &mut Spheres, from: &Spheres, i: usize, clump: Option<u32>) {
    s.id.push(from.id[i]);
    s.position.push(from.position[i]);
    s.velocity.push(from.velocity[i]);
    s.angular_velocity.push(from.angular_velocity[i]);
    s.force.push(from.force[i]);
    s.torque.push(from.torque[i]);
    s.radius.push(from.radius[i]);
    s.mass.push(from.mass[i]);
    s.body_mass.push(from.body_mass[i]);
    s.inertia.push(from.inertia[i]);
    s.material.push(from.material[i]);
    s.clump.push(clump.unwrap_or(NO_CLUMP));
    s.member_slot.push(if clump.is_some() { from.member_slot[i] } else { 0 });
    s.motion.push(from.motion[i]);
    s.alive.push(from.alive[i]);
    s.columns.push_values(from.columns.row(i));
}

/// The pair lists of spheres made of `records` (sorted by `global`, which
/// gives each record's index in the whole world): every pair a record
/// takes along whose partner is among them.
pub(crate) fn pair_lists_of<S>(records: Vec<SphereRecord<S>>) -> (PairList<S>, PairList<S>) {
    let globals: Vec<u64> = records.iter().map(|r| r.global).collect();
    let index_here = |g: u64| globals.binary_search(&g).ok().map(|j| j as u32);
    let mut spheres = PairList::default();
    let mut walls = PairList::default();
    for (i, r) in records.into_iter().enumerate() {
        push_pairs(&mut spheres, &mut walls, i as u32, r, index_here);
    }
    (spheres, walls)
}

/// Appends the pairs that record `r` takes along, as those of sphere `k`,
/// to the lists: each sphere pair whose partner is here (`index_here`
/// gives its index from its index in the whole world), and each wall pair,
/// with its state and last result.
pub(crate) fn push_pairs<S>(
    spheres: &mut PairList<S>,
    walls: &mut PairList<S>,
    k: u32,
    r: SphereRecord<S>,
    index_here: impl Fn(u64) -> Option<u32>,
) {
    for p in r.sphere_pairs {
        if let Some(j) = index_here(p.partner) {
            spheres.push([k, j], p.state, p.result);
        }
    }
    for p in r.wall_pairs {
        walls.push([k, p.partner as u32], p.state, p.result);
    }
}

/// The clumps of `records` (sorted by index in the whole world), their
/// members renamed from indices in the whole world to indices among the
/// spheres of `globals` (sorted), where every member is.
pub(crate) fn clumps_of(records: Vec<ClumpRecord>, globals: &[u64]) -> (Vec<Clump>, Vec<u32>) {
    let mut clump_global = Vec::with_capacity(records.len());
    let clumps = records
        .into_iter()
        .map(|mut r| {
            clump_global.push(r.global);
            for m in &mut r.clump.members {
                *m = globals.binary_search(&u64::from(*m)).expect("a clump's members are on its rank") as u32;
            }
            r.clump
        })
        .collect();
    (clumps, clump_global)
}

/// The record of `clump`, its index in the whole world `global`, its
/// members renamed by `global_of` (index here to index in the whole world).
pub(crate) fn clump_record(global: u32, clump: &Clump, global_of: impl Fn(u32) -> u64) -> ClumpRecord {
    let mut clump = clump.clone();
    for m in &mut clump.members {
        *m = global_of(*m) as u32;
    }
    ClumpRecord { global, clump }
}

/// The items of `lists`, each sorted by `key`, merged into one list sorted
/// by `key`, each item moved once (records are large: sorting them would
/// move each many times). Of equal keys, the earlier list's come first.
pub(crate) fn merge_sorted<T>(lists: Vec<Vec<T>>, key: impl Fn(&T) -> u64) -> Vec<T> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let total = lists.iter().map(Vec::len).sum();
    let mut sources: Vec<std::iter::Peekable<std::vec::IntoIter<T>>> =
        lists.into_iter().map(|l| l.into_iter().peekable()).collect();
    let mut heads: BinaryHeap<Reverse<(u64, usize)>> = BinaryHeap::new();
    for (k, source) in sources.iter_mut().enumerate() {
        if let Some(item) = source.peek() {
            heads.push(Reverse((key(item), k)));
        }
    }
    let mut merged = Vec::with_capacity(total);
    while let Some(Reverse((_, k))) = heads.pop() {
        let item = sources[k].next().expect("a head");
        merged.push(item);
        if let Some(next) = sources[k].peek() {
            heads.push(Reverse((key(next), k)));
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::merge_sorted;

    #[test]
    fn sorted_lists_merge_in_order() {
        let merged = merge_sorted(vec![vec![1, 4, 9], vec![], vec![2, 3, 10], vec![4, 5]], |&x| x);
        assert_eq!(merged, vec![1, 2, 3, 4, 4, 5, 9, 10]);
    }
}
