//! The sample of the lab tests (`dem triaxial`, `dem oedometer`): N grains
//! packed in a box to a porosity by dem-packing (sizes scaled to fill it,
//! as `dem ucs` does), inside a [`Cell`] of six smooth walls, without
//! gravity, and bonded when cemented (every pair in contact, keeping the
//! packing's pre-stress unless `stress_free`, as `dem ucs`).

use super::cell::Cell;
use super::config::{positive, within};
use super::setup::{add_packing, pack_sample, save_packing, CementationConfig};
use super::ucs::{UcsConfig, UcsPreset, QUICK_POROSITY};
use crate::error::CliError;
use crate::run_loop::Live;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Material, RelativeVelocity};
use dem_core::record::RecorderSettings;
use dem_core::{Settings, World};
use dem_packing::{Container, PackResult, PackSpec, Psd};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Fewest grains of a box sample: with fewer, a cube is less than about 7
/// grains across, and the walls, not the grains, set its response.
pub const MIN_GRAINS: usize = 300;

/// The sample's geometry and packing (`[sample]` of a lab test's config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxSample {
    /// Number of spheres.
    pub particles: usize,
    /// Size of the box the grains are packed in, x, y, z (z is the axial
    /// direction), m. The grains are scaled so that `particles` fill it at
    /// `porosity`; the loading then moves the walls.
    pub size_m: [f64; 3],
    /// Grain size distribution with the paper's nominal sizes.
    pub psd: Psd,
    /// Porosity of the packing in the box.
    pub porosity: f64,
    /// Friction of the packing's radius growth (0: frictionless, as `dem ucs --case jawad`).
    pub packing_friction: f64,
}

impl Default for BoxSample {
    /// 5000 grains of `dem ucs --case jawad`'s size (d ≈ 2.2 mm), which fill
    /// a 35 mm cube at its porosity 0.3767.
    fn default() -> Self {
        let jawad = UcsConfig::preset(UcsPreset::Jawad);
        BoxSample {
            particles: 5000,
            size_m: [0.035; 3],
            psd: jawad.psd,
            porosity: jawad.porosity,
            packing_friction: jawad.packing_friction,
        }
    }
}

impl BoxSample {
    /// The `--quick` sample: `particles` grains, packed no denser than `dem ucs --quick`'s.
    pub fn quick(&mut self, particles: usize) {
        self.particles = particles;
        self.porosity = self.porosity.max(QUICK_POROSITY);
    }

    /// Refuses a bad value, naming its key under `sample.`.
    pub fn validate(&self) -> Result<(), CliError> {
        for (axis, &size) in ["x", "y", "z"].iter().zip(&self.size_m) {
            positive(&format!("sample.size_m.{axis}"), size)?;
        }
        within("sample.porosity", self.porosity, 0.2, 0.9)?;
        within("sample.packing_friction", self.packing_friction, 0.0, 10.0)
    }
}

/// Refuses a value of the list `key` that is not a positive number of Pa,
/// naming it as `item` k of the list and saying it must be a positive `quantity`.
pub fn check_stresses(key: &str, values: &[f64], item: &str, quantity: &str) -> Result<(), CliError> {
    match values.iter().enumerate().find(|(_, p)| !(p.is_finite() && **p > 0.0)) {
        Some((k, p)) => Err(CliError::Message(format!(
            "config: {key} = {p} ({item} {} of the list): {quantity} must be a positive number of Pa",
            k + 1
        ))),
        None => Ok(()),
    }
}

/// The grains' material and the cell walls' (the same without friction or
/// cohesion: smooth walls, as YADE's triaxial cell, so that their normal
/// stresses are the sample's principal stresses).
pub fn cell_materials(grain: &Material) -> [Material; 2] {
    let wall = Material {
        name: "cell_wall".into(),
        friction: 0.0,
        rolling_friction: 0.0,
        twisting_friction: grain.twisting_friction.map(|_| 0.0),
        normal_cohesion_pa: 0.0,
        shear_cohesion_pa: 0.0,
        ..grain.clone()
    };
    [grain.clone(), wall]
}

