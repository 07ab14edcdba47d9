//! The world a packing's grains grow in ([`crate::densify`]): one
//! [`World`], or this rank's part of one stepped on several ranks
//! ([`DomainWorld`], MPI). The densification changes it only as every rank
//! can alike (each sphere's size from its index in the whole world, the
//! friction, the time step) and reads it only through sums over each
//! sphere and each contact once (a rank's own spheres, and the pairs whose
//! first sphere it owns), combined exactly over the ranks: exact sums,
//! counts and extremes. So a packing grown on P ranks has the bits of the
//! one grown alone.

use crate::error::Result;
use crate::packing::Packing;
use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::domain::comm::Comm;
use dem_core::domain::{Cut, DomainWorld};
use dem_core::measures::Figures;
use dem_core::spheres::Motion;
use dem_core::World;
use serde::{de::DeserializeOwned, Serialize};

/// The law the grains grow under.
pub type GrowthLaw = CohesiveFrictional;

/// What the densification needs of the world its grains grow in.
pub trait GrowthWorld {
    /// The world, or this rank's part of it (its spheres and ghost copies,
    /// in the whole world's order).
    fn part(&self) -> &World<GrowthLaw>;
    /// True for the spheres of the part that this rank adds up (its own;
    /// every sphere of one world).
    fn owns(&self, i: usize) -> bool;
    /// The index in the whole world of sphere `i` of the part.
    fn global_index(&self, i: usize) -> usize;
    /// Every rank's `mine` combined by `merge`, whose result must not
    /// depend on the order of the ranks (exact sums, counts, extremes);
    /// collective.
    fn combined<T: Serialize + DeserializeOwned>(&self, mine: T, merge: fn(&mut T, T)) -> Result<T>;
    /// One step (collective).
    fn step(&mut self) -> Result<()>;
    /// Rebuilds the pairs now (collective).
    fn rebuild_pairs(&mut self) -> Result<()>;
    /// Sets sphere `i`'s radius (m) and mass (kg).
    fn set_sphere_size(&mut self, i: usize, radius_m: f64, mass_kg: f64);
    /// Sets the time step, s.
    fn set_time_step(&mut self, dt_s: f64);
    /// Sets a material's friction coefficient.
    fn set_material_friction(&mut self, material: u32, friction: f64) -> Result<()>;
    /// The whole world's figures (collective).
    fn figures(&self) -> Result<Figures>;
}

impl GrowthWorld for World<GrowthLaw> {
    fn part(&self) -> &World<GrowthLaw> {
        self
    }

    fn owns(&self, _: usize) -> bool {
        true
    }

    fn global_index(&self, i: usize) -> usize {
        i
    }

    fn combined<T: Serialize + DeserializeOwned>(&self, mine: T, _: fn(&mut T, T)) -> Result<T> {
        Ok(mine)
    }

    fn step(&mut self) -> Result<()> {
        World::step(self);
        Ok(())
    }

    fn rebuild_pairs(&mut self) -> Result<()> {
        World::rebuild_pairs(self);
        Ok(())
    }

    fn set_sphere_size(&mut self, i: usize, radius_m: f64, mass_kg: f64) {
        World::set_sphere_size(self, i, radius_m, mass_kg);
    }

    fn set_time_step(&mut self, dt_s: f64) {
        World::set_time_step(self, dt_s);
    }

    fn set_material_friction(&mut self, material: u32, friction: f64) -> Result<()> {
        Ok(World::set_material_friction(self, material, friction)?)
    }

    fn figures(&self) -> Result<Figures> {
        Ok(World::figures(self))
    }
}

impl<C: Comm> GrowthWorld for DomainWorld<GrowthLaw, C> {
    fn part(&self) -> &World<GrowthLaw> {
        DomainWorld::part(self)
    }

    fn owns(&self, i: usize) -> bool {
        DomainWorld::owns(self, i)
    }

    fn global_index(&self, i: usize) -> usize {
        DomainWorld::global_index(self, i) as usize
    }

    fn combined<T: Serialize + DeserializeOwned>(&self, mine: T, merge: fn(&mut T, T)) -> Result<T> {
        let mut all = self.gathered(&mine)?.into_iter();
        let mut sum = all.next().expect("a rank at least");
        for other in all {
            merge(&mut sum, other);
        }
        Ok(sum)
    }

