//! Columns of `series.csv`: time_s, kinetic_energy_j, mean_contact_force_n,
//! unbalanced_force (ratio), contacts, bonds, broken_bonds, then the force the
//! particles exert on each wall, `<wall>_fx_n`, `<wall>_fy_n`, `<wall>_fz_n`.
//! `bonds` (intact) and `broken_bonds` (so far) count bonds between spheres
//! only; breaks of bonds to walls are in `break_events.csv`.
//!
//! With a sample region ([`super::RecorderSettings::sample`]), seventeen
//! columns follow: the measures of [`crate::sample`] of the spheres whose
//! centres lie in the region's box at that row
//! ([`super::sample_columns::COLUMNS`]):
//! - `stress_xx_pa`, `stress_yy_pa`, `stress_zz_pa`, `stress_xy_pa`,
//!   `stress_xz_pa`, `stress_yz_pa`: the Love–Weber stress tensor, Pa,
//!   compression positive (off the diagonal, the mean of σ_ab and σ_ba);
//! - `mean_stress_pa`: p = tr σ / 3, Pa;
//! - `deviatoric_stress_pa`: q = sqrt(3·J₂), Pa;
//! - `fabric_xx`, `fabric_yy`, `fabric_zz`, `fabric_xy`, `fabric_xz`,
//!   `fabric_yz`: the fabric tensor of the sphere–sphere contact normals
//!   (no unit; trace 1, all zero without contact);
//! - `mechanical_coordination`: Z_m, contacts per sphere without rattlers
//!   (no unit);
//! - `porosity`: 1 − solid volume / box volume (no unit);
//! - `sample_spheres`: how many spheres the sample has.
//!
//! They are NaN in a row where the box has no volume (walls that crossed).
//! Without a region the header ends with the wall columns.

use super::sample_columns::{SampleRegion, COLUMNS};
use crate::measures::Figures;
use crate::world::World;
use dem_contact::ContactLaw;

/// Column names for `world` (one triple per wall) and `sample` (its
/// columns when given).
pub fn header<L: ContactLaw>(world: &World<L>, sample: Option<&SampleRegion>) -> Vec<String> {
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
    if sample.is_some() {
        h.extend(COLUMNS.iter().map(|c| c.to_string()));
    }
    h
}

/// The row for the current state, whose [`World::figures`] are `figures`;
/// `broken_bonds` is the count of breaks of bonds between spheres so far,
/// `sample` the sample columns when there are ([`SampleRegion::values`]).
pub fn row<L: ContactLaw>(
    world: &World<L>,
    figures: &Figures,
    broken_bonds: usize,
    sample: Option<&[f64; 17]>,
) -> Vec<f64> {
    let (sphere_contacts, wall_contacts) = figures.contacts;
    let mut r = vec![
        world.time_s,
        figures.kinetic_energy_j,
        figures.mean_contact_force_n,
        figures.unbalanced_force_ratio,
        (sphere_contacts + wall_contacts) as f64,
        figures.bonds as f64,
        broken_bonds as f64,
    ];
    for w in &world.walls {
        r.extend_from_slice(&[w.force.x, w.force.y, w.force.z]);
    }
    if let Some(columns) = sample {
        r.extend_from_slice(columns);
    }
    r
}
