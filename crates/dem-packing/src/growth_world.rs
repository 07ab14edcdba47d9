//! The world a packing's grains grow in ([`crate::densify`]): one
//! [`World`], or this rank's part of one stepped on several ranks
//! ([`DomainWorld`], MPI). The densification changes it only as every rank
//! can alike (each sphere's size from its final radius, which travels with
//! it and its copies; the friction; the time step) and reads it only
//! through sums over each
//! sphere and each contact once (a rank's own spheres, and the pairs whose
//! first sphere it owns), combined exactly over the ranks: exact sums,
//! counts and extremes. So a packing grown on P ranks has the bits of the
//! one grown alone.

use crate::error::{PackError, Result};
use crate::packing::Packing;
use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::domain::comm::Comm;
use dem_core::domain::{from_root, Cut, DomainWorld};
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
    /// Every rank's `mine`, by rank, on rank 0 (`None` elsewhere; one
    /// world is rank 0); collective.
    fn gathered_on_first<T: Serialize + DeserializeOwned>(&self, mine: T) -> Result<Option<Vec<T>>>;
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

    fn gathered_on_first<T: Serialize + DeserializeOwned>(&self, mine: T) -> Result<Option<Vec<T>>> {
        Ok(Some(vec![mine]))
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

    fn gathered_on_first<T: Serialize + DeserializeOwned>(&self, mine: T) -> Result<Option<Vec<T>>> {
        Ok(from_root::gather(self.comm(), &mine)?)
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

/// The user column of each sphere's final radius, m: it travels with the
/// sphere and with its ghost copies, so every rank that holds a copy sizes
/// it as its owner does.
pub(crate) const FINAL_RADIUS: &str = "final_radius_m";

/// What every rank must know of the spheres before they are placed: made
/// by the rank that holds them (rank 0, or one world) and sent to the others.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub(crate) struct Plan {
    /// Spheres of the whole world.
    pub count: usize,
    /// The radius factor the cloud starts at.
    pub start_factor: f64,
    /// The largest and smallest final radii, m.
    pub final_radius_range_m: (f64, f64),
    /// The skin, m.
    pub skin_m: f64,
    /// How the domain is cut over the ranks (none for one world).
    pub cut: Option<Cut>,
}

/// The spheres to place: the loose cloud and each sphere's final radius, m.
pub(crate) type Spheres<'a> = (&'a Packing, &'a [f64]);

/// The world the grains grow in, before its spheres are placed.
pub(crate) struct Start<'a> {
    /// Law, material, walls and settings (the skin set).
    pub frame: World<GrowthLaw>,
    /// The spheres' material.
    pub material: u32,
    /// The spheres, where they are held (rank 0, or one world).
    pub spheres: Option<Spheres<'a>>,
    /// What every rank knows of them.
    pub plan: &'a Plan,
}

/// How the world the grains grow in is made: alone, or on ranks.
pub(crate) trait Placing {
    /// The world made.
    type World: GrowthWorld;
    /// The plan made where the spheres are held (`mine`: `Some` there, a
    /// refusal of the task being an error), on every rank; collective.
    fn agree(&self, mine: Option<Result<Plan>>, spheres: Option<Spheres>) -> Result<Plan>;
    /// The world of `start`'s spheres; collective.
    fn place(&self, start: Start) -> Result<Self::World>;
}

/// One world of every sphere.
pub(crate) struct Alone;

/// Adds `spheres` (centre, radius and final radius, m) to `frame`, the
/// final radius in the column [`FINAL_RADIUS`].
fn add_spheres(
    frame: &mut World<GrowthLaw>,
    material: u32,
    spheres: impl Iterator<Item = (Vec3, f64, f64)>,
) -> Result<()> {
    let column = frame.add_user_column(FINAL_RADIUS)?;
    for (x, r, final_r) in spheres {
        let i = frame.add_sphere(x, r, material, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
        frame.set_user_value(i, column, final_r)?;
    }
    Ok(())
}

impl Placing for Alone {
    type World = World<GrowthLaw>;

    fn agree(&self, mine: Option<Result<Plan>>, _: Option<Spheres>) -> Result<Plan> {
        mine.expect("one world holds its spheres")
    }

    fn place(&self, mut start: Start) -> Result<World<GrowthLaw>> {
        let (cloud, final_radii) = start.spheres.expect("one world holds its spheres");
        let spheres = cloud.positions.iter().zip(&cloud.radii).zip(final_radii);
        add_spheres(&mut start.frame, start.material, spheres.map(|((x, r), f)| (*x, *r, *f)))?;
        Ok(start.frame)
    }
}

/// The world on the ranks of `comm`: rank 0 holds the spheres, cuts the
/// domain and sends each rank those it is to own; every rank builds its
/// own, and the ghost copies come from their owners.
pub(crate) struct OnRanks<'c, C> {
    pub comm: &'c C,
}

