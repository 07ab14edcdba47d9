//! Whole-world measures: kinetic energy, unbalanced-force ratio, mean contact
//! force, coordination numbers. All sums run in a fixed order.

use crate::world::World;
use dem_contact::{ContactLaw, Vec3};

impl<L: ContactLaw> World<L> {
    /// Kinetic energy of the free bodies (spheres and clumps), J, at the
    /// half-step velocities.
    pub fn kinetic_energy_j(&self) -> f64 {
        let s = &self.spheres;
        let spheres: f64 = (0..s.len())
            .filter(|&i| s.is_free_standalone(i))
            .map(|i| {
                0.5 * s.mass[i] * s.velocity[i].norm_squared()
                    + 0.5 * s.inertia[i] * s.angular_velocity[i].norm_squared()
            })
            .sum();
        let clumps: f64 = self.clumps.iter().filter(|c| c.alive).map(|c| c.kinetic_energy_j()).sum();
        spheres + clumps
    }

    /// Magnitudes of the forces of all contacts active in the last step, N.
    fn contact_force_magnitudes(&self) -> impl Iterator<Item = f64> + '_ {
        self.sphere_pairs
            .results
            .iter()
            .chain(&self.wall_pairs.results)
            .filter(|r| r.alive)
            .map(|r| r.force_on_1.norm())
    }

    /// Mean magnitude of the contact forces of the last step, N (0 with no contact).
    pub fn mean_contact_force_n(&self) -> f64 {
        let (sum, count) = self.contact_force_magnitudes().fold((0.0, 0usize), |(s, n), f| (s + f, n + 1));
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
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
        let g = self.settings.gravity;
        let s = &self.spheres;
        let mut sum = 0.0;
        let mut bodies = 0usize;
        for i in (0..s.len()).filter(|&i| s.is_free_standalone(i)) {
            sum += (s.force[i] + g * s.mass[i]).norm();
            bodies += 1;
        }
        for c in self.clumps.iter().filter(|c| c.alive) {
            sum += (c.force + g * c.mass_kg).norm();
            bodies += 1;
        }
        let mean_contact = self.mean_contact_force_n();
        if bodies == 0 {
            return 0.0;
        }
        if mean_contact == 0.0 {
            return f64::INFINITY;
        }
        sum / bodies as f64 / mean_contact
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
