//! Case 3, `dem ucs --case jawad|porter`: unconfined compression of a
//! cemented cylinder (paper section 4.3, Tables 2 and 3; `cases.md` case 3).
//!
//! Phases: (1) pack N spheres in a cylindrical mould to the target porosity
//! (dem-packing, no bonds; sizes scaled so N fills the sample; without
//! friction for `jawad`, by a frictional compaction for the graded `porter`);
//! (2) cement every pair in contact; (3) remove the mould and let the
//! column stand under gravity; (4) compress it between two rigid platens,
//! the bottom fixed, the top moving down at constant speed, until the stress
//! falls below a fraction of its peak after it, or a strain cap.

use super::config::{at_line, load_over, non_negative, positive, within};
use super::measure::CrackNetwork;
use super::on_ranks::{build_and_cement, Cemented};
use super::phase::{claim_folder, context, provenance, CaseConfig, PhaseLog};
use super::setup::{add_packing, check_material, claim_and_pack, pack_sample, save_packing, CementationConfig};
use super::CaseArgs;
use crate::budget;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use crate::run_loop::{Finished, Live, Run};
use dem_contact::law::NamedLaw;
use dem_contact::{BreakMode, ContactLaw, Material, RelativeVelocity, Vec3};
use dem_core::record::RecorderSettings;
use dem_core::{BreakEvent, Settings, StopCriteria, WallShape, World};
use dem_packing::{Container, PackSpec, Psd};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::time::Instant;

/// Consecutive checks (every `check_every` steps) at which the standing
/// column must be balanced with its weight on the floor.
const STAND_CHECKS: u32 = 3;

/// Where the count of grains comes from at real sizes, for messages.
const REAL_SIZES_SOURCE: &str = "real sizes (the grains that fill the sample)";

/// Porosity of the `--quick` samples (the full ones use the tables' 0.3767).
pub const QUICK_POROSITY: f64 = 0.40;

/// The presets of Tables 2 and 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum UcsPreset {
    /// Jawad et al.: one size, D = 37 mm, H = 80 mm (Table 2).
    Jawad,
    /// Porter et al.: well graded, D = 30 mm, H = 60 mm (Table 3, as printed).
    Porter,
    /// Porter with the normal and shear cohesions of Table 3 swapped (cases.md's second reading).
    PorterSwapped,
}

/// Fewest grains of a compression run (the mould is then 4.6 grains across
/// at the default porosity; measured: 150 grains could not be packed to the
/// quick run's 0.40).
const MIN_GRAINS: usize = 200;

/// The whole config of the compression case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UcsConfig {
    /// Which preset this config started from.
    pub case: UcsPreset,
    /// Random seed of the packing.
    pub seed: u64,
    /// Number of spheres. With `real_sizes`, the number that fills the
    /// sample at `porosity`, which replaces a value given here.
    pub particles: usize,
    /// Keep the grain sizes of `psd` instead of scaling them so that
    /// `particles` grains fill the sample: the sample is filled at
    /// `porosity` with as many grains as it takes (about 1.0e8 of 0.1 mm
    /// in the whole jawad cylinder; a small `height_m` makes a slice).
    pub real_sizes: bool,
    /// Sample diameter, m.
    pub diameter_m: f64,
    /// Sample height, m.
    pub height_m: f64,
    /// Grain size distribution with the paper's nominal sizes; they are
    /// scaled so that `particles` fill the sample at `porosity`.
    pub psd: Psd,
    /// Target porosity over the sample volume.
    pub porosity: f64,
    /// Friction at the start of the packing's radius growth (0: frictionless
    /// growth). Positive: a frictional compaction that lowers it step by
    /// step until the target porosity is reached, then gives it back, so a
    /// graded sample looser than its frictionless jammed packing is jammed
    /// at the target (dem-packing `DensifyOptions::friction`).
    pub packing_friction: f64,
    /// Friction coefficient μ = tan φ of the platens (and of the mould, which
    /// is removed before any step), ≥ 0. Absent (the default): the grains'
    /// `material.friction`, as Tables 2 and 3 give none. A grain–platen
    /// contact takes the smaller of the two coefficients, so a value above
    /// the grains' acts as theirs; 0 is a smooth (lubricated) platen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub platen_friction: Option<f64>,
    /// Grain material (Table 2 or 3).
    pub material: Material,
    /// The contact law and its own table (default: cohesive-frictional).
    pub law: crate::law_choice::LawChoice,
    /// Cementation.
    pub cementation: CementationConfig,
    /// Time stepping, stop criteria, loading and outputs.
    pub run: UcsRunConfig,
}

/// Time stepping, stop criteria, loading and outputs of the compression case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UcsRunConfig {
    /// Cundall local damping.
    pub damping: f64,
    /// dt = dt_safety × the P-wave estimate.
    pub dt_safety: f64,
    /// The standing column is at rest when the unbalanced-force ratio falls below this.
    pub unbalanced_force: f64,
    /// Steps between checks of the stop criteria.
    pub check_every: u64,
    /// Cap on simulated time of the standing phase, s.
    pub stand_max_time_s: f64,
    /// Axial strain rate of the loading, 1/s (platen speed = rate × H0).
    pub strain_rate_per_s: f64,
    /// Gap between the column top and the top platen when loading starts, in mean diameters.
    pub platen_gap_diameters: f64,
    /// Stop when the stress falls below this fraction of the peak, after the peak.
    pub stop_fraction_of_peak: f64,
    /// The post-peak stop is considered only beyond this strain (the first
    /// contacts of the platen are noisy).
    pub min_strain_for_stop: f64,
    /// Stop at this axial strain in any case.
    pub max_strain: f64,
    /// Axial strain between rows of stress_strain.csv.
    pub sample_every_strain: f64,
    /// Axial strain between the position snapshots used for crack maps (the
    /// end of the loading is one too).
    pub snapshot_every_strain: f64,
    /// Simulated seconds between VTK frames.
    pub vtk_every_s: f64,
    /// Simulated seconds between rows of series.csv.
    pub series_every_s: f64,
    /// Relative velocity of touching spheres: "branch_vectors" (YADE's
    /// default) or "contact_points".
    pub relative_velocity: RelativeVelocity,
}

