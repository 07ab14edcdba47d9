//! Pieces shared by the cases: materials from config, a world from a
//! packing, the settle-then-release procedure and the run's totals.

use super::config::within;
use super::phase::{context, no_condition, unbalanced_force, CaseConfig, PhaseLog};
use super::CaseArgs;
use crate::error::CliError;
use crate::run_loop::Run;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Material, RelativeVelocity, Vec3};
use dem_core::record::RecorderSettings;
use dem_core::spheres::Motion;
use dem_core::{Settings, StopCriteria, World};
use dem_packing::packing::Packing;
use dem_packing::PackSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// The glass beads of Table 1 (cases 1 and 2), named `glass_bead`; β and
/// the twisting parameters are not in the table (YADE's default β = 2;
/// twisting = rolling).
pub fn glass_beads() -> Material {
    Material {
        rolling_friction: 0.05,
        rolling_stiffness: 2.0,
        twisting_friction: Some(0.05),
        twisting_stiffness: Some(2.0),
        ..Material::frictional("glass_bead", 2500.0, 2.16e6, 0.3, 0.5)
    }
}

/// A case's `[material]`, checked, with the config's key in the message.
pub fn check_material(material: &Material) -> Result<(), CliError> {
    material.validate().map_err(|e| CliError::Message(format!("config: material.{e}")))
}

/// Adds the spheres of `packing` (single ones, and clumps by their index) at rest.
pub fn add_packing<L: ContactLaw>(world: &mut World<L>, packing: &Packing, material: u32) -> Result<(), CliError> {
    let mut clumps: BTreeMap<i64, (Vec<Vec3>, Vec<f64>)> = BTreeMap::new();
    for i in 0..packing.len() {
        let (x, r) = (packing.positions[i], packing.radii[i]);
        if packing.clump[i] < 0 {
            world.add_sphere(x, r, material, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
        } else {
            let entry = clumps.entry(packing.clump[i]).or_default();
            entry.0.push(x);
            entry.1.push(r);
        }
    }
    for (centers, radii) in clumps.values() {
        world.add_clump(centers, radii, material, Vec3::zeros(), Vec3::zeros())?;
    }
    Ok(())
}

/// The materials of a flow case (repose, heap): the grains' `material`, and
/// a wall material named `wall_name` that is the same with friction
/// tan(`wall_friction_angle_deg`).
pub fn flow_materials(material: &Material, wall_name: &str, wall_friction_angle_deg: f64) -> [Material; 2] {
    let wall_mu = wall_friction_angle_deg.to_radians().tan();
    [material.clone(), Material { name: wall_name.to_string(), friction: wall_mu, ..material.clone() }]
}

/// The world of a flow case (repose, heap) before its walls, with `law`:
/// the grains of `packing` at rest in the first of `materials` (the
/// walls' is the second, [`flow_materials`]), the run's damping and the
/// time step from the grains. Returns the world and the walls' material
/// index.
pub fn flow_world<L: ContactLaw>(
    law: L,
    materials: [Material; 2],
    run: &RunConfig,
    packing: &Packing,
) -> Result<(World<L>, u32), CliError> {
    let settings = Settings { damping: run.damping, relative_velocity: run.relative_velocity, ..Settings::default() };
    let mut world = World::new(law, settings);
    let [grain, wall] = materials;
    let grain = world.add_material(grain)?;
    let wall = world.add_material(wall)?;
    add_packing(&mut world, packing, grain)?;
    world.set_time_step(run.dt_safety * world.p_wave_time_step_s());
    Ok((world, wall))
}

/// What every flow case's `summary.json` reports about the run itself.
#[derive(Debug, Serialize)]
pub struct RunTotals {
    /// Steps of the whole run.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// False if a phase hit its time cap.
    pub settled: bool,
    /// Time step, s.
    pub dt_s: f64,
    /// The phases.
    pub phases: Vec<PhaseLog>,
}

impl RunTotals {
    /// One line of the run's size: steps, simulated and wall time.
    pub fn headline(&self) -> String {
        format!(
            "{} steps, {:.3} s simulated, {:.1} s of wall time",
            crate::report::grouped(self.steps),
            self.simulated_time_s,
            self.wall_time_s
        )
    }

    /// The totals of `world` at the end of a run started at `started`.
    pub fn of<L: ContactLaw>(world: &World<L>, started: Instant, phases: Vec<PhaseLog>) -> Self {
        RunTotals {
            steps: world.step_count(),
            simulated_time_s: world.time_s(),
            wall_time_s: started.elapsed().as_secs_f64(),
            settled: phases.iter().all(|p| p.settled),
            dt_s: world.settings().dt_s,
            phases,
        }
    }
}

/// Largest height of a sphere top, m.
pub fn top_height<L: ContactLaw>(world: &World<L>) -> f64 {
    let s = world.spheres();
    (0..s.len()).filter(|&i| s.alive()[i]).map(|i| s.position()[i].z + s.radius()[i]).fold(f64::NEG_INFINITY, f64::max)
}

/// Time step, damping, stop criteria and outputs of the heap cases (settle, then flow).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Cundall local damping.
    pub damping: f64,
    /// dt = dt_safety × the P-wave estimate.
    pub dt_safety: f64,
    /// Stable when the unbalanced-force ratio falls below this.
    pub unbalanced_force: f64,
    /// Steps between checks of the stop criteria.
    pub check_every: u64,
    /// Cap on simulated time of the settling in the closed pan, s.
    pub settle_max_time_s: f64,
    /// Cap on simulated time of the flow after the walls are removed, s.
    pub flow_max_time_s: f64,
    /// Simulated seconds between VTK frames.
    pub vtk_every_s: f64,
    /// Simulated seconds between rows of series.csv.
    pub series_every_s: f64,
    /// Relative velocity of touching spheres: "branch_vectors" (YADE's
    /// default) or "contact_points".
    pub relative_velocity: RelativeVelocity,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            damping: 0.4,
            dt_safety: 0.5,
            unbalanced_force: 0.01,
            check_every: 200,
            settle_max_time_s: 3.0,
            flow_max_time_s: 6.0,
            vtk_every_s: 0.05,
            series_every_s: 0.005,
            relative_velocity: RelativeVelocity::default(),
        }
    }
}

