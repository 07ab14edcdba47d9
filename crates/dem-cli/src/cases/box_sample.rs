//! The sample of the lab tests (`dem triaxial`, `dem oedometer`): N grains
//! packed in a box to a porosity by dem-packing (sizes scaled to fill it,
//! as `dem ucs` does), inside a [`Cell`] of six smooth walls, without
//! gravity, and bonded when cemented (every pair in contact, keeping the
//! packing's pre-stress unless `stress_free`, as `dem ucs`).

use super::cell::Cell;
use super::config::{positive, within};
use super::setup::{add_packing, carry_shear_forces, pack};
use super::ucs::{CementationConfig, UcsConfig, UcsPreset, QUICK_POROSITY};
use crate::error::CliError;
use crate::run_folder;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Material, RelativeVelocity};
use dem_core::{Settings, World};
use dem_packing::{Container, PackSpec, Psd};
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

/// Refuses a servo gain outside (0, 1], naming `key`: above 1 a wall
/// overshoots its target every time step and the control is unstable.
pub fn check_servo_gain(key: &str, gain: f64) -> Result<(), CliError> {
    if gain > 0.0 && gain <= 1.0 {
        return Ok(());
    }
    Err(CliError::Message(format!(
        "config: {key} = {gain}: must be in (0, 1]; a larger gain overshoots the target every time step \
         and the wall control is unstable"
    )))
}

/// Refuses a bad `[cementation]` value, naming its key.
pub fn validate_cementation(cementation: Option<&CementationConfig>) -> Result<(), CliError> {
    let Some(c) = cementation else { return Ok(()) };
    within("cementation.detection_factor", c.detection_factor, 1.0, 2.0)?;
    if let Some(degree) = c.degree {
        within("cementation.degree", degree, 0.0, 1.0)?;
    }
    within("cementation.degree_spread", c.degree_spread, 0.0, 10.0)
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
    /// Cundall local damping.
    pub damping: f64,
    /// dt = dt_safety × the P-wave estimate.
    pub dt_safety: f64,
    /// Relative velocity of touching spheres.
    pub relative_velocity: RelativeVelocity,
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

/// Packs the sample in its box, adds the cell and cements it.
pub fn prepare<L: NamedLaw>(law: L, setup: &LabSetup<'_>, quiet: bool, out: &Path) -> Result<Sample<L>, CliError> {
    let (cfg, case) = (setup.sample, setup.case);
    let started = Instant::now();
    let container = Container::cuboid(cfg.size_m).map_err(|e| CliError::Message(format!("{case}: {e}")))?;
    let mut spec = PackSpec::new(container, cfg.psd.clone(), cfg.particles, cfg.porosity);
    spec.seed = setup.seed;
    spec.densify.young_pa = setup.materials[0].young_pa;
    spec.densify.density_kg_m3 = setup.materials[0].density_kg_m3;
    spec.densify.friction = cfg.packing_friction;
    let packed = pack(&spec, case, quiet)?;
    let packing_wall_time_s = started.elapsed().as_secs_f64();
    run_folder::will_write(out, &["packing.csv"])?;
    dem_packing::io::write_packing_csv(&out.join("packing.csv"), &packed.packing)
        .map_err(|e| CliError::Message(format!("{case}: {e}")))?;

    let settings = Settings {
        gravity: dem_contact::Vec3::zeros(),
        damping: setup.damping,
        relative_velocity: setup.relative_velocity,
        ..Settings::default()
    };
    let mut world = World::new(law, settings);
    let [grain, wall] = setup.materials.clone();
    let grain = world.add_material(grain)?;
    let wall = world.add_material(wall)?;
    add_packing(&mut world, &packed.packing, grain)?;
    if let Some(c) = setup.cementation {
        if let Some(mean) = c.degree {
            let degree = dem_core::CementationDegree { mean, spread: c.degree_spread };
            world.set_cementation_degree(crate::law_choice::CALCITE_COLUMN, degree, setup.seed)?;
        }
    }
    let cell = Cell::add(&mut world, cfg.size_m, wall)?;
    world.settings.dt_s = setup.dt_safety * world.p_wave_time_step_s();
    let bonds_initial = match setup.cementation {
        Some(c) => {
            let bonds = world.cement(c.detection_factor, c.stress_free);
            if !c.stress_free {
                carry_shear_forces(&mut world, &packed.shear_forces);
            }
            bonds
        }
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