/// `[cell]` of a lab test's config: time stepping, the servo control of
/// the cell's walls, when the sample counts as at rest, and the outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CellControl {
    /// Cundall local damping.
    pub damping: f64,
    /// dt = dt_safety × the P-wave estimate.
    pub dt_safety: f64,
    /// Fraction of a wall's force error closed per step (`dem_core::Servo`),
    /// in (0, 1]: above 1 the wall overshoots every step and the control is
    /// unstable.
    pub servo_gain: f64,
    /// Largest servo wall speed, in mean grain radii per time step.
    pub servo_max_step_radii: f64,
    /// A servo-held stage (consolidation, a load step) ends when its walls'
    /// stresses are within this fraction of their target ...
    pub tolerance: f64,
    /// ... and the unbalanced-force ratio is below this, at 3 checks in a row.
    pub unbalanced_force: f64,
    /// Steps between those checks.
    pub check_every: u64,
    /// Simulated seconds between VTK frames.
    pub vtk_every_s: f64,
    /// Simulated seconds between rows of series.csv.
    pub series_every_s: f64,
    /// Relative velocity of touching spheres: "branch_vectors" (YADE's
    /// default) or "contact_points".
    pub relative_velocity: RelativeVelocity,
}

/// Checks in a row at which a servo-held stage must hold.
const HELD_CHECKS: u32 = 3;

impl Default for CellControl {
    fn default() -> Self {
        CellControl {
            damping: 0.4,
            dt_safety: 0.5,
            servo_gain: dem_core::Servo::DEFAULT_GAIN,
            servo_max_step_radii: 1e-3,
            tolerance: 0.01,
            unbalanced_force: 0.01,
            check_every: 200,
            vtk_every_s: 0.02,
            series_every_s: 0.001,
            relative_velocity: RelativeVelocity::default(),
        }
    }
}

impl CellControl {
    /// Refuses a bad value, naming its key under `cell.`.
    pub fn validate(&self) -> Result<(), CliError> {
        within("cell.damping", self.damping, 0.0, 0.99)?;
        within("cell.dt_safety", self.dt_safety, 1e-6, 1.0)?;
        if !(self.servo_gain > 0.0 && self.servo_gain <= 1.0) {
            return Err(CliError::Message(format!(
                "config: cell.servo_gain = {}: must be in (0, 1]; a larger gain overshoots the target every time \
                 step and the wall control is unstable",
                self.servo_gain
            )));
        }
        within("cell.servo_max_step_radii", self.servo_max_step_radii, 1e-7, 0.05)?;
        within("cell.tolerance", self.tolerance, 1e-4, 0.5)?;
        positive("cell.unbalanced_force", self.unbalanced_force)?;
        positive("cell.vtk_every_s", self.vtk_every_s)?;
        positive("cell.series_every_s", self.series_every_s)
    }

    /// The servo walls' largest speed, m/s, for grains of `mean_diameter_m` and time step `dt_s`.
    pub fn max_speed_m_s(&self, mean_diameter_m: f64, dt_s: f64) -> f64 {
        self.servo_max_step_radii * 0.5 * mean_diameter_m / dt_s
    }

    /// What the run records: series.csv with the measures of the grains
    /// between the walls of `cell`, VTK frames, the final state.
    pub fn recorder(&self, cell: &Cell) -> RecorderSettings {
        RecorderSettings {
            vtk_every_s: Some(self.vtk_every_s),
            series_every_s: self.series_every_s,
            contacts_in_vtk: true,
            final_state: true,
            sample: Some(cell.region()),
        }
    }

    /// The end test of a servo-held stage, called after every step: every
    /// `check_every` steps, counts in `held` the checks in a row at which
    /// `error` (the walls' largest relative stress error) is within
    /// tolerance and the sample is at rest; true once there are three.
    pub fn held<L: NamedLaw>(&self, live: &mut Live<'_, L>, error: f64, held: &mut u32) -> Result<bool, CliError> {
        if live.clock_and_walls().step_count().is_multiple_of(self.check_every.max(1)) {
            let at_rest = error < self.tolerance && live.figures()?.unbalanced_force_ratio < self.unbalanced_force;
            *held = if at_rest { *held + 1 } else { 0 };
        }
        Ok(*held >= HELD_CHECKS)
    }
}

