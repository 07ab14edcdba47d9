//! Domain decomposition: one world split over several ranks (MPI processes,
//! or threads standing in for them), each stepping the spheres it owns with
//! ghost copies of their neighbours, to the same bits as the whole world
//! stepped on its own.
//!
//! How the bits stay the same:
//!
//! * each rank's part is a [`World`] of its own spheres and ghost copies of
//!   every other sphere within a ghost layer of them, **in the order of the
//!   whole world** (each sphere keeps its index there). A sphere's pairs, and
//!   so the order in which its contact forces are summed, are then those of
//!   the whole world;
//! * a pair with spheres on two ranks is computed on both, from the same
//!   inputs, so its state evolves identically on both (no forces are sent
//!   back); pairs of two ghosts are not computed at all;
//! * after each integration the owners send their spheres' new motion to
//!   the ranks holding copies, so every copy is exact at the next step;
//! * the pairs are rebuilt on every rank when any rank needs it; spheres
//!   then move to the rank whose slab holds their centre, each taking its
//!   contact states along (those it is the first body of), and the ghost
//!   copies are sent anew. A check counts the states of each sphere before
//!   and after: a bond stretched beyond the ghost layer is refused, by
//!   every rank alike;
//! * the walls' forces are summed over all ranks in the whole world's order
//!   (by sphere, then wall), and each bond break is reported once, by the
//!   rank that owns its first sphere.
//!
//! A clump and all its members belong to the rank whose slab holds the
//! clump's centre, wherever the members are; other ranks hold copies of
//! the members near their spheres, as of any sphere.

mod built;
pub mod comm;
pub mod from_root;
mod pieces;
mod record;
mod saved;
mod settle;
mod slabs;

use crate::events::{BondPartner, BreakEvent};
use crate::measures::{FigureSums, Figures, SphereTotals};
use crate::record::FinalSphere;
use crate::sample::{box_volume_m3, SampleMeasures, SampleSums};
use crate::spheres::NO_CLUMP;
use crate::step::StepLinks;
use crate::wall::Wall;
use crate::world::World;
use comm::{Comm, CommError};
use dem_contact::{ContactLaw, Vec3};
use record::{ClumpRecord, PairsTaken, RecordSource, SphereRecord};
use serde::{de::DeserializeOwned, Serialize};
use slabs::Slabs;
use std::collections::HashMap;
use thiserror::Error;

pub use built::Cut;
pub use saved::{whole_of_saved, without_bodies, SavedPart, SavedPartsError};

/// Why a decomposed run cannot go on.
#[derive(Debug, Error)]
pub enum DomainError {
    /// The transport failed (a rank stopped).
    #[error(transparent)]
    Comm(#[from] CommError),
    /// More ranks than slabs at least one ghost layer thick fit in the domain.
    #[error(
        "{ranks} ranks: the spheres span {extent_m:.4e} m along their longest side, which holds at most \
         {most} slabs as thick as the ghost layer ({ghost_layer_m:.4e} m); run on {most} ranks or fewer"
    )]
    TooManyRanks {
        /// Ranks asked for.
        ranks: usize,
        /// Length of the longest side of the spheres' box, m.
        extent_m: f64,
        /// Thickness of the ghost layer, m.
        ghost_layer_m: f64,
        /// The most ranks that fit.
        most: usize,
    },
    /// A contact (a bond) reaches beyond the ghost layer.
    #[error(
        "sphere {id}: a contact reaches beyond the ghost layer ({ghost_layer_m:.4e} m) at step {step}; \
         run on fewer ranks"
    )]
    BeyondGhostLayer {
        /// The sphere's id.
        id: u64,
        /// Thickness of the ghost layer, m.
        ghost_layer_m: f64,
        /// Step of the rebuild.
        step: u64,
    },
    /// A piece of a checkpoint is not this rank's ([`DomainWorld::from_saved`]).
    #[error("{0}")]
    Saved(#[from] SavedPartsError),
    /// Rank 0 refused the world it was to share out (its own error says why).
    #[error("rank 0 refused to share out the world: {0}")]
    RefusedByRoot(String),
    /// A rank could not write its piece of a VTK frame.
    #[error("rank {rank}: {message}")]
    Output {
        /// The rank.
        rank: usize,
        /// The output error.
        message: String,
    },
    /// A message could not be read (a transport fault).
    #[error("rank {rank}: a message from another rank could not be read: {message}")]
    Message {
        /// The rank that read it.
        rank: usize,
        /// What failed.
        message: String,
    },
}

