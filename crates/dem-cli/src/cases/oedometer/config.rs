//! The config of `dem oedometer`: the sample and its cell (as `dem
//! triaxial`'s), the vertical stress of each load step and how long a step
//! may take.

use crate::cases::box_sample::{cell_materials, check_stresses, BoxSample, CellControl, LabSetup, MIN_GRAINS};
use crate::cases::config::{at_line, load_over, positive};
use crate::cases::phase::CaseConfig;
use crate::cases::setup::check_material;
use crate::cases::setup::CementationConfig;
use crate::cases::ucs::{UcsConfig, UcsPreset};
use crate::cases::CaseArgs;
use crate::error::CliError;
use crate::law_choice::LawChoice;
use dem_contact::Material;
use serde::{Deserialize, Serialize};

/// Grains of a `--quick` sample.
const QUICK_GRAINS: usize = 600;

/// The whole config of the oedometer case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OedometerConfig {
    /// Random seed of the packing.
    pub seed: u64,
    /// The sample: its grains, box and porosity.
    pub sample: BoxSample,
    /// Grain material (default: Table 2's, as `dem ucs --case jawad`).
    pub material: Material,
    /// The contact law and its own table (default: cohesive-frictional).
    pub law: LawChoice,
    /// Cementation before loading, as `dem triaxial`'s. Absent: loose sand.
    pub cementation: Option<CementationConfig>,
    /// The vertical stress of each step, Pa, in order: rising values load,
    /// falling ones unload.
    pub steps_pa: Vec<f64>,
    /// Time stepping, the platen's servo control and outputs.
    pub cell: CellControl,
    /// Cap on the simulated time of one load step, s.
    pub step_max_time_s: f64,
}

impl Default for OedometerConfig {
    /// The triaxial case's loose Table 2 sand, loaded from 25 kPa to 800 kPa
    /// in doublings and unloaded to 50 kPa.
    fn default() -> Self {
        OedometerConfig {
            seed: 1,
            sample: BoxSample::default(),
            material: UcsConfig::preset(UcsPreset::Jawad).material,
            law: LawChoice::default(),
            cementation: None,
            steps_pa: vec![25e3, 50e3, 100e3, 200e3, 400e3, 800e3, 400e3, 200e3, 100e3, 50e3],
            cell: CellControl { vtk_every_s: 0.05, ..CellControl::default() },
            step_max_time_s: 0.3,
        }
    }
}

impl CaseConfig for OedometerConfig {
    fn seed(&self) -> u64 {
        self.seed
    }
}

impl OedometerConfig {
    /// The default config, cemented as `dem ucs --case jawad`.
    pub fn cemented() -> Self {
        OedometerConfig { cementation: Some(CementationConfig::default()), ..OedometerConfig::default() }
    }

    /// The config of `args` (the defaults, cemented with `cemented`, the
    /// config file over them, the options), checked.
    pub fn of_args(args: &CaseArgs, cemented: bool) -> Result<Self, CliError> {
        let base = if cemented { OedometerConfig::cemented() } else { OedometerConfig::default() };
        let mut cfg: OedometerConfig = load_over(base, args.config.as_deref())?;
        if cemented && cfg.cementation.is_none() {
            cfg.cementation = Some(CementationConfig::default());
        }
        if let Some(seed) = args.seed {
            cfg.seed = seed;
        }
        if let Some(n) = args.particles {
            cfg.sample.particles = n;
        }
        if args.quick {
            cfg.sample.quick(args.particles.unwrap_or(QUICK_GRAINS));
            cfg.step_max_time_s = cfg.step_max_time_s.min(0.15);
        }
        let why = "fewer grains are so large that the box is less than about 7 across, and its walls set the response";
        let count = cfg.sample.particles;
        crate::cases::check_particle_count(
            &args.particles_source(),
            "oedometer",
            count,
            MIN_GRAINS,
            why,
            crate::budget::PACK_BYTES_PER_SPHERE,
            crate::cases::WHOLE,
        )?;
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        Ok(cfg)
    }

    fn validate(&self) -> Result<(), CliError> {
        self.sample.validate()?;
        check_material(&self.material)?;
        self.cementation.as_ref().map_or(Ok(()), CementationConfig::validate)?;
        if self.steps_pa.len() < 2 {
            return Err(CliError::Message(format!(
                "config: steps_pa has {} value(s): give at least two vertical stresses, Pa",
                self.steps_pa.len()
            )));
        }
        check_stresses("steps_pa", &self.steps_pa, "step", "a vertical stress")?;
        if let Some(w) = self.steps_pa.windows(2).find(|w| w[0] == w[1]) {
            return Err(CliError::Message(format!(
                "config: steps_pa: {} Pa twice in a row: each step changes the load",
                w[0]
            )));
        }
        self.cell.validate()?;
        positive("step_max_time_s", self.step_max_time_s)
    }

    /// What the shared sample preparation needs.
    pub fn lab_setup(&self) -> LabSetup<'_> {
        LabSetup {
            case: "oedometer",
            seed: self.seed,
            sample: &self.sample,
            materials: cell_materials(&self.material),
            cementation: self.cementation.as_ref(),
            cell: &self.cell,
        }
    }

    /// The degree of cementation, when cemented with one.
    pub fn cementation_degree(&self) -> Option<f64> {
        self.cementation.as_ref().and_then(|c| c.degree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_defaults_read_back_unchanged() {
        for config in [OedometerConfig::default(), OedometerConfig::cemented()] {
            let text = crate::cases::config::to_toml(&config).unwrap();
            let back: OedometerConfig = toml::from_str(&text).unwrap();
            assert_eq!(back, config);
        }
    }

    #[test]
    fn bad_steps_name_their_key() {
        let refusal = |steps: Vec<f64>| {
            let c = OedometerConfig { steps_pa: steps, ..OedometerConfig::default() };
            c.validate().unwrap_err().to_string()
        };
        assert!(refusal(vec![1e5]).contains("steps_pa has 1 value"));
        assert!(refusal(vec![1e5, -2.0]).contains("steps_pa = -2"));
        assert!(refusal(vec![1e5, 1e5]).contains("twice in a row"));
    }
}
