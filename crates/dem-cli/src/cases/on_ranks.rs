//! A packed sample built and cemented on several ranks, none of which
//! holds the whole world: rank 0, which alone holds the packing, cuts the
//! domain from it and sends each rank the grains it is to own (with their
//! calcite contents, and the packing's shear forces of their contacts);
//! every rank builds its part ([`DomainWorld::from_own`]), and the parts
//! are cemented together ([`DomainWorld::cement`]). The same bonds, forces
//! and time step as the whole world built and cemented on one rank.

use super::setup::CementationConfig;
use crate::budget::{self, Holding};
use crate::error::CliError;
use crate::ranks::{Part, Transport};
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Vec3};
use dem_core::domain::{from_root, Cut, DomainWorld};
use dem_core::World;
use dem_packing::PackResult;
use serde::{Deserialize, Serialize};

/// A grain as rank 0 sends it: its index in the packing, centre (m),
/// radius (m) and calcite content (when the cementation has a degree).
type Grain = (u64, Vec3, f64, Option<f64>);

/// A shear force of the packing as rank 0 sends it: the two grains'
/// indices (ascending) and the force on the first, N.
type Shear = ([u64; 2], Vec3);

/// What every rank receives: its grains and the shear forces of their contacts.
#[derive(Default, Serialize, Deserialize)]
struct Share {
    grains: Vec<Grain>,
    shears: Vec<Shear>,
}

/// The sample on the ranks, cemented.
pub struct Cemented<L: ContactLaw> {
    /// This rank's part.
    pub part: Part<L>,
    /// The time step, s (dt_safety × the P-wave estimate over all grains).
    pub dt_s: f64,
    /// Bonds made.
    pub bonds: usize,
    /// Contacts that took the packing's shear force.
    pub shear_forces_carried: usize,
    /// On rank 0, the pairs (packing indices) holding a bond, ascending;
    /// `None` elsewhere.
    pub bonded_pairs: Option<Vec<[u32; 2]>>,
}

/// How a sample built on the ranks is held there: each rank its part, and
/// rank 0 beside it what only it holds of the whole sample (the packing's
/// cloud and packing; later the grains in transit to their ranks, and at
/// the end what `final_state.csv` holds of every grain).
pub const RANK_ZERO_HOLDS: Holding = Holding::Parts { rank_zero_bytes: budget::PACK_RANK_ZERO_BYTES_PER_SPHERE };

/// Refuses a cementation that a sample built on the ranks cannot have:
/// one that bonds grains beyond contact (a detection factor above 1).
pub fn check_supported(cementation: &CementationConfig) -> Result<(), CliError> {
    match cementation.detection_factor > 1.0 {
        false => Ok(()),
        true => Err(CliError::Message(format!(
            "cementation.detection_factor = {}: on several ranks only 1 (grains in contact) is supported; run on \
             one rank",
            cementation.detection_factor
        ))),
    }
}