/// The heap cases' procedure: settle in the closed container until stable,
/// remove `release` walls at once, run until stable again (phase
/// `flow_name`). With `--resume` the run continues from the checkpoint (made
/// with the same `config`) instead of `world`. Returns the final world, its
/// outputs closed, and the phases.
pub fn settle_then_release<L: NamedLaw>(
    world: World<L>,
    config: &impl CaseConfig,
    run: &RunConfig,
    release: &[usize],
    flow_name: &str,
    args: &CaseArgs,
    out: &Path,
) -> Result<(World<L>, Vec<PhaseLog>), CliError> {
    let settings = RecorderSettings {
        vtk_every_s: Some(run.vtk_every_s),
        series_every_s: run.series_every_s,
        contacts_in_vtk: true,
        final_state: true,
        sample: None,
    };
    let mut case = if args.resume {
        Run::resume(context(config, args, out)?)?
    } else {
        Run::start(world, settings, (), context(config, args, out)?)?
    };
    let settle = StopCriteria {
        unbalanced_force: Some(run.unbalanced_force),
        max_time_s: Some(run.settle_max_time_s),
        check_every: run.check_every,
        ..StopCriteria::default()
    };
    case.phase("settle", &settle, no_condition, unbalanced_force)?;
    if case.begins_phase() {
        let world = case.world_mut()?;
        for &w in release {
            world.remove_wall(w);
        }
    }
    let flow = StopCriteria { max_time_s: Some(run.flow_max_time_s), ..settle };
    case.phase(flow_name, &flow, no_condition, unbalanced_force)?;
    let (world, (), phases) = case.finish()?;
    Ok((world, phases))
}

impl RunConfig {
    /// The `--quick` caps: settling at most `settle_cap_s`, flow at most 2 s,
    /// VTK frames at least 0.25 s apart.
    pub fn shorten_for_quick(&mut self, settle_cap_s: f64) {
        self.settle_max_time_s = self.settle_max_time_s.min(settle_cap_s);
        self.flow_max_time_s = self.flow_max_time_s.min(2.0);
        self.vtk_every_s = self.vtk_every_s.max(0.25);
    }