    fn step(&mut self) -> Result<()> {
        Ok(DomainWorld::step(self)?)
    }

    fn rebuild_pairs(&mut self) -> Result<()> {
        Ok(DomainWorld::rebuild_pairs(self)?)
    }

    fn set_sphere_size(&mut self, i: usize, radius_m: f64, mass_kg: f64) {
        DomainWorld::set_sphere_size(self, i, radius_m, mass_kg);
    }

    fn set_time_step(&mut self, dt_s: f64) {
        DomainWorld::set_time_step(self, dt_s);
    }

    fn set_material_friction(&mut self, material: u32, friction: f64) -> Result<()> {
        Ok(DomainWorld::set_material_friction(self, material, friction)?)
    }

    fn figures(&self) -> Result<Figures> {
        Ok(DomainWorld::figures(self)?)
    }
}

/// The world the grains grow in, before its spheres are placed.
pub(crate) struct Start<'a> {
    /// Law, material, walls and settings (the skin set).
    pub frame: World<GrowthLaw>,
    /// The loose cloud (single spheres).
    pub cloud: &'a Packing,
    /// The spheres' material.
    pub material: u32,
    /// The largest radius the spheres grow to, m.
    pub largest_radius_m: f64,
}

/// Places every sphere of the cloud in `start`'s frame, in the cloud's
/// order, those that `mine` picks (by index in the cloud).
fn place(start: &mut Start, mine: impl Fn(usize) -> bool) -> Result<Vec<u64>> {
    let mut placed = Vec::new();
    for (k, (x, r)) in start.cloud.positions.iter().zip(&start.cloud.radii).enumerate() {
        if mine(k) {
            start.frame.add_sphere(*x, *r, start.material, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
            placed.push(k as u64);
        }
    }
    Ok(placed)
}

/// One world of every sphere of the cloud.
pub(crate) fn alone(mut start: Start) -> Result<World<GrowthLaw>> {
    place(&mut start, |_| true)?;
    Ok(start.frame)
}

/// This rank's part of the world of the cloud (which every rank passes
/// alike): the rank builds only the spheres it owns (collective).
pub(crate) fn on_ranks<C: Comm>(mut start: Start, comm: C) -> Result<DomainWorld<GrowthLaw, C>> {
    let skin_m = start.frame.settings().skin_m;
    let cut = Cut::new(&start.cloud.positions, comm.size(), start.largest_radius_m, skin_m)?;
    let (here, centres) = (comm.rank(), &start.cloud.positions);
    let global = place(&mut start, |k| cut.owner(&centres[k]) == here)?;
    Ok(DomainWorld::from_own(start.frame, global, cut, comm)?)
}

/// The largest of every rank's `value`.
pub(crate) fn largest<W: GrowthWorld>(world: &W, value: f64) -> Result<f64> {
    world.combined(value, |a, b| *a = a.max(b))
}

/// The smallest of every rank's `value`.
pub(crate) fn smallest<W: GrowthWorld>(world: &W, value: f64) -> Result<f64> {
    world.combined(value, |a, b| *a = a.min(b))
}

/// Every rank's `mine` in one list, sorted by `key` (collective).
pub(crate) fn all_of<W: GrowthWorld, T: Serialize + DeserializeOwned, K: Ord>(
    world: &W,
    mine: Vec<T>,
    key: impl Fn(&T) -> K,
) -> Result<Vec<T>> {
    let mut all = world.combined(mine, |a, b| a.extend(b))?;
    all.sort_by_key(key);
    Ok(all)
}

/// The packing of the whole world, on every rank (collective).
pub(crate) fn packing<W: GrowthWorld>(world: &W) -> Result<Packing> {
    let s = world.part().spheres();
    let mine: Vec<(usize, Vec3, f64)> = (0..s.len())
        .filter(|&i| world.owns(i))
        .map(|i| (world.global_index(i), s.position()[i], s.radius()[i]))
        .collect();
    let all = all_of(world, mine, |&(g, _, _)| g)?;
    let n = all.len();
    let (positions, radii) = all.into_iter().map(|(_, x, r)| (x, r)).unzip();
    Ok(Packing { positions, radii, clump: vec![-1; n] })
}