/// A world stepped on several ranks: this rank's part of it.
pub struct DomainWorld<L: ContactLaw, C: Comm> {
    part: World<L>,
    links: Links<C>,
}

/// What joins this rank's part to the others.
struct Links<C> {
    comm: C,
    slabs: Slabs,
    /// Ghost layer, m: every sphere within it of this rank's spheres is here.
    ghost_layer_m: f64,
    /// The whole world's skin setting (the parts set the skin it gives).
    skin_setting_m: f64,
    /// Index in the whole world of each sphere of the part.
    global: Vec<u64>,
    /// True for the spheres this rank owns.
    owned: Vec<bool>,
    /// Index in the whole world of each clump of the part (all owned here).
    clump_global: Vec<u32>,
    /// Per rank, the owned spheres it holds copies of (indices in the part).
    copies_sent: Vec<Vec<u32>>,
    /// Per rank, the copies of its spheres held here, in its order.
    copies_held: Vec<Vec<u32>>,
    /// Index in the whole world of each sphere of the part, by id.
    global_of_id: HashMap<u64, u64>,
    /// Breaks found here and reported by this rank, with their order in the whole world.
    breaks: Vec<(BreakKey, BreakEvent)>,
}

/// The spheres and clumps a rank owns, or sends to a rank that is to own them.
#[derive(Serialize, serde::Deserialize)]
#[serde(bound = "S: Serialize + DeserializeOwned")]
struct Owned<S> {
    spheres: Vec<SphereRecord<S>>,
    clumps: Vec<ClumpRecord>,
}

impl<S> Default for Owned<S> {
    fn default() -> Self {
        Owned { spheres: Vec::new(), clumps: Vec::new() }
    }
}

impl<S> Owned<S> {
    /// All of `parts` (each sorted by index in the whole world), so sorted.
    fn merged(parts: Vec<Owned<S>>) -> Owned<S> {
        let (spheres, clumps): (Vec<_>, Vec<_>) = parts.into_iter().map(|p| (p.spheres, p.clumps)).unzip();
        let mut clumps: Vec<ClumpRecord> = clumps.into_iter().flatten().collect();
        clumps.sort_by_key(|r| r.global);
        Owned { spheres: record::merge_sorted(spheres, |r| r.global), clumps }
    }

    /// These spheres and clumps by the rank that is to own them: a clump
    /// and its members that of the clump's centre, any other sphere that of
    /// its own centre.
    fn by_owner(self, slabs: &Slabs, ranks: usize) -> Vec<Owned<S>> {
        let clump_rank: HashMap<u32, usize> =
            self.clumps.iter().map(|c| (c.global, slabs.owner(&c.clump.position))).collect();
        let mut out: Vec<Owned<S>> = (0..ranks).map(|_| Owned::default()).collect();
        for r in self.spheres {
            let rank = match r.clump {
                NO_CLUMP => slabs.owner(&r.position),
                c => clump_rank[&c],
            };
            out[rank].spheres.push(r);
        }
        for c in self.clumps {
            out[clump_rank[&c.global]].clumps.push(c);
        }
        out
    }
}

/// Where a break comes in the whole world's list: by step, spheres before
/// walls, then by pair.
type BreakKey = (u64, u8, u64, u64);

fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    postcard::to_stdvec(value).expect("engine data serialises")
}

/// A value that rank `rank` received, decoded.
fn decode<T: DeserializeOwned>(rank: usize, bytes: &[u8]) -> Result<T, DomainError> {
    postcard::from_bytes(bytes).map_err(|e| DomainError::Message { rank, message: e.to_string() })
}

impl<C: Comm> Links<C> {
    fn decode<T: DeserializeOwned>(&self, bytes: &[u8]) -> Result<T, DomainError> {
        decode(self.comm.rank(), bytes)
    }