impl Default for UcsRunConfig {
    fn default() -> Self {
        UcsRunConfig {
            damping: 0.4,
            dt_safety: 0.5,
            unbalanced_force: 0.01,
            check_every: 200,
            stand_max_time_s: 0.5,
            strain_rate_per_s: 0.5,
            platen_gap_diameters: 0.05,
            stop_fraction_of_peak: 0.5,
            min_strain_for_stop: 0.005,
            max_strain: 0.10,
            sample_every_strain: 2.0e-4,
            snapshot_every_strain: 1.0e-3,
            vtk_every_s: 0.02,
            series_every_s: 0.001,
            relative_velocity: RelativeVelocity::default(),
        }
    }
}

impl Default for UcsConfig {
    fn default() -> Self {
        UcsConfig::preset(UcsPreset::Jawad)
    }
}

impl CaseConfig for UcsConfig {
    fn seed(&self) -> u64 {
        self.seed
    }
}

impl UcsConfig {
    /// The config of a preset (Tables 2 and 3; `cases.md` case 3).
    pub fn preset(case: UcsPreset) -> Self {
        let base = Material {
            rolling_friction: 0.15,
            rolling_stiffness: 0.5,
            twisting_friction: Some(0.15),
            twisting_stiffness: Some(0.5),
            normal_cohesion_pa: 30e4,
            shear_cohesion_pa: 9e6,
            ..Material::frictional("cemented_sand", 2500.0, 17e6, 0.4, 0.4)
        };
        let jawad = UcsConfig {
            case,
            seed: 1,
            particles: 10000,
            real_sizes: false,
            diameter_m: 0.037,
            height_m: 0.08,
            psd: Psd::Mono { diameter_m: dem_packing::psd::PAPER_DIAMETER_M },
            porosity: 0.3767,
            packing_friction: 0.0,
            platen_friction: None,
            material: base,
            law: Default::default(),
            cementation: CementationConfig::default(),
            run: UcsRunConfig::default(),
        };
        match case {
            UcsPreset::Jawad => jawad,
            UcsPreset::Porter | UcsPreset::PorterSwapped => {
                let (cn, cs) = if case == UcsPreset::Porter { (25e6, 6e3) } else { (6e3, 25e6) };
                UcsConfig {
                    diameter_m: 0.030,
                    height_m: 0.06,
                    psd: Psd::porter(),
                    // Frictionless, the graded sizes pack far denser than
                    // 0.3767 and float there; grown with the grains' own
                    // friction (Table 3), lowered as needed, they jam at it.
                    packing_friction: jawad.material.friction,
                    material: Material {
                        normal_cohesion_pa: cn,
                        shear_cohesion_pa: cs,
                        rolling_stiffness: 0.15,
                        twisting_stiffness: Some(0.15),
                        ..jawad.material.clone()
                    },
                    // Bonds start without force: one of Table 3's cohesions is
                    // 6e3 Pa, whose bonds (6e3·R² ≈ 1e-3 to 5e-2 N) are far
                    // weaker than the contact forces of the packing's
                    // compaction stress (≈ 0.04 N at 8.5 kPa); kept, that
                    // pre-stress breaks most of them when the mould is
                    // removed, before any load (docs/validation.md).
                    cementation: CementationConfig { stress_free: true, ..jawad.cementation.clone() },
                    // These columns peak below 0.2 % strain (jawad: 6 %):
                    // sample ten times as densely.
                    run: UcsRunConfig {
                        sample_every_strain: 2.0e-5,
                        snapshot_every_strain: 2.5e-4,
                        ..jawad.run.clone()
                    },
                    ..jawad
                }
            }
        }
    }

    /// Applies the command-line overrides (the sample keeps its size; the
    /// grains are rescaled to the new count).
    pub fn apply(&mut self, args: &CaseArgs) {
        if let Some(seed) = args.seed {
            self.seed = seed;
        }
        if let Some(n) = args.particles.or(args.quick.then_some(800)) {
            self.particles = n;
        }
        if args.quick {
            // A few hundred grains make a sample of D/d ≈ 8, whose wall
            // effect keeps it looser than 0.3767 without large overlaps.
            self.porosity = self.porosity.max(QUICK_POROSITY);
            self.run.vtk_every_s = self.run.vtk_every_s.max(0.05);
            self.run.stand_max_time_s = self.run.stand_max_time_s.min(0.3);
        }
    }

