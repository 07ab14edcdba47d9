//! VTK frames of a world split over several ranks: each rank writes the
//! piece of the particles and contacts it owns (into a folder that every
//! rank reaches), and the box of its spheres goes to all for the walls.

use super::{DomainError, DomainWorld};
use crate::domain::comm::Comm;
use crate::record::frames::{self, Shown};
use crate::record::SphereBounds;
use dem_contact::ContactLaw;
use std::path::Path;

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// Every rank writes its pieces of frame `frame` into `dir/vtk/`
    /// ([`frames::write_piece`]): the particles it owns, and the contacts
    /// whose first sphere it owns when `with_contacts`. Gives every rank the
    /// box of all ranks' spheres, or the first rank's error (a collective
    /// call of every rank).
    pub fn write_frame_pieces(&self, dir: &Path, frame: u64, with_contacts: bool) -> Result<SphereBounds, DomainError> {
        let links = &self.links;
        let shown = Shown::Piece { owned: &links.owned, clump_global: &links.clump_global };
        let rank = links.comm.rank();
        let written =
            frames::write_piece(dir, frame, rank, &self.part, shown, with_contacts).map_err(|e| e.to_string());
        let all: Vec<(Result<(), String>, SphereBounds)> =
            links.gather(&(written, SphereBounds::of(&self.part, shown)))?;
        let mut bounds = None;
        for (rank, (written, of_rank)) in all.into_iter().enumerate() {
            if let Err(message) = written {
                return Err(DomainError::Output { rank, message });
            }
            bounds = Some(bounds.map_or(of_rank, |b: SphereBounds| b.merged(of_rank)));
        }
        Ok(bounds.expect("one rank at least"))
    }
}