    /// For each of `walls` walls, the sum from `zero` of every rank's
    /// `terms` (index in the whole world of a sphere this rank owns, wall,
    /// value), in the whole world's order of the sphere–wall pairs (by
    /// sphere, then wall): the order in which one world sums them.
    fn summed_per_wall<T>(&self, walls: usize, zero: T, terms: Vec<(u64, u32, T)>) -> Result<Vec<T>, DomainError>
    where
        T: Copy + std::ops::AddAssign + Serialize + DeserializeOwned,
    {
        let mut all = self.gather(&terms)?.concat();
        all.sort_by_key(|&(g, w, _)| (g, w));
        let mut sums = vec![zero; walls];
        for (_, w, value) in all {
            sums[w as usize] += value;
        }
        Ok(sums)
    }

    /// Every rank's `mine` merged into one from the default, by `merge`
    /// (exact sums, whose merge does not depend on the order).
    fn merged<T>(&self, mine: &T, merge: fn(&mut T, &T)) -> Result<T, DomainError>
    where
        T: Default + Serialize + DeserializeOwned,
    {
        let mut all = T::default();
        for part in self.gather(mine)? {
            merge(&mut all, &part);
        }
        Ok(all)
    }

    /// Every rank's value, by rank.
    fn gather<T: Serialize + DeserializeOwned>(&self, value: &T) -> Result<Vec<T>, DomainError> {
        self.comm.all_gather(encode(value))?.iter().map(|b| self.decode(b)).collect()
    }

    /// Sends `outgoing[r]` to rank `r`; what each rank sent here, by rank.
    /// What this rank sends itself stays in memory (at a rebuild, most
    /// spheres stay where they are).
    fn exchange<T: Serialize + DeserializeOwned + Default>(&self, mut outgoing: Vec<T>) -> Result<Vec<T>, DomainError> {
        let here = self.comm.rank();
        let kept = std::mem::take(&mut outgoing[here]);
        let bytes = self.comm.exchange(outgoing.iter().map(encode).collect())?;
        drop(outgoing);
        let mut received = bytes.iter().map(|b| self.decode(b)).collect::<Result<Vec<T>, _>>()?;
        received[here] = kept;
        Ok(received)
    }

    /// Records of the owned spheres of `part`, with the pairs `taken`, and of its clumps.
    fn owned<L: ContactLaw>(&self, part: &World<L>, taken: PairsTaken) -> Owned<L::State> {
        records_of(part, &self.global, &self.clump_global, |i| self.owned[i], taken)
    }

    /// Cuts the slabs anew when one rank owns more than 10 % above the mean.
    fn rebalance<L: ContactLaw>(&mut self, part: &World<L>) -> Result<(), DomainError> {
        let ranks = self.comm.size();
        let alive_owned = |i: &usize| self.owned[*i] && part.spheres.alive[*i];
        let count = (0..part.spheres.len()).filter(alive_owned).count() as u64;
        let counts = self.gather(&count)?;
        let total: u64 = counts.iter().sum();
        let most = counts.iter().copied().max().unwrap_or(0);
        if ranks < 2 || (most as f64) * (ranks as f64) <= 1.1 * total as f64 {
            return Ok(());
        }
        let axis = self.slabs.axis;
        let coordinates: Vec<f64> =
            (0..part.spheres.len()).filter(alive_owned).map(|i| part.spheres.position[i][axis]).collect();
        let all = self.gather(&coordinates)?.concat();
        self.slabs = Slabs::balanced(axis, all, ranks);
        Ok(())
    }
}

impl<L: ContactLaw, C: Comm> StepLinks<L> for Links<C> {
    type Error = DomainError;

    fn rebuild_due(&mut self, here: bool) -> Result<bool, DomainError> {
        Ok(self.gather(&here)?.into_iter().any(|due| due))
    }

    fn rebuild(&mut self, part: &mut World<L>) -> Result<(), DomainError> {
        self.rebalance(part)?;
        self.migrate(part)
    }

    fn walls_summed(&mut self, part: &mut World<L>) -> Result<(), DomainError> {
        if part.walls.is_empty() {
            return Ok(());
        }
        // The force on a wall is minus that on its spheres.
        let mut mine: Vec<(u64, u32, Vec3)> = Vec::new();
        for (pair, r) in part.wall_pairs.pairs.iter().zip(&part.wall_pairs.results) {
            let i = pair[0] as usize;
            if r.alive && self.owned[i] {
                mine.push((self.global[i], pair[1], -r.force_on_1));
            }
        }
        let forces = self.summed_per_wall(part.walls.len(), Vec3::zeros(), mine)?;
        for (w, force) in part.walls.iter_mut().zip(forces) {
            w.force = force;
        }
        Ok(())
    }

