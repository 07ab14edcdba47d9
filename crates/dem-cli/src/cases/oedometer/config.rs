//! The config of `dem oedometer`: the sample (as `dem triaxial`'s), the
//! vertical stress of each load step and how long a step may take.

use crate::cases::box_sample::{
    cell_materials, check_servo_gain, validate_cementation, BoxSample, LabSetup, MIN_GRAINS,
};
use crate::cases::config::{at_line, load_over, positive, within};
use crate::cases::phase::CaseConfig;
use crate::cases::setup::check_material;
use crate::cases::ucs::{CementationConfig, UcsConfig, UcsPreset};
use crate::cases::CaseArgs;
use crate::error::CliError;
use crate::law_choice::LawChoice;
use dem_contact::{Material, RelativeVelocity};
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
    /// Time stepping, servo control and outputs.
    pub run: OedometerRunConfig,
}

/// Time stepping, servo control and outputs of the oedometer case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OedometerRunConfig {
    /// Cundall local damping.
    pub damping: f64,
    /// dt = dt_safety × the P-wave estimate.
    pub dt_safety: f64,
    /// Fraction of the top platen's force error closed per step, in (0, 1].
    pub servo_gain: f64,
    /// Largest platen speed, in mean grain radii per time step.
    pub servo_max_step_radii: f64,
    /// A step ends when the platen's stress is within this fraction of its target ...
    pub tolerance: f64,
    /// ... and the unbalanced-force ratio is below this, at 3 checks in a row.
    pub unbalanced_force: f64,
    /// Steps between those checks.
    pub check_every: u64,
    /// Cap on the simulated time of one step, s.
    pub step_max_time_s: f64,
    /// Simulated seconds between VTK frames.
    pub vtk_every_s: f64,
    /// Simulated seconds between rows of series.csv.
    pub series_every_s: f64,
    /// Relative velocity of touching spheres.
    pub relative_velocity: RelativeVelocity,
}

impl Default for OedometerRunConfig {
    fn default() -> Self {
        let triaxial = crate::cases::triaxial::TriaxialRunConfig::default();
        OedometerRunConfig {
            damping: triaxial.damping,
            dt_safety: triaxial.dt_safety,
            servo_gain: triaxial.servo_gain,
            servo_max_step_radii: triaxial.servo_max_step_radii,
            tolerance: triaxial.consolidation_tolerance,
            unbalanced_force: triaxial.unbalanced_force,
            check_every: triaxial.check_every,
            step_max_time_s: 0.3,
            vtk_every_s: 0.05,
            series_every_s: 0.001,
            relative_velocity: triaxial.relative_velocity,
        }
    }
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
            run: OedometerRunConfig::default(),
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
            cfg.run.step_max_time_s = cfg.run.step_max_time_s.min(0.15);
        }
        let why = "fewer grains are so large that the box is less than about 7 across, and its walls set the response";
        let count = cfg.sample.particles;
        crate::cases::check_particle_count(
            args,
            "oedometer",
            count,
            MIN_GRAINS,
            why,
            crate::budget::PACK_BYTES_PER_SPHERE,
        )?;
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        Ok(cfg)
    }

    fn validate(&self) -> Result<(), CliError> {
        self.sample.validate()?;
        check_material(&self.material)?;
        validate_cementation(self.cementation.as_ref())?;
        if self.steps_pa.len() < 2 {
            return Err(CliError::Message(format!(
                "config: steps_pa has {} value(s): give at least two vertical stresses, Pa",
                self.steps_pa.len()
            )));
        }
        for (k, &p) in self.steps_pa.iter().enumerate() {
            if !(p.is_finite() && p > 0.0) {
                return Err(CliError::Message(format!(
                    "config: steps_pa = {p} (step {} of the list): a vertical stress must be a positive number of Pa",
                    k + 1
                )));
            }
        }
        if let Some(w) = self.steps_pa.windows(2).find(|w| w[0] == w[1]) {
            return Err(CliError::Message(format!(
                "config: steps_pa: {} Pa twice in a row: each step changes the load",
                w[0]
            )));
        }
        let r = &self.run;
        within("run.damping", r.damping, 0.0, 0.99)?;
        within("run.dt_safety", r.dt_safety, 1e-6, 1.0)?;
        check_servo_gain("run.servo_gain", r.servo_gain)?;
        within("run.servo_max_step_radii", r.servo_max_step_radii, 1e-7, 0.05)?;
        within("run.tolerance", r.tolerance, 1e-4, 0.5)?;
        positive("run.unbalanced_force", r.unbalanced_force)?;
        positive("run.step_max_time_s", r.step_max_time_s)?;
        positive("run.vtk_every_s", r.vtk_every_s)?;
        positive("run.series_every_s", r.series_every_s)
    }

    /// What the shared sample preparation needs.
    pub fn lab_setup(&self) -> LabSetup<'_> {
        LabSetup {
            case: "oedometer",
            seed: self.seed,
            sample: &self.sample,
            materials: cell_materials(&self.material),
            cementation: self.cementation.as_ref(),
            damping: self.run.damping,
            dt_safety: self.run.dt_safety,
            relative_velocity: self.run.relative_velocity,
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