    /// With real sizes, sets `particles` to the number of grains that fill
    /// the sample at its porosity (the config is valid).
    fn count_real_sizes(&mut self, config: Option<&std::path::Path>) -> Result<(), CliError> {
        if self.real_sizes {
            let volume = mould(self)?.volume();
            self.particles = dem_packing::fit::count_for_volume(&self.psd, volume, self.porosity).map_err(|e| {
                let file = config.map_or("ucs".into(), |p| p.display().to_string());
                CliError::Message(format!("{file}: real_sizes = true: {e}"))
            })?;
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), CliError> {
        positive("diameter_m", self.diameter_m)?;
        positive("height_m", self.height_m)?;
        check_material(&self.material)?;
        within("porosity", self.porosity, 0.2, 0.9)?;
        within("packing_friction", self.packing_friction, 0.0, 10.0)?;
        if let Some(mu) = self.platen_friction {
            non_negative("platen_friction", mu)?;
        }
        self.cementation.validate()?;
        within("run.damping", self.run.damping, 0.0, 0.99)?;
        within("run.dt_safety", self.run.dt_safety, 1e-6, 1.0)?;
        positive("run.strain_rate_per_s", self.run.strain_rate_per_s)?;
        within("run.stop_fraction_of_peak", self.run.stop_fraction_of_peak, 0.0, 1.0)?;
        within("run.max_strain", self.run.max_strain, 1e-4, 0.9)?;
        within("run.min_strain_for_stop", self.run.min_strain_for_stop, 0.0, self.run.max_strain)?;
        positive("run.sample_every_strain", self.run.sample_every_strain)?;
        positive("run.snapshot_every_strain", self.run.snapshot_every_strain)?;
        positive("run.stand_max_time_s", self.run.stand_max_time_s)?;
        positive("run.vtk_every_s", self.run.vtk_every_s)?;
        positive("run.series_every_s", self.run.series_every_s)?;
        positive("run.platen_gap_diameters", self.run.platen_gap_diameters)
    }
}

/// `summary.json` of the compression case.
#[derive(Debug, Serialize)]
pub struct UcsSummary {
    /// Preset name.
    pub case: UcsPreset,
    /// The contact law's kind.
    pub law: String,
    /// Degree of cementation (the grains' mean calcite content), if given.
    pub cementation_degree: Option<f64>,
    /// Peak axial stress, Pa.
    pub peak_stress_pa: f64,
    /// Axial strain at the peak.
    pub strain_at_peak: f64,
    /// Initial tangent modulus, Pa.
    pub initial_modulus_pa: f64,
    /// Porosity of the packing over the sample volume.
    pub porosity: f64,
    /// Factor applied to the paper's grain sizes so N grains fill the sample.
    pub scale_factor: f64,
    /// Spheres.
    pub particles: usize,
    /// Bonds made at cementation.
    pub bonds_initial: usize,
    /// Contacts that took the packing's shear force at cementation (a
    /// frictional packing's equilibrium needs them; 0 for a frictionless one).
    pub shear_forces_carried: usize,
    /// Bonds broken in tension.
    pub bonds_broken_tensile: usize,
    /// Bonds broken in shear.
    pub bonds_broken_shear: usize,
    /// The column stood after the mould was removed (height loss < 1%).
    pub column_stands: bool,
    /// Relative height loss after the mould was removed.
    pub height_loss: f64,
    /// Failure mode classified from the broken bonds.
    pub failure_mode: String,
    /// Steps of the whole run (packing excluded).
    pub steps: u64,
    /// Wall time, s (packing included).
    pub wall_time_s: f64,
    /// Wall time of the packing, s.
    pub packing_wall_time_s: f64,
    /// Mean and largest overlap of the packing (relative to R) and the mould pressure, Pa.
    pub packing: dem_packing::Summary,
    /// Time step, s.
    pub dt_s: f64,
    /// Platen speed, m/s.
    pub platen_speed_m_s: f64,
    /// Why the loading stopped.
    pub loading_stop: String,
    /// The phases.
    pub phases: Vec<PhaseLog>,
    /// Measurements from the analysis (crack maps, failure-mode numbers).
    pub analysis: super::measure::UcsAnalysis,
    /// What to know before trusting the figures (see [`crate::report`]).
    pub warnings: Vec<String>,
    /// The config used.
    pub config: UcsConfig,
    /// Where the result came from.
    pub provenance: Provenance,
}

impl UcsSummary {
    fn warnings_of(&self) -> Vec<String> {
        let mut warnings = report::time_cap_warnings(&self.phases);
        if !self.column_stands {
            warnings.push(format!(
                "the column lost {:.1} % of its height when the mould was removed: it does not stand",
                100.0 * self.height_loss
            ));
        }
        match self.loading_stop.as_str() {
            "post_peak_drop" => {}
            "max_strain" => warnings.push(format!(
                "the loading reached its largest strain ({:.1} %) without the post-peak drop: the peak may lie beyond it",
                100.0 * self.config.run.max_strain
            )),
            other => warnings.push(format!("the loading stopped on `{other}`, not after the peak")),
        }
        if !self.initial_modulus_pa.is_finite() {
            warnings.push("the initial modulus could not be fitted".into());
        }
        warnings
    }
}

impl Report for UcsSummary {
    fn headline(&self) -> Vec<String> {
        let degree = self.cementation_degree.map(|d| format!(" (law {}, cementation degree {d})", self.law));
        vec![
            format!(
                "peak stress {:.1} kPa at {:.2} % strain, initial modulus {}{}",
                1e-3 * self.peak_stress_pa,
                100.0 * self.strain_at_peak,
                match self.initial_modulus_pa {
                    e if e.is_finite() => format!("{:.2} MPa", 1e-6 * e),
                    _ => "not defined".to_string(),
                },
                degree.unwrap_or_default()
            ),
            format!(
                "failure mode {}; {} of {} bonds broken ({} in tension, {} in shear)",
                self.failure_mode,
                self.bonds_broken_tensile + self.bonds_broken_shear,
                self.bonds_initial,
                self.bonds_broken_tensile,
                self.bonds_broken_shear
            ),
            format!(
                "{} grains at porosity {:.4}; {} steps, {:.1} s of wall time",
                self.particles,
                self.porosity,
                report::grouped(self.steps),
                self.wall_time_s
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// One row of stress_strain.csv.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Sample {
    /// Axial strain.
    pub strain: f64,
    /// Axial stress, Pa.
    pub stress_pa: f64,
    /// Bonds broken so far in tension.
    pub broken_tensile: usize,
    /// Bonds broken so far in shear.
    pub broken_shear: usize,
    /// Mean contact force, N.
    pub mean_contact_force_n: f64,
}

/// The centres of the crack maps' grains ([`CrackNetwork`]) at one strain.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot {
    /// Axial strain.
    pub strain: f64,
    /// Centres of the network's grains, in its order, m.
    pub positions: Vec<Vec3>,
}

impl UcsConfig {
    /// The config of `args` for `preset` (the preset, the config file over
    /// it, the options, `--cementation-degree`), checked.
    pub fn of_args(
        args: &CaseArgs,
        preset: UcsPreset,
        degree: Option<f64>,
        real_sizes: bool,
    ) -> Result<Self, CliError> {
        // A config file's keys replace those of the preset named by --case (or by
        // the file's own `case` key).
        let base = match args.config.as_deref().map(file_preset).transpose()?.flatten() {
            Some(named) => UcsConfig::preset(named),
            None => UcsConfig::preset(preset),
        };
        let mut cfg: UcsConfig = load_over(base, args.config.as_deref())?;
        cfg.real_sizes |= real_sizes;
        if cfg.real_sizes && args.particles.is_some() {
            return Err(CliError::Message(
                "--particles with real sizes: the sample is filled at its porosity with as many grains of the \
                 distribution's sizes as it takes; leave out --particles, or leave out real sizes to scale the \
                 sizes to the count"
                    .into(),
            ));
        }
        cfg.apply(args);
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        cfg.count_real_sizes(args.config.as_deref())?;
        if degree.is_some() {
            cfg.cementation.degree = degree;
        }
        let why =
            "fewer grains are so large that the mould is less than about 5 across, too few to pack to the porosity";
        // On one rank the packer's world is gone before the sample's is built;
        // the packer's figure covers the compressed, then cemented sample too.
        // On several the sample is built on the ranks ([`super::on_ranks`]),
        // or taken up again from their pieces of its checkpoint: every rank
        // holds its part, and rank 0 what only it holds of the sample. A
        // resume on another number of ranks than saved the pieces puts the
        // whole world together on rank 0.
        let ranks = crate::ranks::transport().map_or(1, |t| t.size());
        let saved_on_other_ranks = args
            .resume
            .then(|| run_folder::checkpoint_ranks(&out_folder(args, &cfg)))
            .flatten()
            .filter(|&saved| saved != ranks);
        let (bytes, holding) = match saved_on_other_ranks {
            Some(_) => (budget::RESUME_WHOLE_BYTES_PER_SPHERE, super::WHOLE),
            None if ranks > 1 => (budget::PART_BYTES_PER_OWNED_SPHERE, super::on_ranks::RANK_ZERO_HOLDS),
            None => (budget::PACK_BYTES_PER_SPHERE, super::WHOLE),
        };
        // At real sizes the sample's size sets the count; a refusal says
        // which way to change it, or, for such a resume, on how many ranks
        // it needs no whole world.
        let source = if cfg.real_sizes { REAL_SIZES_SOURCE.into() } else { args.particles_source() };
        let hint = match saved_on_other_ranks {
            Some(saved) => format!(
                "; resumed on {ranks} rank(s), rank 0 puts the whole world together from the checkpoint's pieces: \
                 resume on {saved} ranks as it was saved (`mpirun -n {saved}`), where each rank takes up its own piece"
            ),
            None if !cfg.real_sizes => String::new(),
            None if cfg.particles < MIN_GRAINS => {
                "; at real sizes a larger sample holds more: give a config with a larger `height_m` or `diameter_m`"
                    .into()
            }
            None => {
                "; at real sizes a smaller sample holds fewer: give a config with a smaller `height_m` or `diameter_m`"
                    .into()
            }
        };
        super::check_particle_count(&source, "ucs", cfg.particles, MIN_GRAINS, why, bytes, holding).map_err(
            |e| match e {
                CliError::Message(m) => CliError::Message(m + &hint),
                e => e,
            },
        )?;
        if crate::ranks::transport().is_some() && !args.resume {
            super::on_ranks::check_supported(&cfg.cementation)?;
        }
        Ok(cfg)
    }

    /// The grains' material and the platens' (the same without cohesion, so
    /// that no bond is made to a platen, and with `platen_friction` if given).
    pub fn materials(&self) -> [Material; 2] {
        let platen = Material {
            name: "platen".into(),
            friction: self.platen_friction.unwrap_or(self.material.friction),
            normal_cohesion_pa: 0.0,
            shear_cohesion_pa: 0.0,
            ..self.material.clone()
        };
        [self.material.clone(), platen]
    }
}

/// The run's output folder: `--out`, else `out/ucs-<preset>`.
fn out_folder(args: &CaseArgs, cfg: &UcsConfig) -> std::path::PathBuf {
    args.out_dir(&format!("ucs-{}", preset_name(cfg.case)))
}

/// Runs the case with `cfg` (from [`UcsConfig::of_args`]) and `law`.
pub fn run_with<L: NamedLaw>(args: &CaseArgs, cfg: UcsConfig, law: L) -> Result<UcsSummary, CliError> {
    let started = Instant::now();
    let out = out_folder(args, &cfg);
    // (1) Packing, unless resuming: on several ranks every rank grows its
    // part of the grains, and rank 0 gets the packing; then they part ways
    // (the others follow rank 0's orders from here on, so on rank 0 no
    // packing means a resumed run).
    let packed = match args.resume {
        true => None,
        false => claim_and_pack(args, &out, |ranks, quiet| pack_in_mould(&cfg, ranks, quiet))?,
    };
    // (2) On several ranks, the sample is built and cemented on them, each
    // rank its part (rank 0 holds no whole world); then they part ways.
    let built = match (crate::ranks::transport(), args.resume) {
        (Some(t), false) => Some(build_on_ranks(t, law.clone(), &cfg, packed.as_ref().map(|(p, _)| p))?),
        _ => None,
    };
    let (built, part) = built.map_or((None, None), |(built, part)| (Some(built), Some(part)));
    let part = crate::ranks::part_ways_with::<L>(part)?;
    if args.resume {
        claim_folder(args, &out)?;
    }

    // (2) On one rank, the cementation; unless resuming.
    let mut case = match (packed, built.zip(part)) {
        (None, _) => Run::resume(context(&cfg, args, &out)?)?,
        (Some(packed), Some((built, part))) => start_on_ranks(built, part, &cfg, args, &out, packed)?,
        (Some((packed, wall_time_s)), None) => prepare(law, &cfg, args, &out, packed, wall_time_s)?,
    };
    let (side, floor, top) = (case.state.side, case.state.floor, case.state.top);

    // (3) Remove the mould's side and lift the top away; the column stands under gravity.
    if case.begins_phase() {
        case.state.height_before_m = case.sphere_totals()?.top_m;
        let lifted_z_m = 2.0 * cfg.height_m + case.state.height_before_m;
        case.edit_walls(|world, _| {
            world.remove_wall(side);
            world.place_wall(top, horizontal_plane(lifted_z_m, -1.0));
        })?;
    }
    // A released pre-stressed column may jump off the floor, and in flight its
    // unbalanced force is small too: at rest means on the floor with its weight
    // carried, and balanced.
    let stand = StopCriteria { max_time_s: Some(cfg.run.stand_max_time_s), ..StopCriteria::default() };
    let weight = case.sphere_totals()?.mass_kg.value() * case.clock_and_walls().settings().gravity.norm();
    let (check_every, tolerance) = (cfg.run.check_every.max(1), cfg.run.unbalanced_force);
    let carried = |w: &World<L>| -w.walls()[floor].force.z / weight;
    case.phase(
        "stand",
        &stand,
        |live, _, s| {
            if live.clock_and_walls().step_count().is_multiple_of(check_every) {
                let on_floor = (0.9..1.1).contains(&carried(live.clock_and_walls()));
                let balanced = on_floor && live.figures()?.unbalanced_force_ratio < tolerance;
                s.checks_at_rest = if balanced { s.checks_at_rest + 1 } else { 0 };
            }
            Ok(s.checks_at_rest >= STAND_CHECKS)
        },
        |w, _| format!("floor {:.0}% of weight", 100.0 * carried(w)),
    )?;

    // (4) Compression: the top platen comes down at constant speed.
    let gap = cfg.run.platen_gap_diameters * case.state.mean_diameter_m;
    if case.begins_phase() {
        let height_after = case.sphere_totals()?.top_m;
        case.edit_walls(|world, s| {
            s.height_loss = (s.height_before_m - height_after) / s.height_before_m;
            s.speed_m_s = cfg.run.strain_rate_per_s * height_after;
            world.place_wall(top, horizontal_plane(height_after + gap, -1.0));
            world.set_wall_velocity(top, Vec3::new(0.0, 0.0, -s.speed_m_s));
        })?;
    }
    let speed = case.state.speed_m_s;
    let duration = 1.5 * cfg.run.max_strain / cfg.run.strain_rate_per_s + gap / speed;
    let compress =
        StopCriteria { max_time_s: Some(duration), check_every: cfg.run.check_every, ..StopCriteria::default() };
    case.phase(
        "compress",
        &compress,
        |live, rec, s| s.loading.observe(live, rec.breaks(), top, floor, &s.network),
        |_, s| s.loading.figure(),
    )?;
    let breaks = case.recorder.breaks().to_vec();
    let Finished { world, spheres, state, phases } = case.finish_spheres()?;
    let loading = &state.loading;
    let radii: Vec<f64> = spheres.iter().map(|s| s.radius_m).collect();
    let final_positions: Vec<Vec3> = spheres.iter().map(|s| s.position).collect();

    // Outputs and measurements.
    run_folder::will_write(&out, &["stress_strain.csv"])?;
    loading.write_csv(&out.join("stress_strain.csv"))?;
    let analysis = super::measure::ucs(
        &super::measure::UcsInputs {
            samples: &loading.samples,
            snapshots: &loading.snapshots,
            network: &state.network,
            radii: &radii,
            breaks: &breaks,
            sample_radius_m: 0.5 * cfg.diameter_m,
            final_positions: &final_positions,
        },
        &out,
    )?;
    let (tensile, shear) = count_breaks(&breaks);
    let summary = UcsSummary {
        case: cfg.case,
        law: cfg.law.kind.clone(),
        cementation_degree: cfg.cementation.degree,
        peak_stress_pa: analysis.peak_stress_pa,
        strain_at_peak: analysis.strain_at_peak,
        initial_modulus_pa: analysis.initial_modulus_pa,
        porosity: state.packing.porosity,
        scale_factor: state.packing.scale_factor,
        particles: spheres.iter().filter(|s| s.alive).count(),
        bonds_initial: state.bonds_initial,
        shear_forces_carried: state.shear_forces_carried,
        bonds_broken_tensile: tensile,
        bonds_broken_shear: shear,
        column_stands: state.height_loss < 0.01,
        height_loss: state.height_loss,
        failure_mode: analysis.failure_mode.clone(),
        steps: world.step_count(),
        wall_time_s: started.elapsed().as_secs_f64(),
        packing_wall_time_s: state.packing_wall_time_s,
        packing: state.packing.clone(),
        dt_s: world.settings().dt_s,
        platen_speed_m_s: speed,
        loading_stop: loading.stop.clone().unwrap_or_else(|| "time_cap".into()),
        phases,
        analysis,
        warnings: Vec::new(),
        provenance: provenance(args, cfg.seed),
        config: cfg,
    };
    let summary = UcsSummary { warnings: summary.warnings_of(), ..summary };
    run_folder::write_summary(&out, &summary)?;
    Ok(summary)
}

/// The case's state between phases, saved in checkpoints.
#[derive(Serialize, Deserialize)]
struct UcsState {
    /// Walls: the mould's side, the bottom and the top platen.
    side: usize,
    floor: usize,
    top: usize,
    packing: dem_packing::Summary,
    packing_wall_time_s: f64,
    mean_diameter_m: f64,
    bonds_initial: usize,
    #[serde(default)]
    shear_forces_carried: usize,
    /// What the crack maps draw.
    network: CrackNetwork,
    height_before_m: f64,
    height_loss: f64,
    speed_m_s: f64,
    checks_at_rest: u32,
    loading: Loading,
}

/// The mould of `cfg`.
fn mould(cfg: &UcsConfig) -> Result<Container, CliError> {
    Container::cylinder(cfg.diameter_m, cfg.height_m).map_err(|e| CliError::Message(e.to_string()))
}

/// (1) The packing in the mould (on `ranks` when given: collective, and
/// rank 0 gets it).
fn pack_in_mould(
    cfg: &UcsConfig,
    ranks: Option<&crate::ranks::Transport>,
    quiet: bool,
) -> Result<Option<dem_packing::PackResult>, CliError> {
    let mut spec = PackSpec::new(mould(cfg)?, cfg.psd.clone(), cfg.particles, cfg.porosity);
    if cfg.real_sizes {
        // The packer fills the mould with the count `count_real_sizes` found.
        spec.particles = None;
        spec.scale_sizes = false;
    }
    spec.seed = cfg.seed;
    pack_sample(spec, &cfg.material, cfg.packing_friction, "ucs", quiet, ranks)
}

/// The sample's world without grains, and where its parts are.
struct Mould {
    /// The grains' material.
    grain: u32,
    /// The walls: the mould's side, the floor (bottom platen), the top (top platen).
    walls: [usize; 3],
    /// Where the floor is.
    floor: WallShape,
}

/// The world of the case without its grains: the law, the grains' and the
/// platens' materials, the mould's side, the floor and the top.
fn frame<L: NamedLaw>(law: L, cfg: &UcsConfig) -> Result<(World<L>, Mould), CliError> {
    let settings =
        Settings { damping: cfg.run.damping, relative_velocity: cfg.run.relative_velocity, ..Settings::default() };
    let mut world = World::new(law, settings);
    let [grain, platen] = cfg.materials();
    let grain = world.add_material(grain)?;
    let platen_material = world.add_material(platen)?;
    let mut walls = mould(cfg)?.walls("mould", platen_material);
    walls[1].name = "bottom_platen".into();
    walls[2].name = "top_platen".into();
    let mut indices = [0; 3];
    for (index, wall) in indices.iter_mut().zip(walls) {
        *index = world.add_wall(wall)?;
    }
    let floor = world.walls()[indices[1]].shape;
    Ok((world, Mould { grain, walls: indices, floor }))
}

/// (2) The sample of `packed` in the mould, cemented: the run of the case
/// on one rank, from the packing made in `packing_wall_time_s` s.
fn prepare<L: NamedLaw>(
    law: L,
    cfg: &UcsConfig,
    args: &CaseArgs,
    out: &std::path::Path,
    packed: dem_packing::PackResult,
    packing_wall_time_s: f64,
) -> Result<Run<L, UcsState>, CliError> {
    save_packing(&packed, "ucs", out)?;
    let (mut world, mould) = frame(law, cfg)?;
    add_packing(&mut world, &packed.packing, mould.grain)?;
    world.set_time_step(cfg.run.dt_safety * world.p_wave_time_step_s());

    // (2) Cementation.
    let counts = cfg.cementation.cement(&mut world, cfg.seed, &packed.shear_forces)?;
    let (positions, radii) = (world.spheres().position(), world.spheres().radius());
    let network = CrackNetwork::of(positions, radii, &world.bonded_sphere_pairs(&|_| true), 0.5 * cfg.diameter_m)?;
    let state = UcsState::new(cfg, &mould, packed, packing_wall_time_s, counts, network);
    Run::start(world, recorder_settings(cfg), state, context(cfg, args, out)?)
}

/// (2) On several ranks, what rank 0 keeps of the sample they built and
/// cemented ([`build_on_ranks`]); the others keep only their parts.
struct BuiltOnRanks<L: ContactLaw> {
    /// The world without grains, its time step set.
    frame: World<L>,
    mould: Mould,
    /// The bonds made and the shear forces carried.
    counts: (usize, usize),
    /// The pairs holding a bond (on rank 0; `None` elsewhere).
    bonded_pairs: Option<Vec<[u32; 2]>>,
}

/// Builds and cements the sample of `packing` (rank 0's; `None`
/// elsewhere) on the ranks of `t` (collective, [`super::on_ranks`]):
/// what rank 0 keeps of it, and this rank's part.
fn build_on_ranks<L: NamedLaw>(
    t: &'static crate::ranks::Transport,
    law: L,
    cfg: &UcsConfig,
    packing: Option<&dem_packing::PackResult>,
) -> Result<(BuiltOnRanks<L>, crate::ranks::Part<L>), CliError> {
    let (mut frame, mould) = frame(law, cfg)?;
    let (cementation, dt_safety) = (&cfg.cementation, cfg.run.dt_safety);
    let cemented = build_and_cement(t, &frame, packing, mould.grain, cementation, cfg.seed, dt_safety)?;
    let Cemented { part, dt_s, bonds, shear_forces_carried, bonded_pairs } = cemented;
    frame.set_time_step(dt_s);
    Ok((BuiltOnRanks { frame, mould, counts: (bonds, shear_forces_carried), bonded_pairs }, part))
}

/// (2) The run of the case on rank 0 of several, from the sample `built`
/// on the ranks (this rank's `part`) of the packing `packed` (made in the
/// seconds it gives); rank 0 holds no whole world.
fn start_on_ranks<L: NamedLaw>(
    built: BuiltOnRanks<L>,
    part: crate::ranks::Part<L>,
    cfg: &UcsConfig,
    args: &CaseArgs,
    out: &std::path::Path,
    (packed, packing_wall_time_s): (dem_packing::PackResult, f64),
) -> Result<Run<L, UcsState>, CliError> {
    save_packing(&packed, "ucs", out)?;
    let bonded_pairs = built.bonded_pairs.ok_or_else(|| CliError::Ranks("rank 0 got no bonds".into()))?;
    let (positions, radii) = (&packed.packing.positions, &packed.packing.radii);
    let network = CrackNetwork::of(positions, radii, &bonded_pairs, 0.5 * cfg.diameter_m)?;
    let state = UcsState::new(cfg, &built.mould, packed, packing_wall_time_s, built.counts, network);
    let root = crate::ranks::Root::from_part(part);
    Run::start_on_ranks(built.frame, root, recorder_settings(cfg), state, context(cfg, args, out)?)
}

/// What the case records: frames with their contacts, the series, the final state.
fn recorder_settings(cfg: &UcsConfig) -> RecorderSettings {
    RecorderSettings {
        vtk_every_s: Some(cfg.run.vtk_every_s),
        series_every_s: cfg.run.series_every_s,
        contacts_in_vtk: true,
        final_state: true,
        sample: None,
    }
}

impl UcsState {
    /// The state of a sample just cemented in `mould`, from the packing
    /// `packed` made in `packing_wall_time_s` s, with the (bonds, shear
    /// forces carried) `counts` of its cementation and its crack maps' `network`.
    fn new(
        cfg: &UcsConfig,
        mould: &Mould,
        packed: dem_packing::PackResult,
        packing_wall_time_s: f64,
        (bonds_initial, shear_forces_carried): (usize, usize),
        network: CrackNetwork,
    ) -> Self {
        let [side, floor, top] = mould.walls;
        let area = PI * cfg.diameter_m * cfg.diameter_m / 4.0;
        UcsState {
            side,
            floor,
            top,
            mean_diameter_m: packed.summary.sizes.d_mean_m,
            packing: packed.summary,
            packing_wall_time_s,
            bonds_initial,
            shear_forces_carried,
            network,
            height_before_m: 0.0,
            height_loss: 0.0,
            speed_m_s: 0.0,
            checks_at_rest: 0,
            loading: Loading::new(&cfg.run, area, mould.floor),
        }
    }
}

/// A horizontal plane at height `z_m`, its normal pointing up (`sign` = 1) or down (−1).
fn horizontal_plane(z_m: f64, sign: f64) -> WallShape {
    WallShape::Plane { point: Vec3::new(0.0, 0.0, z_m), normal: Vec3::z() * sign, bounds: None }
}

/// (tensile, shear) counts of the breaks of bonds between grains, as the
/// paper reports them. The platens are not cemented (their material has no
/// cohesion and only grain pairs are bonded), so no bond to a wall can
/// break; one would not be counted.
fn count_breaks(events: &[BreakEvent]) -> (usize, usize) {
    let grains = || events.iter().filter(|e| e.sphere_ids().is_some());
    let tensile = grains().filter(|e| e.mode == BreakMode::Tensile).count();
    (tensile, grains().count() - tensile)
}

/// The loading phase's bookkeeping: strain from the first touch, stress
/// from the platen forces, samples, snapshots and the end condition.
#[derive(Serialize, Deserialize)]
struct Loading {
    run: UcsRunConfig,
    area_m2: f64,
    floor_z_m: f64,
    contact_z_m: Option<f64>,
    height0_m: f64,
    samples: Vec<Sample>,
    snapshots: Vec<Snapshot>,
    next_sample: f64,
    next_snapshot: f64,
    recent: std::collections::VecDeque<f64>,
    peak_smoothed_pa: f64,
    peak_strain: f64,
    stop: Option<String>,
    last_figure: (f64, f64),
}

/// Samples averaged for the end condition (the raw stress is noisy).
const SMOOTHING_SAMPLES: usize = 5;

impl Loading {
    fn new(run: &UcsRunConfig, area_m2: f64, floor: WallShape) -> Self {
        let floor_z_m = match floor {
            WallShape::Plane { point, .. } => point.z,
            WallShape::Cylinder { z_min_m, .. } => z_min_m,
        };
        Loading {
            run: run.clone(),
            area_m2,
            floor_z_m,
            contact_z_m: None,
            height0_m: 0.0,
            samples: Vec::new(),
            snapshots: Vec::new(),
            next_sample: 0.0,
            next_snapshot: 0.0,
            recent: Default::default(),
            peak_smoothed_pa: 0.0,
            peak_strain: 0.0,
            stop: None,
            last_figure: (0.0, 0.0),
        }
    }

    /// Takes the state after a step; true when the loading should end.
    fn observe<L: NamedLaw>(
        &mut self,
        live: &mut Live<'_, L>,
        breaks: &[BreakEvent],
        top: usize,
        floor: usize,
        network: &CrackNetwork,
    ) -> Result<bool, CliError> {
        let w = live.clock_and_walls();
        let top_force = w.walls()[top].force.z;
        let bottom_force = -w.walls()[floor].force.z;
        let platen_z = match w.walls()[top].shape {
            WallShape::Plane { point, .. } => point.z,
            WallShape::Cylinder { z_max_m, .. } => z_max_m,
        };
        let contact_z = match self.contact_z_m {
            Some(z) => z,
            None if top_force > 0.0 => {
                self.contact_z_m = Some(platen_z);
                self.height0_m = platen_z - self.floor_z_m;
                platen_z
            }
            None => return Ok(false),
        };
        let strain = (contact_z - platen_z) / self.height0_m;
        let stress = 0.5 * (top_force + bottom_force) / self.area_m2;
        self.last_figure = (strain, stress);
        if strain >= self.next_snapshot {
            self.snapshot(strain, network.centres_of(&live.positions()?));
            self.next_snapshot += self.run.snapshot_every_strain;
        }
        if strain < self.next_sample {
            return Ok(false);
        }
        self.next_sample += self.run.sample_every_strain;
        let (tensile, shear) = count_breaks(breaks);
        self.samples.push(Sample {
            strain,
            stress_pa: stress,
            broken_tensile: tensile,
            broken_shear: shear,
            mean_contact_force_n: live.figures()?.mean_contact_force_n,
        });
        self.recent.push_back(stress);
        if self.recent.len() > SMOOTHING_SAMPLES {
            self.recent.pop_front();
        }
        let smoothed = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
        if smoothed > self.peak_smoothed_pa {
            self.peak_smoothed_pa = smoothed;
            self.peak_strain = strain;
        }
        let past_peak = strain > self.run.min_strain_for_stop
            && strain > self.peak_strain + SMOOTHING_SAMPLES as f64 * self.run.sample_every_strain;
        if past_peak && smoothed < self.run.stop_fraction_of_peak * self.peak_smoothed_pa {
            self.stop = Some("post_peak_drop".into());
        } else if strain >= self.run.max_strain {
            self.stop = Some("max_strain".into());
        }
        let stopped = self.stop.is_some();
        if stopped && self.snapshots.last().is_none_or(|s| s.strain < strain) {
            // The end of the loading is the last crack map.
            self.snapshot(strain, network.centres_of(&live.positions()?));
        }
        Ok(stopped)
    }

    /// Keeps `positions` (of the crack maps' grains) at `strain`.
    fn snapshot(&mut self, strain: f64, positions: Vec<Vec3>) {
        self.snapshots.push(Snapshot { strain, positions });
    }

    fn figure(&self) -> String {
        let (strain, stress) = self.last_figure;
        if self.contact_z_m.is_none() {
            return "platen approaching".into();
        }
        format!("ε {:.2}%, σ {:.1} kPa, peak {:.1}", 100.0 * strain, stress / 1e3, self.peak_smoothed_pa / 1e3)
    }

    /// stress_strain.csv: strain, stress_pa, broken_tensile, broken_shear, broken_total, mean_contact_force_n.
    fn write_csv(&self, path: &std::path::Path) -> Result<(), CliError> {
        let header = ["strain", "stress_pa", "broken_tensile", "broken_shear", "broken_total", "mean_contact_force_n"];
        let rows = self.samples.iter().map(|s| {
            [
                s.strain,
                s.stress_pa,
                s.broken_tensile as f64,
                s.broken_shear as f64,
                (s.broken_tensile + s.broken_shear) as f64,
                s.mean_contact_force_n,
            ]
        });
        dem_core::output::write_csv(path, &header, rows)?;
        Ok(())
    }
}

/// The preset a config file names with its `case` key, if any.
fn file_preset(path: &std::path::Path) -> Result<Option<UcsPreset>, CliError> {
    let (_, table) = super::config::read_table(path)?;
    match table.get("case") {
        None => Ok(None),
        Some(v) => v
            .clone()
            .try_into()
            .map(Some)
            .map_err(|e: toml::de::Error| CliError::Message(format!("{}: case: {}", path.display(), e.message()))),
    }
}

fn preset_name(p: UcsPreset) -> &'static str {
    match p {
        UcsPreset::Jawad => "jawad",
        UcsPreset::Porter => "porter",
        UcsPreset::PorterSwapped => "porter-swapped",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_presets_read_back_unchanged() {
        for preset in [UcsPreset::Jawad, UcsPreset::Porter, UcsPreset::PorterSwapped] {
            let config = UcsConfig::preset(preset);
            let text = super::super::config::to_toml(&config).unwrap();
            let back: UcsConfig = toml::from_str(&text).unwrap();
            assert_eq!(back, config);
        }
    }

    #[test]
    fn real_sizes_fill_the_mould_with_grains_of_the_distributions_own_size() {
        // A 1 mm cylinder at porosity 0.40: (1 − 0.40)·(π/4)·(1e-3)³ m³ of
        // solid in spheres of 0.1 mm, π/6·(1e-4)³ m³ each: 900 grains.
        let mut cfg = UcsConfig {
            real_sizes: true,
            diameter_m: 1e-3,
            height_m: 1e-3,
            porosity: 0.40,
            ..UcsConfig::preset(UcsPreset::Jawad)
        };
        cfg.count_real_sizes(None).unwrap();
        let expected = 0.6 * (PI / 4.0) * 1e-9 / (PI / 6.0 * 1e-12);
        assert_eq!(cfg.particles as f64, expected.round());
        let packed = pack_in_mould(&cfg, None, true).unwrap().unwrap();
        assert_eq!(packed.packing.radii.len(), cfg.particles);
        assert!(packed.packing.radii.iter().all(|&r| r == 0.5e-4), "sizes not kept");
        assert_eq!(packed.summary.scale_factor, 1.0);
        assert!((packed.summary.porosity - 0.40).abs() < 0.01, "porosity {}", packed.summary.porosity);
        // Without real sizes, half that count is scaled to fill the same
        // mould: every radius by 2^(1/3).
        let scaled = UcsConfig { real_sizes: false, particles: 450, ..cfg };
        let packed = pack_in_mould(&scaled, None, true).unwrap().unwrap();
        let ratio = packed.packing.radii[0] / 0.5e-4;
        assert!((ratio - 2f64.cbrt()).abs() < 1e-9, "scaled by {ratio}");
    }

    #[test]
    fn porter_packs_with_friction_and_bonds_without_force() {
        for preset in [UcsPreset::Porter, UcsPreset::PorterSwapped] {
            let c = UcsConfig::preset(preset);
            assert_eq!(c.packing_friction, c.material.friction);
            assert!(c.cementation.stress_free);
        }
        let j = UcsConfig::preset(UcsPreset::Jawad);
        assert_eq!(j.packing_friction, 0.0);
        assert!(!j.cementation.stress_free);
    }

    #[test]
    fn swapped_porter_swaps_only_the_cohesions() {
        let (p, s) = (UcsConfig::preset(UcsPreset::Porter), UcsConfig::preset(UcsPreset::PorterSwapped));
        assert_eq!(p.material.normal_cohesion_pa, s.material.shear_cohesion_pa);
        assert_eq!(p.material.shear_cohesion_pa, s.material.normal_cohesion_pa);
        assert_eq!(p.material.young_pa, s.material.young_pa);
        assert_eq!((p.material.normal_cohesion_pa, p.material.shear_cohesion_pa), (25e6, 6e3));
    }
}
