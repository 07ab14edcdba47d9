//! Whole-world measures: kinetic energy, unbalanced-force ratio, mean contact
//! force, coordination numbers. Their sums over bodies and contacts are
//! exact, rounded once ([`ExactSum`]): the same bits in any order, and for
//! a world split into parts ([`Figures`], [`FigureSums`]).

use crate::exact_sum::ExactSum;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use serde::{Deserialize, Serialize};

/// The figures of a whole world that series rows, stop criteria and the
/// cases read after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// [`World::kinetic_energy_j`], J.
    pub kinetic_energy_j: f64,
    /// [`World::mean_contact_force_n`], N.
    pub mean_contact_force_n: f64,
    /// [`World::unbalanced_force_ratio`].
    pub unbalanced_force_ratio: f64,
    /// [`World::contact_counts`]: sphere–sphere and sphere–wall contacts.
    pub contacts: (usize, usize),
    /// [`World::bond_count`].
    pub bonds: usize,
}

/// The sums behind [`Figures`] over some of a world's bodies and contacts
/// (a part's own, on a rank of a decomposed world): those of several parts
/// [`merge`](FigureSums::merge) into those of the whole.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct FigureSums {
    kinetic_energy_j: ExactSum,
    contact_force_n: ExactSum,
    sphere_contacts: u64,
    wall_contacts: u64,
    unbalanced_force_n: ExactSum,
    free_bodies: u64,
    bonds: u64,
}

impl FigureSums {
    /// Adds the sums of `other` (other bodies and contacts).
    pub fn merge(&mut self, other: &FigureSums) {
        self.kinetic_energy_j.merge(&other.kinetic_energy_j);
        self.contact_force_n.merge(&other.contact_force_n);
        self.unbalanced_force_n.merge(&other.unbalanced_force_n);
        self.sphere_contacts += other.sphere_contacts;
        self.wall_contacts += other.wall_contacts;
        self.free_bodies += other.free_bodies;
        self.bonds += other.bonds;
    }

    /// The figures of these sums (of a whole world).
    pub fn figures(&self) -> Figures {
        let mean_contact_force_n = mean(&self.contact_force_n, self.sphere_contacts + self.wall_contacts);
        Figures {
            kinetic_energy_j: self.kinetic_energy_j.value(),
            mean_contact_force_n,
            unbalanced_force_ratio: unbalanced_ratio(&self.unbalanced_force_n, self.free_bodies, mean_contact_force_n),
            contacts: (self.sphere_contacts as usize, self.wall_contacts as usize),
            bonds: self.bonds as usize,
        }
    }
}

/// `sum / count` (0 with no term).
fn mean(sum: &ExactSum, count: u64) -> f64 {
    if count == 0 {
        0.0
    } else {
        sum.value() / count as f64
    }
}

/// The mean of the free bodies' unbalanced forces over the mean contact
/// force: 0 without a free body, ∞ when no contact carries force.
fn unbalanced_ratio(sum: &ExactSum, bodies: u64, mean_contact_force_n: f64) -> f64 {
    if bodies == 0 {
        return 0.0;
    }
    if mean_contact_force_n == 0.0 {
        return f64::INFINITY;
    }
    sum.value() / bodies as f64 / mean_contact_force_n
}

impl<L: ContactLaw> World<L> {
    /// Kinetic energy of the free bodies (spheres and clumps), J, at the
    /// half-step velocities.
    pub fn kinetic_energy_j(&self) -> f64 {
        self.kinetic_energies(&|_| true).collect::<ExactSum>().value()
    }

    /// The kinetic energy of each free body, J: the spheres `counted` marks, then every clump.
    fn kinetic_energies<'a>(&'a self, counted: &'a dyn Fn(usize) -> bool) -> impl Iterator<Item = f64> + 'a {
        let s = &self.spheres;
        let spheres = (0..s.len()).filter(move |&i| counted(i) && s.is_free_standalone(i)).map(|i| {
            0.5 * s.mass[i] * s.velocity[i].norm_squared() + 0.5 * s.inertia[i] * s.angular_velocity[i].norm_squared()
        });
        spheres.chain(self.clumps.iter().filter(|c| c.alive).map(|c| c.kinetic_energy_j()))
    }