    fn servo_stiffness(&mut self, part: &World<L>) -> Result<Vec<f64>, DomainError> {
        let mine: Vec<(u64, u32, f64)> = part
            .servo_stiffness_terms()
            .filter(|&(i, _, _)| self.owned[i])
            .map(|(i, w, k)| (self.global[i], w as u32, k))
            .collect();
        self.summed_per_wall(part.walls.len(), 0.0, mine)
    }

    fn bodies_moved(&mut self, part: &mut World<L>) -> Result<(), DomainError> {
        let s = &part.spheres;
        let outgoing: Vec<Vec<u8>> = self
            .copies_sent
            .iter()
            .map(|list| {
                let mut bytes = Vec::with_capacity(list.len() * MOTION_BYTES);
                for &i in list {
                    let i = i as usize;
                    for v in [&s.position[i], &s.velocity[i], &s.angular_velocity[i]] {
                        for x in v.iter() {
                            bytes.extend_from_slice(&x.to_le_bytes());
                        }
                    }
                    bytes.push(s.alive[i] as u8);
                }
                bytes
            })
            .collect();
        let incoming = self.comm.exchange(outgoing)?;
        let s = &mut part.spheres;
        for (from, bytes) in incoming.iter().enumerate() {
            let held = &self.copies_held[from];
            if bytes.len() != held.len() * MOTION_BYTES {
                return Err(DomainError::Message {
                    rank: self.comm.rank(),
                    message: format!("{} bytes of motion from rank {from} for {} copies", bytes.len(), held.len()),
                });
            }
            for (chunk, &i) in bytes.chunks_exact(MOTION_BYTES).zip(held) {
                let i = i as usize;
                let value = |k: usize| f64::from_le_bytes(chunk[8 * k..8 * k + 8].try_into().expect("8 bytes"));
                s.position[i] = Vec3::new(value(0), value(1), value(2));
                s.velocity[i] = Vec3::new(value(3), value(4), value(5));
                s.angular_velocity[i] = Vec3::new(value(6), value(7), value(8));
                s.alive[i] = chunk[72] != 0;
            }
        }
        Ok(())
    }
}

/// Bytes of one sphere's motion in a message: position, velocity, angular
/// velocity (nine f64) and whether it is alive.
const MOTION_BYTES: usize = 9 * 8 + 1;

/// The part of the whole world that is not per sphere nor per pair.
fn frame_of<L: ContactLaw + Clone>(world: &World<L>) -> World<L> {
    let mut frame = World::new(world.law.clone(), world.settings.clone());
    frame.materials.clone_from(&world.materials);
    frame.spheres.columns = world.spheres.columns.without_rows();
    frame.walls.clone_from(&world.walls);
    frame.time_s = world.time_s;
    frame.step_count = world.step_count;
    frame.use_avx2 = world.use_avx2;
    frame.timings = world.timings;
    frame
}

/// The whole world of `frame` (the whole world's settings, walls and clock,
/// without spheres) and the records of every rank's owned spheres and clumps.
fn assemble<L: ContactLaw>(mut whole: World<L>, all: Owned<L::State>) -> World<L> {
    let globals: Vec<u64> = all.spheres.iter().map(|r| r.global).collect();
    let clump_global;
    (whole.clumps, clump_global) = record::clumps_of(all.clumps, &globals);
    let local_clump = |g: u32| clump_global.binary_search(&g).ok().map(|k| k as u32);
    whole.spheres = record::spheres_of(&all.spheres, &whole.spheres.columns, local_clump);
    (whole.sphere_pairs, whole.wall_pairs) = record::pair_lists_of(all.spheres);
    whole
}

/// How a world is shared out: the slabs, the ghost layer and the skin.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
struct Layout {
    slabs: Slabs,
    ghost_layer_m: f64,
    /// The skin the parts use, m (the whole world's [`World::skin_m`]).
    skin_m: f64,
    /// The whole world's skin setting, m (0: derived), given back to it when put together.
    skin_setting_m: f64,
}