    /// Checks every value, naming the key (`run.…`).
    pub fn validate(&self) -> Result<(), CliError> {
        use super::config::positive;
        positive("run.settle_max_time_s", self.settle_max_time_s)?;
        positive("run.flow_max_time_s", self.flow_max_time_s)?;
        positive("run.series_every_s", self.series_every_s)?;
        positive("run.vtk_every_s", self.vtk_every_s)?;
        positive("run.unbalanced_force", self.unbalanced_force)?;
        within("run.damping", self.damping, 0.0, 0.99)?;
        within("run.dt_safety", self.dt_safety, 1e-6, 1.0)
    }
}

/// How bonds are made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CementationConfig {
    /// Bond pairs closer than this × (R1 + R2).
    pub detection_factor: f64,
    /// Bonds start without force (default: they keep the packing's pre-stress, as YADE's setCohesionNow).
    pub stress_free: bool,
    /// Degree of cementation: the grains' mean calcite content (calcite
    /// volume per grain volume, in [0, 1]), for a law that sizes its bonds
    /// by it (`[law] kind = "calcite_bond"`). `None`: not used.
    pub degree: Option<f64>,
    /// Coefficient of variation of the grains' calcite contents (lognormal), ≥ 0.
    pub degree_spread: f64,
}

impl Default for CementationConfig {
    fn default() -> Self {
        CementationConfig { detection_factor: 1.0, stress_free: false, degree: None, degree_spread: 0.0 }
    }
}

impl CementationConfig {
    /// Refuses a bad value, naming its key under `cementation.`.
    pub fn validate(&self) -> Result<(), CliError> {
        within("cementation.detection_factor", self.detection_factor, 1.0, 2.0)?;
        if let Some(degree) = self.degree {
            within("cementation.degree", degree, 0.0, 1.0)?;
        }
        within("cementation.degree_spread", self.degree_spread, 0.0, 10.0)
    }

    /// Cements the packed grains of `world`: gives them their calcite
    /// contents when a degree is set (drawn with `seed`), bonds every pair
    /// in contact, and unless the bonds start stress-free carries over the
    /// packing's shear forces `shear`. A bond keeps the force its contact
    /// carries (cases.md): the normal force through the overlap, and the
    /// shear force of a frictional packing (without it the packing is out
    /// of balance and its weak bonds break before any load). Returns the
    /// bonds made and the shear forces carried.
    pub fn cement<L: ContactLaw>(
        &self,
        world: &mut World<L>,
        seed: u64,
        shear: &[dem_packing::ContactShear],
    ) -> Result<(usize, usize), CliError> {
        if let Some(mean) = self.degree {
            let degree = dem_core::CementationDegree { mean, spread: self.degree_spread };
            world.set_cementation_degree(crate::law_choice::CALCITE_COLUMN, degree, seed)?;
        }
        let bonds = world.cement(self.detection_factor, self.stress_free);
        let carried = if self.stress_free { 0 } else { carry_shear_forces(world, shear) };
        Ok((bonds, carried))
    }
}

/// Sets the shear force of every contact of `world` that the packing had
/// (same spheres, same indices: the grains were added in packing order, and
/// both list a pair smaller index first, so the force is on the same
/// sphere); returns how many were set (none for a law that keeps no shear
/// force, [`ContactLaw::set_shear_force`]). The law caps them at its own
/// limit in the next step.
fn carry_shear_forces<L: ContactLaw>(world: &mut World<L>, shear: &[dem_packing::ContactShear]) -> usize {
    let mut carried = 0;
    for c in shear {
        if let Some(k) = world.sphere_pairs().find(c.spheres) {
            carried += usize::from(world.set_sphere_pair_shear_force(k, c.shear_force_n));
        }
    }
    carried
}