    /// Magnitudes of the forces of the contacts active in the last step, N,
    /// of the pairs whose first sphere `counted` marks: sphere–sphere
    /// (true), then sphere–wall (false).
    fn contact_force_magnitudes<'a>(
        &'a self,
        counted: &'a dyn Fn(usize) -> bool,
    ) -> impl Iterator<Item = (bool, f64)> + 'a {
        let of = |pairs: &'a crate::contacts::PairList<L::State>, between_spheres: bool| {
            pairs
                .pairs
                .iter()
                .zip(&pairs.results)
                .filter(move |(p, r)| r.alive && counted(p[0] as usize))
                .map(move |(_, r)| (between_spheres, r.force_on_1.norm()))
        };
        of(&self.sphere_pairs, true).chain(of(&self.wall_pairs, false))
    }

    /// Mean magnitude of the contact forces of the last step, N (0 with no contact).
    pub fn mean_contact_force_n(&self) -> f64 {
        let mut count = 0;
        let sum = self.contact_force_magnitudes(&|_| true).map(|(_, f)| f).inspect(|_| count += 1).collect();
        mean(&sum, count)
    }

    /// [`FigureSums`] of the spheres that `counted` marks (with every clump)
    /// and of the pairs whose first sphere it marks.
    pub(crate) fn figure_sums(&self, counted: &dyn Fn(usize) -> bool) -> FigureSums {
        let mut sums =
            FigureSums { kinetic_energy_j: self.kinetic_energies(counted).collect(), ..FigureSums::default() };
        for (between_spheres, f) in self.contact_force_magnitudes(counted) {
            sums.contact_force_n.add(f);
            if between_spheres {
                sums.sphere_contacts += 1;
            } else {
                sums.wall_contacts += 1;
            }
        }
        for f in self.unbalanced_forces(counted) {
            sums.unbalanced_force_n.add(f);
            sums.free_bodies += 1;
        }
        sums.bonds = self.bonded(counted).count() as u64;
        sums
    }

    /// The pairs of spheres holding a bond whose first sphere `counted`
    /// marks, in the pair list's order (ascending).
    pub fn bonded_sphere_pairs(&self, counted: &dyn Fn(usize) -> bool) -> Vec<[u32; 2]> {
        self.bonded(counted).copied().collect()
    }

    /// The pairs of [`World::bonded_sphere_pairs`], one by one.
    fn bonded<'a>(&'a self, counted: &'a dyn Fn(usize) -> bool) -> impl Iterator<Item = &'a [u32; 2]> + 'a {
        let pairs = &self.sphere_pairs;
        (pairs.pairs.iter().zip(&pairs.states))
            .filter(move |(p, s)| counted(p[0] as usize) && s.as_ref().is_some_and(|s| self.law.is_bonded(s)))
            .map(|(p, _)| p)
    }

    /// The [`SphereTotals`] of the spheres alive that `counted` marks.
    pub fn sphere_totals(&self, counted: &dyn Fn(usize) -> bool) -> SphereTotals {
        let s = &self.spheres;
        let mut totals = SphereTotals::default();
        for i in (0..s.len()).filter(|&i| s.alive[i] && counted(i)) {
            totals.mass_kg.add(s.mass[i]);
            totals.top_m = totals.top_m.max(s.position[i].z + s.radius[i]);
        }
        totals
    }

    /// The figures of the whole world.
    pub fn figures(&self) -> Figures {
        self.figure_sums(&|_| true).figures()
    }

    /// Number of contacts active in the last step (sphere–sphere, sphere–wall).
    pub fn contact_counts(&self) -> (usize, usize) {
        let active = |r: &&crate::contacts::ContactResult| r.alive;
        (self.sphere_pairs.results.iter().filter(active).count(), self.wall_pairs.results.iter().filter(active).count())
    }

    /// Number of intact bonds between spheres.
    pub fn bond_count(&self) -> usize {
        self.sphere_pairs.states.iter().flatten().filter(|s| self.law.is_bonded(s)).count()
    }

    /// Unbalanced-force ratio: mean over free bodies of |contact force + weight|
    /// divided by the mean contact force (∞ when no contact carries force).
    pub fn unbalanced_force_ratio(&self) -> f64 {
        let mut bodies = 0;
        let sum = self.unbalanced_forces(&|_| true).inspect(|_| bodies += 1).collect();
        unbalanced_ratio(&sum, bodies, self.mean_contact_force_n())
    }

    /// |contact force + weight| of each free body, N: the spheres `counted` marks, then every clump.
    fn unbalanced_forces<'a>(&'a self, counted: &'a dyn Fn(usize) -> bool) -> impl Iterator<Item = f64> + 'a {
        let g = self.settings.gravity;
        let s = &self.spheres;
        let spheres = (0..s.len())
            .filter(move |&i| counted(i) && s.is_free_standalone(i))
            .map(move |i| (s.force[i] + g * s.mass[i]).norm());
        spheres.chain(self.clumps.iter().filter(|c| c.alive).map(move |c| (c.force + g * c.mass_kg).norm()))
    }

    /// Number of active contacts of every sphere (walls included).
    pub fn coordination_numbers(&self) -> Vec<u32> {
        let mut z = vec![0u32; self.spheres.len()];
        for (p, r) in self.sphere_pairs.pairs.iter().zip(&self.sphere_pairs.results) {
            if r.alive {
                z[p[0] as usize] += 1;
                z[p[1] as usize] += 1;
            }
        }
        for (p, r) in self.wall_pairs.pairs.iter().zip(&self.wall_pairs.results) {
            if r.alive {
                z[p[0] as usize] += 1;
            }
        }
        z
    }

    /// Total linear momentum of the free bodies, kg·m/s.
    pub fn linear_momentum(&self) -> Vec3 {
        let s = &self.spheres;
        let spheres: Vec3 = (0..s.len()).filter(|&i| s.is_free_standalone(i)).map(|i| s.velocity[i] * s.mass[i]).sum();
        spheres + self.clumps.iter().filter(|c| c.alive).map(|c| c.velocity * c.mass_kg).sum::<Vec3>()
    }
}

/// The mass and height of a world's spheres alive, as sums and extremes
/// that add up exactly over the parts of a world split over ranks.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SphereTotals {
    /// Their total mass, kg (an exact sum).
    pub mass_kg: ExactSum,
    /// The highest point of any of them (centre z plus radius), m; −∞ with none.
    pub top_m: f64,
}

impl Default for SphereTotals {
    fn default() -> Self {
        SphereTotals { mass_kg: ExactSum::new(), top_m: f64::NEG_INFINITY }
    }
}

impl SphereTotals {
    /// Adds `other`'s spheres to these.
    pub fn merge(&mut self, other: &SphereTotals) {
        self.mass_kg.merge(&other.mass_kg);
        self.top_m = self.top_m.max(other.top_m);
    }
}
