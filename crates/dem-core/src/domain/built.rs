//! A part built on its own rank, when no rank holds the whole world: the
//! domain is cut from every sphere's centre ([`Cut`]: rank 0 cuts it from a
//! packing's loose cloud, which only it makes, and sends it and each rank's
//! spheres out, [`super::from_root`]), each rank builds only the spheres it
//! is to own, and the ghost copies then come from their owners.

use super::record::PairsTaken;
use super::{frame_of, records_of, DomainError, DomainWorld, Layout};
use crate::domain::comm::Comm;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};

/// How a world that no rank holds is cut over the ranks: the slabs and the
/// ghost layer, made from every sphere's centre.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Cut {
    layout: Layout,
}

impl Cut {
    /// The cut over `ranks` ranks of the spheres centred at `centres`
    /// (every sphere of the whole world, m), with ghost layers for spheres
    /// up to `largest_radius_m` (the largest they will grow to) and the skin
    /// `skin_m` (> 0, m). Refused with more ranks than the domain holds.
    pub fn new(centres: &[Vec3], ranks: usize, largest_radius_m: f64, skin_m: f64) -> Result<Cut, DomainError> {
        let layout = Layout::around(|| centres.iter(), ranks, (largest_radius_m, skin_m, skin_m))?;
        Ok(Cut { layout })
    }

    /// The cut over `ranks` ranks of a world whose spheres have centres
    /// `centres` (m) and radii `radii` (m), stepped with the skin setting
    /// `skin_setting_m` (m; 0: derived from the smallest radius, as the
    /// world derives it). Refused with more ranks than the domain holds.
    pub fn of_spheres(centres: &[Vec3], radii: &[f64], ranks: usize, skin_setting_m: f64) -> Result<Cut, DomainError> {
        let largest = radii.iter().copied().fold(0.0, f64::max);
        let smallest = radii.iter().copied().fold(f64::INFINITY, f64::min);
        let skin_m = crate::step::skin_of(skin_setting_m, smallest);
        let layout = Layout::around(|| centres.iter(), ranks, (largest, skin_m, skin_setting_m))?;
        Ok(Cut { layout })
    }

    /// The rank that is to own the sphere centred at `x`.
    pub fn owner(&self, x: &Vec3) -> usize {
        self.layout.slabs.owner(x)
    }
}

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// This rank's part of a world that no rank holds whole (collective).
    /// `own` is the world's frame (law, materials, walls, settings, clock)
    /// with the single spheres this rank owns by `cut`, in the whole
    /// world's order, and `global` the index of each in the whole world
    /// (which becomes its id). The ghost copies come from their owners.
    ///
    /// # Panics
    /// When `own` has clumps, or `global` is not ascending with one index
    /// per sphere: the caller's mistake, not the input's.
    pub fn from_own(mut own: World<L>, global: Vec<u64>, cut: Cut, comm: C) -> Result<Self, DomainError> {
        assert!(own.clumps.is_empty(), "a part built on its rank takes single spheres only");
        assert!(
            global.len() == own.spheres.len() && global.windows(2).all(|w| w[0] < w[1]),
            "one ascending index in the whole world per sphere"
        );
        own.spheres.id.clone_from(&global);
        let mine = records_of(&own, &global, &[], |_| true, PairsTaken::WithState);
        let mut part = frame_of(&own);
        drop(own);
        part.settings.skin_m = cut.layout.skin_m;
        let mut links = cut.layout.links(comm);
        links.settle(&mut part, mine)?;
        Ok(DomainWorld { part, links })
    }
}

impl<L: ContactLaw + Clone, C: Comm> DomainWorld<L, C> {
    /// Bonds every pair of spheres in contact, as [`World::cement`] with a
    /// detection factor of 1 does on the whole world: each rank bonds the
    /// pairs of its part alike, those it shares with another rank too, and
    /// the bonds are counted once, by the owner of the pair's first sphere
    /// (collective). `stress_free` as for [`World::cement`].
    pub fn cement(&mut self, stress_free: bool) -> Result<usize, DomainError> {
        self.rebuild_pairs()?;
        let owned = &self.links.owned;
        let mine = self.part.bond_pairs_within(1.0, stress_free, &|i| owned[i]);
        Ok(self.gathered(&mine)?.into_iter().sum())
    }

    /// Sets the shear force (N, on the first sphere) of the pair of the
    /// spheres with whole-world indices `pair` (ascending), if this part
    /// holds it ([`World::set_sphere_pair_shear_force`]). Every rank that
    /// holds the pair must set it alike. True when it was set here and
    /// this rank owns the first sphere (so that each is counted once).
    pub fn set_pair_shear_force(&mut self, pair: [u64; 2], force_n: Vec3) -> bool {
        let local = |g: u64| self.links.global.binary_search(&g).ok().map(|i| i as u32);
        let (Some(i), Some(j)) = (local(pair[0]), local(pair[1])) else { return false };
        let Some(k) = self.part.sphere_pairs().find([i, j]) else { return false };
        self.part.set_sphere_pair_shear_force(k, force_n) && self.links.owned[i as usize]
    }
}