/// Packs `spec` for case `case`, densified with the modulus and density of
/// the `grain` material and growth friction `friction`, showing progress
/// unless `quiet`: on `ranks` when given (collective: every rank passes the
/// same and grows its part, and rank 0 gets the packing, the others
/// `None`), or alone.
pub fn pack_sample(
    mut spec: PackSpec,
    grain: &Material,
    friction: f64,
    case: &str,
    quiet: bool,
    ranks: Option<&crate::ranks::Transport>,
) -> Result<Option<dem_packing::PackResult>, CliError> {
    spec.densify.young_pa = grain.young_pa;
    spec.densify.density_kg_m3 = grain.density_kg_m3;
    spec.densify.friction = friction;
    let max_steps = spec.densify.max_steps as f64;
    let progress = crate::progress::Progress::new("pack", quiet);
    let shown = &mut |p: &dem_packing::Progress| {
        let message = format!("{}, radius ×{:.4}, unbal. {:.1e}", p.stage, p.radius_factor, p.unbalanced_force);
        progress.update(p.step as f64 / max_steps, message)
    };
    let result = match ranks {
        None => dem_packing::pack(&spec, shown).map(Some),
        Some(t) => dem_packing::pack_on_ranks(&spec, t, shown),
    };
    progress.finish();
    result.map_err(|e| CliError::Message(format!("{case}: packing failed: {e}")))
}

/// The start of a new run of a case: rank 0 claims the output folder `out`
/// and every rank learns whether it could; then `pack` makes the sample's
/// packing, given the transport when there are several ranks (every rank
/// packs its part) and whether to be quiet (all but rank 0 are).
/// Collective; gives rank 0 the packing and its wall time, s, and the
/// others `None`.
pub fn claim_and_pack(
    args: &CaseArgs,
    out: &Path,
    pack: impl FnOnce(Option<&crate::ranks::Transport>, bool) -> Result<Option<dem_packing::PackResult>, CliError>,
) -> Result<Option<(dem_packing::PackResult, f64)>, CliError> {
    let claim = || super::phase::claim_folder(args, out).map_err(|e| e.to_string());
    crate::ranks::on_rank_zero(claim).map_err(CliError::Message)?;
    let started = Instant::now();
    let packed = pack(crate::ranks::transport(), args.quiet || crate::ranks::is_follower())?;
    Ok(packed.map(|p| (p, started.elapsed().as_secs_f64())))
}

/// Writes the packing of case `case` to `out/packing.csv`.
pub fn save_packing(packed: &dem_packing::PackResult, case: &str, out: &Path) -> Result<(), CliError> {
    crate::run_folder::will_write(out, &["packing.csv"])?;
    dem_packing::io::write_packing_csv(&out.join("packing.csv"), &packed.packing)
        .map_err(|e| CliError::Message(format!("{case}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two spheres pressed together and bonded: the packing's shear force
    /// lands on their contact.
    #[test]
    fn shear_forces_of_the_packing_are_carried_to_the_bonds() {
        let mut world = World::new(dem_contact::law::CohesiveFrictional::default(), Settings::default());
        let cfg = crate::cases::ucs::UcsConfig::preset(crate::cases::ucs::UcsPreset::Porter);
        let m = world.add_material(cfg.material.clone()).unwrap();
        for x in [0.0, 1.99e-3] {
            world
                .add_sphere(
                    Vec3::new(x, 0.0, 0.0),
                    1e-3,
                    m,
                    Vec3::zeros(),
                    Vec3::zeros(),
                    dem_core::spheres::Motion::Free,
                )
                .unwrap();
        }
        world.set_time_step(1e-7);
        assert_eq!(world.cement(1.0, false), 1);
        let f = Vec3::new(0.0, 2e-3, -1e-3);
        // f acts on sphere 0, the pair's first sphere.
        let shear = [dem_packing::ContactShear { spheres: [0, 1], shear_force_n: f }];
        assert_eq!(carry_shear_forces(&mut world, &shear), 1);
        let k = world.sphere_pairs().find([0, 1]).unwrap();
        assert_eq!(world.sphere_pairs().states()[k].as_ref().unwrap().shear_force, f);
        // A pair the world does not have is skipped.
        let missing = [dem_packing::ContactShear { spheres: [0, 7], shear_force_n: f }];
        assert_eq!(carry_shear_forces(&mut world, &missing), 0);
    }
}