impl Layout {
    /// The layout of `whole` on `ranks` ranks; refused with too many ranks.
    fn of<L: ContactLaw>(whole: &World<L>, ranks: usize) -> Result<Layout, DomainError> {
        let s = &whole.spheres;
        let alive_centres = || (0..s.len()).filter(|&i| s.alive[i]).map(|i| &s.position[i]);
        let sizes = (whole.max_radius_m(), whole.skin_m(), whole.settings.skin_m);
        Layout::around(alive_centres, ranks, sizes)
    }

    /// The layout on `ranks` ranks of spheres centred at `centres`, the
    /// largest of radius `sizes.0`, with the skin `sizes.1` (m) and the
    /// whole world's skin setting `sizes.2`; refused with too many ranks.
    fn around<'a, I: Iterator<Item = &'a Vec3>>(
        centres: impl Fn() -> I,
        ranks: usize,
        (largest_radius_m, skin_m, skin_setting_m): (f64, f64, f64),
    ) -> Result<Layout, DomainError> {
        let ghost_layer_m = 2.5 * largest_radius_m + skin_m;
        let (axis, extent_m) = slabs::longest_side(centres());
        let most = ((extent_m / ghost_layer_m).floor() as usize).max(1);
        if ranks > most {
            return Err(DomainError::TooManyRanks { ranks, extent_m, ghost_layer_m, most });
        }
        let slabs = Slabs::balanced(axis, centres().map(|x| x[axis]).collect(), ranks);
        Ok(Layout { slabs, ghost_layer_m, skin_m, skin_setting_m })
    }

    /// Links of this layout before any sphere is placed.
    fn links<C: Comm>(self, comm: C) -> Links<C> {
        Links {
            comm,
            slabs: self.slabs,
            ghost_layer_m: self.ghost_layer_m,
            skin_setting_m: self.skin_setting_m,
            global: Vec::new(),
            owned: Vec::new(),
            clump_global: Vec::new(),
            copies_sent: Vec::new(),
            copies_held: Vec::new(),
            global_of_id: HashMap::new(),
            breaks: Vec::new(),
        }
    }
}

/// Records of every sphere of `whole`, with the pairs that have a state,
/// and of every clump (indices in `whole` are those of the whole world).
fn all_owned<L: ContactLaw>(whole: &World<L>) -> Owned<L::State> {
    let global: Vec<u64> = (0..whole.spheres.len() as u64).collect();
    let clump_global: Vec<u32> = (0..whole.clumps.len() as u32).collect();
    records_of(whole, &global, &clump_global, |_| true, PairsTaken::WithState)
}

/// Whether each wall of `world` is in place.
fn walls_active<L: ContactLaw>(world: &World<L>) -> Vec<bool> {
    world.walls.iter().map(|w| w.active).collect()
}

