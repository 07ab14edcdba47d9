//! Checkpoints of a world split over several ranks, one piece per rank:
//! each rank saves the spheres and clumps it owns, with all their pairs
//! ([`DomainWorld::saved_part`]), and no rank gathers the whole world for
//! it. The world's frame (settings, walls, clock) is saved apart, by the
//! caller, as [`without_bodies`] gives it; [`whole_of_saved`] puts the
//! whole world together again from the frame and every piece, to the bits
//! that [`DomainWorld::gather_whole`] gives at the step they were saved.

use super::record::PairsTaken;
use super::{assemble, frame_of, DomainError, DomainWorld, Layout, Owned};
use crate::domain::comm::Comm;
use crate::world::World;
use dem_contact::ContactLaw;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use thiserror::Error;

/// One rank's piece of a checkpoint.
#[derive(Serialize, Deserialize)]
#[serde(bound = "S: Serialize + DeserializeOwned")]
pub struct SavedPart<S> {
    /// The step at which it was saved.
    step: u64,
    /// The rank that saved it, and of how many.
    rank: u32,
    ranks: u32,
    /// How the world was shared out then.
    layout: Layout,
    /// The spheres and clumps the rank owned, with all their pairs.
    owned: Owned<S>,
}

impl<S> SavedPart<S> {
    /// The step at which it was saved.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The rank that saved it.
    pub fn rank(&self) -> usize {
        self.rank as usize
    }

    /// The number of ranks of the run that saved it.
    pub fn ranks(&self) -> usize {
        self.ranks as usize
    }

    /// Refuses the piece unless it was saved by rank `rank` of `ranks` at
    /// step `step`.
    pub fn check(&self, rank: usize, ranks: usize, step: u64) -> Result<(), SavedPartsError> {
        match (self.rank(), self.ranks(), self.step) == (rank, ranks, step) {
            true => Ok(()),
            false => Err(SavedPartsError::Mismatch {
                index: rank,
                rank: self.rank(),
                ranks: self.ranks(),
                step: self.step,
                expected_ranks: ranks,
                expected_step: step,
            }),
        }
    }
}

/// Why saved pieces do not make one world.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum SavedPartsError {
    /// A piece comes from another step, rank or rank count than the frame's.
    #[error("piece {index} was saved by rank {rank} of {ranks} at step {step}; expected rank {index} of {expected_ranks} at step {expected_step}")]
    Mismatch {
        /// Its place in the list.
        index: usize,
        /// What it says of itself.
        rank: usize,
        /// Its rank count.
        ranks: usize,
        /// Its step.
        step: u64,
        /// The rank count of the list.
        expected_ranks: usize,
        /// The frame's step.
        expected_step: u64,
    },
}

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// This rank's piece of a checkpoint at this step: the spheres and
    /// clumps it owns, with all their pairs and last results (no
    /// communication).
    pub fn saved_part(&self) -> SavedPart<L::State> {
        let links = &self.links;
        let layout = Layout {
            slabs: links.slabs.clone(),
            ghost_layer_m: links.ghost_layer_m,
            skin_m: self.part.settings.skin_m,
            skin_setting_m: links.skin_setting_m,
        };
        SavedPart {
            step: self.part.step_count,
            rank: links.comm.rank() as u32,
            ranks: links.comm.size() as u32,
            layout,
            owned: links.owned(&self.part, PairsTaken::All),
        }
    }
}

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// This rank's part taken up again from its piece `saved` of a
    /// checkpoint and the world's `frame` ([`without_bodies`] of it when it
    /// was saved), which every rank passes alike (collective): the run
    /// goes on as from the whole world of [`whole_of_saved`], and no rank
    /// holds that. Refused when the piece is not this rank's, of as many
    /// ranks, at the frame's step.
    pub fn from_saved(frame: World<L>, saved: SavedPart<L::State>, comm: C) -> Result<Self, DomainError> {
        let rank = comm.rank();
        saved.check(rank, comm.size(), frame.step_count)?;
        let mut part = frame_of(&frame);
        part.settings.skin_m = saved.layout.skin_m;
        // The breaks not yet taken are reported once, by rank 0, as when
        // the whole world is shared out.
        if rank == 0 {
            part.pending_breaks = frame.pending_breaks;
        }
        let mut links = saved.layout.links(comm);
        links.settle(&mut part, saved.owned)?;
        Ok(DomainWorld { part, links })
    }
}

/// A copy of `world` without its spheres, clumps and pairs: its law,
/// materials, settings, walls, clock and bond breaks not yet taken (what a
/// checkpoint of a world split over ranks saves beside the pieces).
pub fn without_bodies<L: ContactLaw + Clone>(world: &World<L>) -> World<L> {
    let mut frame = frame_of(world);
    frame.pending_breaks.clone_from(&world.pending_breaks);
    frame
}

/// The whole world of `frame` ([`without_bodies`] of the world when they
/// were saved) and of the pieces of every rank, in rank order; refused
/// when a piece is not of the frame's step or not in its place.
pub fn whole_of_saved<L: ContactLaw>(
    frame: World<L>,
    parts: Vec<SavedPart<L::State>>,
) -> Result<World<L>, SavedPartsError> {
    let ranks = parts.len();
    for (index, part) in parts.iter().enumerate() {
        part.check(index, ranks, frame.step_count)?;
    }
    Ok(assemble(frame, Owned::merged(parts.into_iter().map(|p| p.owned).collect())))
}