/// A sphere as rank 0 sends it: global index, centre, radius, final radius.
type Placed = (u64, Vec3, f64, f64);

impl<'c, C: Comm> Placing for OnRanks<'c, C> {
    type World = DomainWorld<GrowthLaw, &'c C>;

    fn agree(&self, mine: Option<Result<Plan>>, spheres: Option<Spheres>) -> Result<Plan> {
        let Some(mine) = mine else {
            let said: std::result::Result<Plan, String> = from_root::broadcast(self.comm, None)?;
            return said.map_err(PackError::Ranks);
        };
        let (cloud, _) = spheres.expect("rank 0 holds the spheres");
        let mine = mine.and_then(|mut plan| {
            let (largest, _) = plan.final_radius_range_m;
            plan.cut = Some(Cut::new(&cloud.positions, self.comm.size(), largest, plan.skin_m)?);
            Ok(plan)
        });
        let said = mine.as_ref().map(Plan::clone).map_err(|e| e.to_string());
        let _echo = from_root::broadcast(self.comm, Some(&said))?;
        mine
    }

    fn place(&self, mut start: Start) -> Result<Self::World> {
        let cut = start.plan.cut.clone().expect("the plan of several ranks has its cut");
        let shares = start.spheres.map(|(cloud, final_radii)| {
            let mut shares: Vec<Vec<Placed>> = vec![Vec::new(); self.comm.size()];
            for (k, ((x, r), f)) in cloud.positions.iter().zip(&cloud.radii).zip(final_radii).enumerate() {
                shares[cut.owner(x)].push((k as u64, *x, *r, *f));
            }
            shares
        });
        let mine: Vec<Placed> = from_root::scatter(self.comm, shares)?;
        let global = mine.iter().map(|p| p.0).collect();
        add_spheres(&mut start.frame, start.material, mine.into_iter().map(|(_, x, r, f)| (x, r, f)))?;
        Ok(DomainWorld::from_own(start.frame, global, cut, self.comm)?)
    }
}

/// The largest of every rank's `value`.
pub(crate) fn largest<W: GrowthWorld>(world: &W, value: f64) -> Result<f64> {
    world.combined(value, |a, b| *a = a.max(b))
}

/// The smallest of every rank's `value`.
pub(crate) fn smallest<W: GrowthWorld>(world: &W, value: f64) -> Result<f64> {
    world.combined(value, |a, b| *a = a.min(b))
}

/// Every rank's `mine` in one list, sorted by `key`, on rank 0 (`None`
/// elsewhere); collective.
pub(crate) fn all_on_first<W: GrowthWorld, T: Serialize + DeserializeOwned, K: Ord>(
    world: &W,
    mine: Vec<T>,
    key: impl Fn(&T) -> K,
) -> Result<Option<Vec<T>>> {
    let Some(all) = world.gathered_on_first(mine)? else { return Ok(None) };
    let mut all: Vec<T> = all.into_iter().flatten().collect();
    all.sort_by_key(key);
    Ok(Some(all))
}

/// The packing of the whole world, on rank 0 (`None` elsewhere); collective.
pub(crate) fn packing<W: GrowthWorld>(world: &W) -> Result<Option<Packing>> {
    let s = world.part().spheres();
    let mine: Vec<(usize, Vec3, f64)> = (0..s.len())
        .filter(|&i| world.owns(i))
        .map(|i| (world.global_index(i), s.position()[i], s.radius()[i]))
        .collect();
    let Some(all) = all_on_first(world, mine, |&(g, _, _)| g)? else { return Ok(None) };
    let n = all.len();
    let (positions, radii) = all.into_iter().map(|(_, x, r)| (x, r)).unzip();
    Ok(Some(Packing { positions, radii, clump: vec![-1; n] }))
}
