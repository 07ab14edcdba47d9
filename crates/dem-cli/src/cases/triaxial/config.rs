//! The config of `dem triaxial`: the sample (a box of grains packed to a
//! porosity, cemented when `[cementation]` is given), the confining
//! pressures and the loading.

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
    /// Time stepping, servo control, loading and outputs.
    pub run: TriaxialRunConfig,
}

/// Time stepping, servo control, loading and outputs of the triaxial case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriaxialRunConfig {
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
    /// Consolidation ends when every wall's stress is within this fraction of σ3 ...
    pub consolidation_tolerance: f64,
    /// ... and the unbalanced-force ratio is below this, at 3 checks in a row.
    pub unbalanced_force: f64,
    /// Steps between those checks.
    pub check_every: u64,
    /// Cap on the simulated time of consolidation, s.
    pub consolidation_max_time_s: f64,
    /// Axial strain rate of the loading, 1/s (top platen speed = rate × H0).
    pub strain_rate_per_s: f64,
    /// The loading ends at this axial strain.
    pub max_axial_strain: f64,
    /// The critical state is the mean over the last this much axial strain.
    pub critical_state_window: f64,
    /// Axial strain between rows of triaxial.csv.
    pub sample_every_strain: f64,
    /// Simulated seconds between VTK frames.
    pub vtk_every_s: f64,
    /// Simulated seconds between rows of series.csv.
    pub series_every_s: f64,
    /// Relative velocity of touching spheres: "branch_vectors" (YADE's
    /// default) or "contact_points".
    pub relative_velocity: RelativeVelocity,
}

impl Default for TriaxialRunConfig {
    fn default() -> Self {
        TriaxialRunConfig {
            damping: 0.4,
            dt_safety: 0.5,
            servo_gain: dem_core::Servo::DEFAULT_GAIN,
            servo_max_step_radii: 1e-3,
            consolidation_tolerance: 0.01,
            unbalanced_force: 0.01,
            check_every: 200,
            consolidation_max_time_s: 0.5,
            strain_rate_per_s: 0.5,
            max_axial_strain: 0.15,
            critical_state_window: 0.03,
            sample_every_strain: 2.5e-4,
            vtk_every_s: 0.02,
            series_every_s: 0.001,
            relative_velocity: RelativeVelocity::default(),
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
            args,
            "triaxial",
            cfg.sample.particles,
            MIN_GRAINS,
            why,
            crate::budget::PACK_BYTES_PER_SPHERE,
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
            self.run.vtk_every_s = self.run.vtk_every_s.max(0.05);
        }
    }

    fn validate(&self) -> Result<(), CliError> {
        self.sample.validate()?;
        check_material(&self.material)?;
        validate_cementation(self.cementation.as_ref())?;
        if self.confining_pa.is_empty() {
            return Err(CliError::Message("config: confining_pa = []: give at least one confining pressure".into()));
        }
        for (k, &p) in self.confining_pa.iter().enumerate() {
            if !(p.is_finite() && p > 0.0) {
                return Err(CliError::Message(format!(
                    "config: confining_pa = {p} (pressure {} of the list): a confining pressure must be a positive number of Pa",
                    k + 1
                )));
            }
        }
        let mut sorted = self.confining_pa.clone();
        sorted.sort_by(f64::total_cmp);
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(CliError::Message(format!(
                "config: confining_pa: {} Pa is given twice: each pressure is one test",
                w[0]
            )));
        }
        let r = &self.run;
        within("run.damping", r.damping, 0.0, 0.99)?;
        within("run.dt_safety", r.dt_safety, 1e-6, 1.0)?;
        check_servo_gain("run.servo_gain", r.servo_gain)?;
        within("run.servo_max_step_radii", r.servo_max_step_radii, 1e-7, 0.05)?;
        within("run.consolidation_tolerance", r.consolidation_tolerance, 1e-4, 0.5)?;
        positive("run.unbalanced_force", r.unbalanced_force)?;
        positive("run.consolidation_max_time_s", r.consolidation_max_time_s)?;
        positive("run.strain_rate_per_s", r.strain_rate_per_s)?;
        within("run.max_axial_strain", r.max_axial_strain, 1e-3, 0.5)?;
        within("run.critical_state_window", r.critical_state_window, 1e-4, r.max_axial_strain)?;
        within("run.sample_every_strain", r.sample_every_strain, 1e-7, 0.1 * r.max_axial_strain)?;
        positive("run.vtk_every_s", r.vtk_every_s)?;
        positive("run.series_every_s", r.series_every_s)
    }

    /// What the shared sample preparation needs.
    pub fn lab_setup(&self) -> LabSetup<'_> {
        LabSetup {
            case: "triaxial",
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
        assert!(refusal(|c| c.run.servo_gain = 1.5).contains("run.servo_gain = 1.5"));
        assert!(refusal(|c| c.sample.size_m[2] = 0.0).contains("sample.size_m.z = 0"));
    }
}