/// Builds and cements the sample of `packed` (rank 0's packing; `None`
/// elsewhere) on the ranks of `t` (collective): every rank passes the same
/// `frame` (the world without grains: law, materials, walls, settings), the
/// grains' material `grain`, the `cementation` ([`check_supported`]), the
/// seed of the calcite contents and `dt_safety`. Refused alike on every
/// rank when rank 0 cannot cut the domain (too many ranks).
pub fn build_and_cement<L: NamedLaw>(
    t: &'static Transport,
    frame: &World<L>,
    packed: Option<&PackResult>,
    grain: u32,
    cementation: &CementationConfig,
    seed: u64,
    dt_safety: f64,
) -> Result<Cemented<L>, CliError> {
    let cut_and_shares = packed.map(|p| cut_and_share(p, t.size(), frame.settings().skin_m, cementation, seed));
    let said: Result<Cut, String> = from_root::broadcast(
        &t,
        cut_and_shares.as_ref().map(|r| r.as_ref().map(|(cut, _)| cut.clone()).map_err(Clone::clone)).as_ref(),
    )?;
    let cut = said.map_err(|e| CliError::Message(format!("ucs on {} ranks: {e}", t.size())))?;
    let shares = cut_and_shares.and_then(Result::ok).map(|(_, shares)| shares);
    let mine: Share = from_root::scatter(&t, shares)?;

    let mut own = frame.clone();
    let calcite = match cementation.degree {
        Some(_) => Some(own.add_user_column(crate::law_choice::CALCITE_COLUMN)?),
        None => None,
    };
    let zero = Vec3::zeros();
    let mut global = Vec::with_capacity(mine.grains.len());
    for (k, &(index, x, r, content)) in mine.grains.iter().enumerate() {
        own.add_sphere(x, r, grain, zero, zero, dem_core::spheres::Motion::Free)?;
        if let (Some(column), Some(content)) = (calcite, content) {
            own.set_user_value(k, column, content)?;
        }
        global.push(index);
    }
    let mut part = DomainWorld::from_own(own, global, cut, t)?;

    let fastest = part.gathered(&part.part().p_wave_time_step_s())?.into_iter().fold(f64::INFINITY, f64::min);
    let dt_s = dt_safety * fastest;
    part.set_time_step(dt_s);
    let bonds = part.cement(cementation.stress_free)?;
    let carried = match cementation.stress_free {
        true => 0,
        false => mine.shears.iter().filter(|&&(pair, force)| part.set_pair_shear_force(pair, force)).count(),
    };
    let shear_forces_carried = part.gathered(&carried)?.into_iter().sum();
    let bonded_pairs = from_root::gather(&t, &owned_bonded_pairs(&part))?.map(|all| {
        let mut all: Vec<[u32; 2]> = all.into_iter().flatten().collect();
        all.sort_unstable();
        all
    });
    Ok(Cemented { part, dt_s, bonds, shear_forces_carried, bonded_pairs })
}

/// Rank 0's cut of `packed` over `ranks` ranks and each rank's share, or
/// why the domain cannot be cut.
fn cut_and_share(
    packed: &PackResult,
    ranks: usize,
    skin_setting_m: f64,
    cementation: &CementationConfig,
    seed: u64,
) -> Result<(Cut, Vec<Share>), String> {
    let packing = &packed.packing;
    if packing.clump.iter().any(|&c| c >= 0) {
        return Err("a packing of clumps is built on one rank only".into());
    }
    let cut = Cut::of_spheres(&packing.positions, &packing.radii, ranks, skin_setting_m).map_err(|e| e.to_string())?;
    let contents = cementation
        .degree
        .map(|mean| dem_core::CementationDegree { mean, spread: cementation.degree_spread }.draw(packing.len(), seed));
    let mut shares: Vec<Share> = (0..ranks).map(|_| Share::default()).collect();
    let owners: Vec<usize> = packing.positions.iter().map(|x| cut.owner(x)).collect();
    for (i, (x, r)) in packing.positions.iter().zip(&packing.radii).enumerate() {
        let content = contents.as_ref().map(|c| c[i]);
        shares[owners[i]].grains.push((i as u64, *x, *r, content));
    }
    for c in &packed.shear_forces {
        let pair = c.spheres.map(u64::from);
        let (first, second) = (owners[c.spheres[0] as usize], owners[c.spheres[1] as usize]);
        shares[first].shears.push((pair, c.shear_force_n));
        if second != first {
            shares[second].shears.push((pair, c.shear_force_n));
        }
    }
    Ok((cut, shares))
}

/// The pairs holding a bond whose first sphere this rank owns, as indices
/// in the whole world.
fn owned_bonded_pairs<L: NamedLaw>(part: &Part<L>) -> Vec<[u32; 2]> {
    let global = |i: u32| part.global_index(i as usize) as u32;
    part.part().bonded_sphere_pairs(&|i| part.owns(i)).into_iter().map(|p| p.map(global)).collect()
}