/// What [`prepare`] needs of a lab test's config.
pub struct LabSetup<'a> {
    /// The case's name, for messages.
    pub case: &'a str,
    /// Seed of the packing (and of the grains' calcite contents).
    pub seed: u64,
    /// The sample.
    pub sample: &'a BoxSample,
    /// [`cell_materials`] of the grains.
    pub materials: [Material; 2],
    /// Cementation, if any.
    pub cementation: Option<&'a CementationConfig>,
    /// Time stepping and outputs.
    pub cell: &'a CellControl,
}

/// A packed (and cemented) sample in its cell, before any loading.
pub struct Sample<L: ContactLaw> {
    /// The world: grains, the cell's walls, bonds.
    pub world: World<L>,
    /// The cell around the grains.
    pub cell: Cell,
    /// What the summaries report of it.
    pub info: SampleInfo,
}

/// What the summary reports of the sample.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SampleInfo {
    /// Mean grain diameter, m.
    pub mean_diameter_m: f64,
    /// The packing's summary (porosity, overlaps, pressure).
    pub packing: dem_packing::Summary,
    /// Wall time of the packing, s (0 when a resumed run did not pack).
    pub packing_wall_time_s: f64,
    /// Bonds made at cementation.
    pub bonds_initial: usize,
}

/// The packing of the sample in its box (on `ranks` when given:
/// collective, and rank 0 gets it; alone, always there).
pub fn pack_in_box(
    setup: &LabSetup<'_>,
    ranks: Option<&crate::ranks::Transport>,
    quiet: bool,
) -> Result<Option<PackResult>, CliError> {
    let (cfg, case) = (setup.sample, setup.case);
    let container = Container::cuboid(cfg.size_m).map_err(|e| CliError::Message(format!("{case}: {e}")))?;
    let mut spec = PackSpec::new(container, cfg.psd.clone(), cfg.particles, cfg.porosity);
    spec.seed = setup.seed;
    pack_sample(spec, &setup.materials[0], cfg.packing_friction, case, quiet, ranks)
}

/// [`pack_in_box`] on this rank alone, with its wall time, s.
pub fn pack_alone(setup: &LabSetup<'_>, quiet: bool) -> Result<(PackResult, f64), CliError> {
    let started = Instant::now();
    let packed = pack_in_box(setup, None, quiet)?.expect("a packing made alone is here");
    Ok((packed, started.elapsed().as_secs_f64()))
}

/// The sample of `packed` (made in `packing_wall_time_s` s) in its box:
/// writes the packing to `out`, adds the cell and cements it.
pub fn prepare<L: NamedLaw>(
    law: L,
    setup: &LabSetup<'_>,
    out: &Path,
    (packed, packing_wall_time_s): (PackResult, f64),
) -> Result<Sample<L>, CliError> {
    save_packing(&packed, setup.case, out)?;

    let settings = Settings {
        gravity: dem_contact::Vec3::zeros(),
        damping: setup.cell.damping,
        relative_velocity: setup.cell.relative_velocity,
        ..Settings::default()
    };
    let mut world = World::new(law, settings);
    let [grain, wall] = setup.materials.clone();
    let grain = world.add_material(grain)?;
    let wall = world.add_material(wall)?;
    add_packing(&mut world, &packed.packing, grain)?;
    let cell = Cell::add(&mut world, setup.sample.size_m, wall)?;
    world.set_time_step(setup.cell.dt_safety * world.p_wave_time_step_s());
    let bonds_initial = match setup.cementation {
        Some(c) => c.cement(&mut world, setup.seed, &packed.shear_forces)?.0,
        None => 0,
    };
    let info = SampleInfo {
        mean_diameter_m: packed.summary.sizes.d_mean_m,
        packing: packed.summary,
        packing_wall_time_s,
        bonds_initial,
    };
    Ok(Sample { world, cell, info })
}
