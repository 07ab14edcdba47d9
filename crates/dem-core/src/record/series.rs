//! Columns of `series.csv`: time_s, kinetic_energy_j, mean_contact_force_n,
//! unbalanced_force (ratio), contacts, bonds, broken_bonds, then the force the
//! particles exert on each wall, `<wall>_fx_n`, `<wall>_fy_n`, `<wall>_fz_n`.
//! `bonds` (intact) and `broken_bonds` (so far) count bonds between spheres
//! only; breaks of bonds to walls are in `break_events.csv`.

use crate::world::World;
use dem_contact::ContactLaw;

/// Column names for `world` (one triple per wall).
pub fn header<L: ContactLaw>(world: &World<L>) -> Vec<String> {
    let mut h: Vec<String> =
        ["time_s", "kinetic_energy_j", "mean_contact_force_n", "unbalanced_force", "contacts", "bonds", "broken_bonds"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    for w in &world.walls {
        let name = w.name.replace([',', '"', '\n', '\r'], "_");
        for axis in ["x", "y", "z"] {
            h.push(format!("{name}_f{axis}_n"));
        }
    }
    h
}

/// The row for the current state; `broken_bonds` is the count of breaks of bonds between spheres so far.
pub fn row<L: ContactLaw>(world: &World<L>, broken_bonds: usize) -> Vec<f64> {
    let (sphere_contacts, wall_contacts) = world.contact_counts();
    let mut r = vec![
        world.time_s,
        world.kinetic_energy_j(),
        world.mean_contact_force_n(),
        world.unbalanced_force_ratio(),
        (sphere_contacts + wall_contacts) as f64,
        world.bond_count() as f64,
        broken_bonds as f64,
    ];
    for w in &world.walls {
        r.extend_from_slice(&[w.force.x, w.force.y, w.force.z]);
    }
    r
}
