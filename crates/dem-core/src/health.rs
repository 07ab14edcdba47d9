//! Blow-up detection: a run whose time step is too large for its stiffness,
//! or whose particles move too fast, goes wrong without any error of its own
//! (the grains fly apart and the run ends "normally"). [`World::blow_up`]
//! looks for the three signs of it and names the first particle showing one:
//! a non-finite position, velocity, spin or force; a particle that moves
//! more than a fraction of its radius in one step (the contact law can no
//! longer resolve its contacts); an overlap beyond a fraction of the
//! smaller radius (the spheres have passed into each other).

use crate::world::World;
use dem_contact::ContactLaw;
use serde::{Deserialize, Serialize};

/// Steps between two health checks of a run (`dem run` and the cases).
pub const CHECK_EVERY_STEPS: u64 = 100;

/// The bounds beyond which a run counts as blown up.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HealthLimits {
    /// Largest displacement of a particle in one step, as a fraction of its radius.
    pub max_step_fraction_of_radius: f64,
    /// Largest overlap of a contact, as a fraction of the smaller radius of the pair.
    pub max_overlap_fraction_of_radius: f64,
}

impl Default for HealthLimits {
    /// Half a radius per step and an overlap of half the smaller radius:
    /// far beyond any run that is resolved (a dense packing under load
    /// overlaps by a few per cent of R and moves by a small fraction of it).
    fn default() -> Self {
        HealthLimits { max_step_fraction_of_radius: 0.5, max_overlap_fraction_of_radius: 0.5 }
    }
}

/// What was found wrong, where and when.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlowUp {
    /// Step at which it was seen.
    pub step: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Id of the (first) particle concerned.
    pub particle_id: u64,
    /// The quantity: "position", "velocity", "angular_velocity", "force",
    /// "displacement_per_step" or "overlap".
    pub quantity: String,
    /// Its value (m, m/s, rad/s, N; the displacement and the overlap in m).
    pub value: f64,
    /// The bound it broke (0 for a non-finite value), in the same unit.
    pub limit: f64,
}

impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the run blew up at step {} (t = {:.6e} s): particle {} ", self.step, self.time_s, self.particle_id)?;
        match self.quantity.as_str() {
            "displacement_per_step" => write!(
                f,
                "moved {:.3e} m in one step, more than the {:.3e} m allowed; the time step is too large for this \
                 speed or stiffness",
                self.value, self.limit
            ),
            "overlap" => write!(
                f,
                "overlaps a neighbour by {:.3e} m, more than {:.3e} m; the time step is too large for the stiffness",
                self.value, self.limit
            ),
            quantity => write!(f, "has a non-finite {quantity} ({})", self.value),
        }
    }
}

impl<L: ContactLaw> World<L> {
    /// The first sign of a blow-up (see the module documentation), if any:
    /// spheres in index order, then the contacts in pair order.
    pub fn blow_up(&self, limits: &HealthLimits) -> Option<BlowUp> {
        let s = &self.spheres;
        let dt = self.settings.dt_s;
        let found = |i: usize, quantity: &str, value: f64, limit: f64| BlowUp {
            step: self.step_count,
            time_s: self.time_s,
            particle_id: s.id[i],
            quantity: quantity.to_string(),
            value,
            limit,
        };
        for i in (0..s.len()).filter(|&i| s.alive[i]) {
            for (quantity, v) in [
                ("position", &s.position[i]),
                ("velocity", &s.velocity[i]),
                ("angular_velocity", &s.angular_velocity[i]),
                ("force", &s.force[i]),
            ] {
                if let Some(bad) = v.iter().copied().find(|x| !x.is_finite()) {
                    return Some(found(i, quantity, bad, 0.0));
                }
            }
            let step = s.velocity[i].norm() * dt;
            let limit = limits.max_step_fraction_of_radius * s.radius[i];
            if step > limit {
                return Some(found(i, "displacement_per_step", step, limit));
            }
        }
        for (pair, result) in self.sphere_pairs.pairs.iter().zip(&self.sphere_pairs.results) {
            let (i, j) = (pair[0] as usize, pair[1] as usize);
            let limit = limits.max_overlap_fraction_of_radius * s.radius[i].min(s.radius[j]);
            if result.alive && result.overlap_m > limit {
                return Some(found(i, "overlap", result.overlap_m, limit));
            }
        }
        for (pair, result) in self.wall_pairs.pairs.iter().zip(&self.wall_pairs.results) {
            let i = pair[0] as usize;
            let limit = limits.max_overlap_fraction_of_radius * s.radius[i];
            if result.alive && result.overlap_m > limit {
                return Some(found(i, "overlap", result.overlap_m, limit));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spheres::Motion;
    use crate::Settings;
    use dem_contact::law::CohesiveFrictional;
    use dem_contact::{Material, Vec3};

    fn two_spheres(gap_m: f64, velocity: Vec3) -> World<CohesiveFrictional> {
        let mut world = World::new(CohesiveFrictional::default(), Settings::default());
        let m = world.add_material(Material::frictional("glass", 2500.0, 1e7, 0.3, 0.5)).unwrap();
        world.add_sphere(Vec3::zeros(), 1e-3, m, velocity, Vec3::zeros(), Motion::Free).unwrap();
        world
            .add_sphere(Vec3::new(2e-3 + gap_m, 0.0, 0.0), 1e-3, m, Vec3::zeros(), Vec3::zeros(), Motion::Free)
            .unwrap();
        world.settings.dt_s = 0.5 * world.p_wave_time_step_s();
        world
    }

    #[test]
    fn a_resolved_run_is_healthy() {
        let mut world = two_spheres(1e-4, Vec3::new(0.1, 0.0, 0.0));
        for _ in 0..2000 {
            world.step();
            assert_eq!(world.blow_up(&HealthLimits::default()), None);
        }
    }

    #[test]
    fn each_sign_is_named_with_its_particle() {
        let limits = HealthLimits::default();
        // Half a radius per step.
        let mut world = two_spheres(1e-3, Vec3::zeros());
        world.spheres.velocity[1].y = 0.6e-3 / world.settings.dt_s;
        let b = world.blow_up(&limits).expect("too fast");
        assert_eq!((b.particle_id, b.quantity.as_str()), (1, "displacement_per_step"));
        assert!(b.to_string().contains("moved"), "{b}");
        // Non-finite values.
        world.spheres.velocity[1].y = 0.0;
        world.spheres.force[0].z = f64::NAN;
        let b = world.blow_up(&limits).expect("NaN force");
        assert_eq!((b.particle_id, b.quantity.as_str()), (0, "force"));
        world.spheres.force[0].z = 0.0;
        world.spheres.position[1].x = f64::INFINITY;
        assert_eq!(world.blow_up(&limits).expect("inf").quantity, "position");
        // An overlap of 60 % of the radius.
        let mut world = two_spheres(-0.6e-3, Vec3::zeros());
        world.step();
        let b = world.blow_up(&limits).expect("deep overlap");
        assert_eq!(b.quantity, "overlap");
        assert!((b.value - 0.6e-3).abs() < 1e-9 && b.limit == 0.5e-3);
    }
}
