//! The config of `dem triaxial`: the sample (a box of grains packed to a
//! porosity, cemented when `[cementation]` is given), the confining
//! pressures and the loading.

use crate::cases::box_sample::{cell_materials, check_stresses, BoxSample, CellControl, LabSetup, MIN_GRAINS};
use crate::cases::config::{at_line, load_over, positive, within};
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

/// The whole config of the triaxial case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriaxialConfig {
    /// Random seed of the packing.
    pub seed: u64,
    /// The sample: its grains, box and porosity.
    pub sample: BoxSample,
    /// Grain material (default: Table 2's, as `dem ucs --case jawad`).
    pub material: Material,
    /// The contact law and its own table (default: cohesive-frictional).
    pub law: LawChoice,
    /// Cementation: when given, every pair in contact after the packing is
    /// bonded, as in `dem ucs`, before consolidation. Absent: loose sand.
    pub cementation: Option<CementationConfig>,
    /// The confining pressures σ3, Pa: one test on the same packing for each.
    pub confining_pa: Vec<f64>,
    /// Time stepping, the walls' servo control and outputs.
    pub cell: CellControl,
    /// The loading.
    pub run: TriaxialRunConfig,
}

/// The loading of the triaxial case (`[run]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriaxialRunConfig {
    /// Cap on the simulated time of consolidation, s.
    pub consolidation_max_time_s: f64,
    /// Axial strain rate of the loading, 1/s (top platen speed = rate × H0).
    pub strain_rate_per_s: f64,
    /// The loading ends at this axial strain.
    pub max_axial_strain: f64,
    /// The end-of-loading (critical) state is the mean over the last this much axial strain.
    pub critical_state_window: f64,
    /// Axial strain between rows of triaxial.csv.
    pub sample_every_strain: f64,
}

impl Default for TriaxialRunConfig {
    fn default() -> Self {
        TriaxialRunConfig {
            consolidation_max_time_s: 0.5,
            strain_rate_per_s: 0.5,
            max_axial_strain: 0.15,
            critical_state_window: 0.03,
            sample_every_strain: 2.5e-4,
        }
    }
}

impl Default for TriaxialConfig {
    /// The Table 2 sand of `dem ucs --case jawad`, loose (uncemented), at 50, 100 and 200 kPa.
    fn default() -> Self {
        TriaxialConfig {
            seed: 1,
            sample: BoxSample::default(),
            material: UcsConfig::preset(UcsPreset::Jawad).material,
            law: LawChoice::default(),
            cementation: None,
            confining_pa: vec![50e3, 100e3, 200e3],
            cell: CellControl::default(),
            run: TriaxialRunConfig::default(),
        }
    }
}

impl CaseConfig for TriaxialConfig {
    fn seed(&self) -> u64 {
        self.seed
    }
}

impl TriaxialConfig {
    /// The default config, cemented as `dem ucs --case jawad` (every contact
    /// bonded, keeping the packing's pre-stress).
    pub fn cemented() -> Self {
        TriaxialConfig { cementation: Some(CementationConfig::default()), ..TriaxialConfig::default() }
    }

    /// The config of `args` (the defaults, cemented with `cemented`, the
    /// config file over them, the options, `--confining`), checked.
    pub fn of_args(args: &CaseArgs, cemented: bool, confining: Option<Vec<f64>>) -> Result<Self, CliError> {
        let base = if cemented { TriaxialConfig::cemented() } else { TriaxialConfig::default() };
        let mut cfg: TriaxialConfig = load_over(base, args.config.as_deref())?;
        if cemented && cfg.cementation.is_none() {
            cfg.cementation = Some(CementationConfig::default());
        }
        if let Some(pressures) = confining {
            cfg.confining_pa = pressures;
        }
        cfg.apply(args);
        let why = "fewer grains are so large that the box is less than about 7 across, and its walls set the response";
        crate::cases::check_particle_count(
            &args.particles_source(),
            "triaxial",
            cfg.sample.particles,
            MIN_GRAINS,
            why,
            crate::budget::PACK_BYTES_PER_SPHERE,
            crate::cases::WHOLE,
        )?;
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        Ok(cfg)
    }

    /// Applies the command-line overrides.
    fn apply(&mut self, args: &CaseArgs) {
        if let Some(seed) = args.seed {
            self.seed = seed;
        }
        if let Some(n) = args.particles {
            self.sample.particles = n;
        }
        if args.quick {
            self.sample.quick(args.particles.unwrap_or(QUICK_GRAINS));
            self.run.max_axial_strain = self.run.max_axial_strain.min(0.06);
            self.run.critical_state_window = self.run.critical_state_window.min(0.015);
            self.run.strain_rate_per_s = self.run.strain_rate_per_s.max(1.0);
            self.run.consolidation_max_time_s = self.run.consolidation_max_time_s.min(0.2);
            self.cell.vtk_every_s = self.cell.vtk_every_s.max(0.05);
        }
    }

    fn validate(&self) -> Result<(), CliError> {
        self.sample.validate()?;
        check_material(&self.material)?;
        self.cementation.as_ref().map_or(Ok(()), CementationConfig::validate)?;
        if self.confining_pa.is_empty() {
            return Err(CliError::Message("config: confining_pa = []: give at least one confining pressure".into()));
        }
        check_stresses("confining_pa", &self.confining_pa, "pressure", "a confining pressure")?;
        let mut sorted = self.confining_pa.clone();
        sorted.sort_by(f64::total_cmp);
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(CliError::Message(format!(
                "config: confining_pa: {} Pa is given twice: each pressure is one test",
                w[0]
            )));
        }
        self.cell.validate()?;
        let r = &self.run;
        positive("run.consolidation_max_time_s", r.consolidation_max_time_s)?;
        positive("run.strain_rate_per_s", r.strain_rate_per_s)?;
        within("run.max_axial_strain", r.max_axial_strain, 1e-3, 0.5)?;
        within("run.critical_state_window", r.critical_state_window, 1e-4, r.max_axial_strain)?;
        within("run.sample_every_strain", r.sample_every_strain, 1e-7, 0.1 * r.max_axial_strain)
    }

    /// What the shared sample preparation needs.
    pub fn lab_setup(&self) -> LabSetup<'_> {
        LabSetup {
            case: "triaxial",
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
        for config in [TriaxialConfig::default(), TriaxialConfig::cemented()] {
            let text = crate::cases::config::to_toml(&config).unwrap();
            let back: TriaxialConfig = toml::from_str(&text).unwrap();
            assert_eq!(back, config);
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let refusal = |change: fn(&mut TriaxialConfig)| {
            let mut c = TriaxialConfig::default();
            change(&mut c);
            c.validate().unwrap_err().to_string()
        };
        assert!(refusal(|c| c.confining_pa = vec![50e3, 0.0]).contains("confining_pa = 0"));
        assert!(refusal(|c| c.confining_pa = vec![-1.0]).contains("confining_pa = -1"));
        assert!(refusal(|c| c.confining_pa.clear()).contains("confining_pa = []"));
        assert!(refusal(|c| c.confining_pa = vec![5e4, 5e4]).contains("given twice"));
        assert!(refusal(|c| c.cell.servo_gain = 1.5).contains("cell.servo_gain = 1.5"));
        assert!(refusal(|c| c.sample.size_m[2] = 0.0).contains("sample.size_m.z = 0"));
    }
}