/// Records of the spheres of `world` that `mine` picks, with the pairs
/// `taken`, and of all its clumps (those of a part are all its own);
/// `global` and `clump_global` give each sphere's and clump's index in the
/// whole world.
fn records_of<L: ContactLaw>(
    world: &World<L>,
    global: &[u64],
    clump_global: &[u32],
    mine: impl Fn(usize) -> bool,
    taken: PairsTaken,
) -> Owned<L::State> {
    let (spheres, walls_active) = (&world.spheres, walls_active(world));
    let source =
        RecordSource::new(spheres, &world.sphere_pairs, &world.wall_pairs, &walls_active, global, clump_global);
    let spheres = (0..world.spheres.len()).filter(|&i| mine(i)).map(|i| source.record(i, taken)).collect();
    let clumps = (world.clumps.iter().zip(clump_global))
        .map(|(c, &g)| record::clump_record(g, c, |m| global[m as usize]))
        .collect();
    Owned { spheres, clumps }
}

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// This rank's part of `whole`, which every rank passes the same (each
    /// built it from the same input). Refused when the ranks are too many
    /// for the domain's length.
    pub fn scatter(whole: World<L>, comm: C) -> Result<Self, DomainError> {
        let layout = Layout::of(&whole, comm.size())?;
        let mut part = frame_of(&whole);
        part.settings.skin_m = layout.skin_m;
        part.pending_breaks = whole.pending_breaks.clone();
        let mut links = layout.links(comm);
        let here = links.comm.rank();
        let mine = all_owned(&whole).by_owner(&links.slabs, links.comm.size()).swap_remove(here);
        drop(whole);
        links.settle(&mut part, mine)?;
        Ok(DomainWorld { part, links })
    }

    /// This rank's part of the world that rank 0 passes (`Some` there,
    /// `None` elsewhere; borrowed: rank 0 keeps it) and sends out: its
    /// layout, its frame (law, materials, walls, settings, clock) and each
    /// rank's spheres. When rank 0 refuses the world, every rank returns an error.
    pub fn scatter_from_root(whole: Option<&World<L>>, comm: C) -> Result<Self, DomainError>
    where
        L: Serialize + DeserializeOwned,
    {
        let ranks = comm.size();
        let planned = whole.map(|w| Layout::of(w, ranks));
        let announcement: Option<Result<(Layout, World<L>), String>> = match (&planned, whole) {
            (Some(Ok(layout)), Some(w)) => Some(Ok((layout.clone(), frame_of(w)))),
            (Some(Err(e)), _) => Some(Err(e.to_string())),
            _ => None,
        };
        let root_said: Result<(Layout, World<L>), String> = from_root::broadcast(&comm, announcement.as_ref())?;
        drop(announcement);
        let (layout, mut part) = match (planned, root_said) {
            (Some(Err(e)), _) => return Err(e),
            (_, Err(message)) => return Err(DomainError::RefusedByRoot(message)),
            (_, Ok(said)) => said,
        };
        part.settings.skin_m = layout.skin_m;
        let mut links = layout.links(comm);
        let mut outgoing: Vec<Owned<L::State>> = (0..ranks).map(|_| Owned::default()).collect();
        if let Some(whole) = whole {
            part.pending_breaks = whole.pending_breaks.clone();
            outgoing = all_owned(whole).by_owner(&links.slabs, ranks);
        }
        let mine = Owned::merged(links.exchange(outgoing)?);
        links.settle(&mut part, mine)?;
        Ok(DomainWorld { part, links })
    }

    /// Advances the whole world by one time step (collective).
    pub fn step(&mut self) -> Result<(), DomainError> {
        self.part.step_with(&mut self.links)?;
        let links = &mut self.links;
        let step = self.part.step_count - 1;
        for event in self.part.pending_breaks.drain(..) {
            let Some(&first) = links.global_of_id.get(&event.id) else { continue };
            let i = links.global.binary_search(&first).expect("a sphere of the part");
            if !links.owned[i] {
                continue;
            }
            let key = match event.partner {
                BondPartner::Sphere(id) => (step, 0, first, links.global_of_id.get(&id).copied().unwrap_or(u64::MAX)),
                BondPartner::Wall(w) => (step, 1, first, w as u64),
            };
            links.breaks.push((key, event));
        }
        Ok(())
    }

    /// [`DomainWorld::step`] then [`DomainWorld::take_break_events`] (collective).
    pub fn advance(&mut self) -> Result<Vec<BreakEvent>, DomainError> {
        self.step()?;
        self.take_break_events()
    }

    /// Brings `view`, a copy of the whole world, up to this step where it
    /// is cheap: its clock, walls and stage timings, and these `breaks` to be
    /// taken. Its spheres and pairs are as they were ([`DomainWorld::gather_whole`]).
    pub fn update_view(&self, view: &mut World<L>, breaks: Vec<BreakEvent>) {
        view.time_s = self.part.time_s;
        view.step_count = self.part.step_count;
        view.walls.clone_from(&self.part.walls);
        view.timings = self.part.timings;
        view.pending_breaks.extend(breaks);
    }

    /// The whole world's [`Figures`], on every rank: each adds up its own
    /// spheres and clumps and the pairs whose first sphere it owns, and the
    /// exact sums of all ranks are merged (collective; the same bits as the
    /// whole world's own figures).
    pub fn figures(&self) -> Result<Figures, DomainError> {
        let owned = &self.links.owned;
        let mine = self.part.figure_sums(&|i| owned[i]);
        Ok(self.links.merged(&mine, FigureSums::merge)?.figures())
    }

    /// The measures of the sample in the box [`min`, `max`] of the whole
    /// world ([`World::sample_measures`], to the same bits), each rank's
    /// sums added up (collective); `None` when the box has no volume.
    pub fn sample_measures(&self, min: Vec3, max: Vec3) -> Result<Option<SampleMeasures>, DomainError> {
        let Some(volume) = box_volume_m3(min, max) else { return Ok(None) };
        let owned = &self.links.owned;
        let mine = self.part.sample_sums(min, max, &|i| owned[i]);
        Ok(Some(self.links.merged(&mine, SampleSums::merge)?.measures(volume)))
    }

    /// The [`SphereTotals`] of the whole world, each rank's own spheres
    /// added up (collective; the same bits as the whole world's).
    pub fn sphere_totals(&self) -> Result<SphereTotals, DomainError> {
        let owned = &self.links.owned;
        let mine = self.part.sphere_totals(&|i| owned[i]);
        self.links.merged(&mine, SphereTotals::merge)
    }

    /// The [`FinalSphere`] of every sphere of the whole world, in its
    /// order, on rank 0 only (`None` elsewhere): what `final_state.csv`
    /// needs, not the whole world (collective).
    pub fn gather_final_spheres(&self) -> Result<Option<Vec<FinalSphere>>, DomainError> {
        self.gather_owned(|i| self.part.final_sphere(i))
    }

    /// Gives this rank's part `walls`, the whole world's walls after a
    /// change (placed, removed, driven), which every rank must set alike;
    /// the pairs are rebuilt at the next step.
    ///
    /// # Panics
    /// When `walls` is not as many as the part's: the caller's mistake.
    pub fn set_walls(&mut self, walls: Vec<Wall>) {
        assert_eq!(walls.len(), self.part.walls.len(), "the walls of the same world");
        self.part.walls = walls;
        self.part.topology_changed = true;
    }

    /// The bond breaks since the last call, of every rank, in the whole
    /// world's order (collective).
    pub fn take_break_events(&mut self) -> Result<Vec<BreakEvent>, DomainError> {
        let mine = std::mem::take(&mut self.links.breaks);
        let mut all = self.links.gather(&mine)?.concat();
        all.sort_by_key(|(key, _)| *key);
        Ok(all.into_iter().map(|(_, e)| e).collect())
    }

    /// The whole world as it stands, on every rank (collective): the same
    /// spheres in the same order, pairs, states and last results as the
    /// world stepped on its own. Its pairs are rebuilt at its next step, and
    /// its bond breaks are those of [`DomainWorld::take_break_events`].
    pub fn whole(&self) -> Result<World<L>, DomainError> {
        let mine = self.links.owned(&self.part, PairsTaken::All);
        Ok(self.assemble(Owned::merged(self.links.gather(&mine)?)))
    }

    /// [`DomainWorld::whole`] on rank 0 only (`None` elsewhere), which alone
    /// holds it (collective).
    pub fn gather_whole(&self) -> Result<Option<World<L>>, DomainError> {
        let mine = self.links.owned(&self.part, PairsTaken::All);
        let mut outgoing: Vec<Owned<L::State>> = (0..self.links.comm.size()).map(|_| Owned::default()).collect();
        outgoing[0] = mine;
        let received = self.links.exchange(outgoing)?;
        Ok((self.links.comm.rank() == 0).then(|| self.assemble(Owned::merged(received))))
    }

    /// The centres of the whole world's spheres, in its order, on rank 0
    /// only (`None` elsewhere): what [`DomainWorld::gather_whole`] would
    /// give of them, for a fraction of its bytes (collective).
    pub fn gather_positions(&self) -> Result<Option<Vec<Vec3>>, DomainError> {
        self.gather_owned(|i| self.part.spheres.position[i])
    }

    /// `value` of every sphere of the whole world (given the index of a
    /// sphere this rank owns), in the whole world's order, on rank 0 only
    /// (`None` elsewhere; collective).
    fn gather_owned<T: Serialize + DeserializeOwned>(
        &self,
        value: impl Fn(usize) -> T,
    ) -> Result<Option<Vec<T>>, DomainError> {
        let links = &self.links;
        let owned = (0..links.owned.len()).filter(|&i| links.owned[i]);
        let mine: Vec<(u64, T)> = owned.map(|i| (links.global[i], value(i))).collect();
        let mut outgoing: Vec<Vec<(u64, T)>> = (0..links.comm.size()).map(|_| Vec::new()).collect();
        outgoing[0] = mine;
        let received = links.exchange(outgoing)?;
        let merged = record::merge_sorted(received, |(global, _)| *global);
        Ok((links.comm.rank() == 0).then(|| merged.into_iter().map(|(_, v)| v).collect()))
    }

    /// [`DomainWorld::gather_whole`] into rank 0's `view` (a copy of the
    /// whole world kept with [`DomainWorld::update_view`]), which keeps the
    /// bond breaks it holds; the other ranks pass `None` (collective).
    pub fn gather_into(&self, view: Option<&mut World<L>>) -> Result<(), DomainError> {
        if let (Some(view), Some(mut whole)) = (view, self.gather_whole()?) {
            whole.pending_breaks = std::mem::take(&mut view.pending_breaks);
            *view = whole;
        }
        Ok(())
    }

    /// The whole world of these records (every rank's owned spheres and clumps).
    fn assemble(&self, all: Owned<L::State>) -> World<L> {
        let mut frame = frame_of(&self.part);
        frame.settings.skin_m = self.links.skin_setting_m;
        assemble(frame, all)
    }

    /// This rank's part: its spheres and the ghost copies, and the pairs of
    /// at least one of its spheres.
    pub fn part(&self) -> &World<L> {
        &self.part
    }

    /// Goes on counting from `timings` (those of the world this part was
    /// shared out from, which a copy of a world does not keep).
    pub fn continue_timings(&mut self, timings: crate::timing::StageTimings) {
        self.part.timings = timings;
    }

    /// Clears this rank's stage timings ([`World::reset_timings`]).
    pub fn reset_timings(&mut self) {
        self.part.reset_timings();
    }

    /// True when this rank owns sphere `i` of its part (false: a ghost copy).
    pub fn owns(&self, i: usize) -> bool {
        self.links.owned[i]
    }

    /// The index in the whole world of sphere `i` of the part.
    pub fn global_index(&self, i: usize) -> u64 {
        self.links.global[i]
    }

    /// Every rank's `value`, by rank, on every rank (collective).
    pub fn gathered<T: Serialize + DeserializeOwned>(&self, value: &T) -> Result<Vec<T>, DomainError> {
        self.links.gather(value)
    }

    /// Rebuilds the pairs now, as a step does when any rank needs it:
    /// spheres move to the ranks that are to own them, and the ghost
    /// copies are sent anew (collective).
    pub fn rebuild_pairs(&mut self) -> Result<(), DomainError> {
        StepLinks::<L>::rebuild(&mut self.links, &mut self.part)
    }

    /// Sets the radius (m) and mass (kg) of sphere `i` of the part
    /// ([`World::set_sphere_size`]). Every rank that holds a copy of the
    /// sphere must set it alike: copies are sent motion, not sizes.
    pub fn set_sphere_size(&mut self, i: usize, radius_m: f64, mass_kg: f64) {
        self.part.set_sphere_size(i, radius_m, mass_kg);
    }

    /// Sets the time step, s ([`World::set_time_step`]); every rank alike.
    pub fn set_time_step(&mut self, dt_s: f64) {
        self.part.set_time_step(dt_s);
    }

    /// Sets a material's friction coefficient ([`World::set_material_friction`]); every rank alike.
    pub fn set_material_friction(&mut self, material: u32, friction: f64) -> Result<(), crate::CoreError> {
        self.part.set_material_friction(material, friction)
    }

    /// The transport.
    pub fn comm(&self) -> &C {
        &self.links.comm
    }

    /// Spheres this rank owns (deleted ones included).
    pub fn owned_count(&self) -> usize {
        self.links.owned.iter().filter(|&&o| o).count()
    }

    /// Ghost copies held here.
    pub fn ghost_count(&self) -> usize {
        self.links.owned.len() - self.owned_count()
    }

    /// Bytes of motion this rank sends per step (the ghosts' owners' side).
    pub fn motion_bytes_sent_per_step(&self) -> usize {
        self.links.copies_sent.iter().map(|l| l.len() * MOTION_BYTES).sum()
    }
}
