//! Case 2, `dem heap`: 5000 spheres of 2 mm, a fraction of them clumped as
//! triads, fill a 40 × 40 mm pan 60 mm high; the four walls are removed at
//! once and the grains slump into a heap whose axisymmetric profile h(r) is
//! measured (paper section 4.2; `cases.md` case 2).

use super::config::{at_line, load, positive, within};
use super::phase::{claim_folder, provenance, CaseConfig};
use super::setup::{
    check_material, flow_materials, flow_world, glass_beads, settle_then_release, RunConfig, RunTotals,
};
use super::CaseArgs;
use crate::budget;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use dem_contact::law::NamedLaw;
use dem_contact::{Material, Vec3};
use dem_core::wall::Rectangle;
use dem_core::{Wall, WallShape};
use dem_packing::cloud::{cloud, CloudOptions};
use dem_packing::triad::split_into_bodies;
use dem_packing::Container;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Fewest spheres of a heap run: a heap of 200 has a slope to fit
/// (measured: with 100 or fewer it had none).
const MIN_SPHERES: usize = 200;

/// The whole config of the heap case; every key has the default of `cases.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeapConfig {
    /// Random seed of the cloud and of the choice of triads.
    pub seed: u64,
    /// Number of spheres (triad members counted one by one).
    pub particles: usize,
    /// Sphere diameter, m.
    pub diameter_m: f64,
    /// Fraction of the spheres that belong to triads, in [0, 1].
    pub triad_fraction: f64,
    /// Grain material (as case 1).
    pub material: Material,
    /// The contact law and its own table (default: cohesive-frictional).
    pub law: crate::law_choice::LawChoice,
    /// Grain–wall and grain–floor friction angle, degrees (as case 1).
    pub wall_friction_angle_deg: f64,
    /// Side of the square pan, m.
    pub pan_side_m: f64,
    /// Height of the pan, m.
    pub pan_height_m: f64,
    /// Height of the region the loose cloud is placed in (the walls reach it), m.
    pub fill_height_m: f64,
    /// Time stepping and stop criteria.
    pub run: RunConfig,
    /// Radial bin width of the profile, in diameters.
    pub bin_width_diameters: f64,
}

impl Default for HeapConfig {
    fn default() -> Self {
        HeapConfig {
            seed: 1,
            particles: 5000,
            diameter_m: 0.002,
            triad_fraction: 1.0,
            material: Material { name: "grain".into(), ..glass_beads() },
            law: Default::default(),
            wall_friction_angle_deg: 22.0,
            pan_side_m: 0.04,
            pan_height_m: 0.06,
            fill_height_m: 0.12,
            run: RunConfig::default(),
            bin_width_diameters: 1.0,
        }
    }
}

impl CaseConfig for HeapConfig {
    fn seed(&self) -> u64 {
        self.seed
    }
}

impl HeapConfig {
    /// Applies the command-line overrides; a different number of spheres
    /// scales the pan by (N/N0)^(1/3).
    pub fn apply(&mut self, args: &CaseArgs, triad_fraction: Option<f64>) -> Result<(), CliError> {
        if let Some(seed) = args.seed {
            self.seed = seed;
        }
        if let Some(f) = triad_fraction {
            if !(0.0..=1.0).contains(&f) {
                return Err(CliError::Message(format!(
                    "--triad-fraction = {f}: must be in [0, 1] (the fraction of the spheres in triads)"
                )));
            }
            self.triad_fraction = f;
        }
        if let Some(n) = args.particles.or(args.quick.then_some(900)) {
            super::check_base_count(args, self.particles)?;
            let scale = (n as f64 / self.particles as f64).cbrt();
            self.pan_side_m *= scale;
            self.pan_height_m *= scale;
            self.fill_height_m *= scale;
            self.particles = n;
        }
        if args.quick {
            self.run.shorten_for_quick(1.0);
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), CliError> {
        positive("diameter_m", self.diameter_m)?;
        check_material(&self.material)?;
        positive("pan_side_m", self.pan_side_m)?;
        positive("pan_height_m", self.pan_height_m)?;
        positive("fill_height_m", self.fill_height_m)?;
        positive("bin_width_diameters", self.bin_width_diameters)?;
        self.run.validate()?;
        within("triad_fraction", self.triad_fraction, 0.0, 1.0)?;
        within("wall_friction_angle_deg", self.wall_friction_angle_deg, 0.0, 89.0)
    }
}

/// `summary.json` of the heap case.
#[derive(Debug, Serialize)]
pub struct HeapSummary {
    /// Fraction of spheres in triads.
    pub triad_fraction: f64,
    /// Height H of the heap, m.
    pub heap_height_m: f64,
    /// Base radius R_b (where h falls below one diameter), m.
    pub base_radius_m: f64,
    /// Cone slope angle (line fit between 15% and 85% of H), degrees.
    pub slope_angle_deg: f64,
    /// Exponent n of h(r) = H(1 − (r/R)^n) (n = 1: a cone).
    pub profile_exponent: f64,
    /// R² of that fit.
    pub profile_r2: f64,
    /// Spheres.
    pub particles: usize,
    /// Triads.
    pub clumps: usize,
    /// Steps, times and phases of the run.
    #[serde(flatten)]
    pub run: RunTotals,
    /// The profile fit.
    pub fit: super::measure::HeapFit,
    /// What to know before trusting the figures (see [`crate::report`]).
    pub warnings: Vec<String>,
    /// The config used.
    pub config: HeapConfig,
    /// Where the result came from.
    pub provenance: Provenance,
}

impl HeapSummary {
    fn warnings_of(fit: &super::measure::HeapFit, run: &RunTotals) -> Vec<String> {
        let mut warnings = report::fit_warnings("cone line (15–85 % of H)", fit.cone_r2, fit.cone_points);
        match &fit.fit_error {
            Some(e) => warnings.push(format!("profile H(1 − (r/R)^n): not fitted ({e})")),
            None => warnings.extend(report::fit_warnings(
                "profile H(1 − (r/R)^n)",
                fit.r2,
                report::FEW_POINTS, // the curve fit refuses too few points itself
            )),
        }
        if !fit.base_reached {
            warnings.push("the profile never fell below one diameter: the base radius is not defined".into());
        }
        warnings.extend(report::time_cap_warnings(&run.phases));
        warnings
    }
}

impl Report for HeapSummary {
    fn headline(&self) -> Vec<String> {
        vec![
            format!(
                "heap height {:.1} mm, base radius {:.1} mm, cone angle {:.1}°",
                1e3 * self.heap_height_m,
                1e3 * self.base_radius_m,
                self.slope_angle_deg
            ),
            format!(
                "profile exponent n = {:.2} (R² {:.3}; n = 1 is a cone), triad fraction {:.2}, {} triads",
                self.profile_exponent, self.profile_r2, self.triad_fraction, self.clumps
            ),
            self.run.headline(),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

impl HeapConfig {
    /// The config of `args` and `--triad-fraction` (defaults, the config
    /// file, the options), checked.
    pub fn of_args(args: &CaseArgs, triad_fraction: Option<f64>) -> Result<Self, CliError> {
        let mut cfg: HeapConfig = load(args.config.as_deref())?;
        cfg.apply(args, triad_fraction)?;
        let why = "fewer make a heap a few spheres high, too low for its slope to be fitted";
        super::check_particle_count(
            &args.particles_source(),
            "heap",
            cfg.particles,
            MIN_SPHERES,
            why,
            budget::STEP_LOOP_BYTES_PER_SPHERE,
            super::WHOLE,
        )?;
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        Ok(cfg)
    }

    /// The grains' and the walls' materials.
    pub fn materials(&self) -> [Material; 2] {
        flow_materials(&self.material, "wall", self.wall_friction_angle_deg)
    }
}

/// Runs the case with `cfg` (from [`HeapConfig::of_args`]) and `law`.
pub fn run_with<L: NamedLaw>(args: &CaseArgs, cfg: HeapConfig, law: L) -> Result<HeapSummary, CliError> {
    let started = Instant::now();
    let out = args.out_dir("heap");
    crate::ranks::part_ways::<L>()?;
    claim_folder(args, &out)?;
    let (side, height) = (cfg.pan_side_m, cfg.fill_height_m.max(cfg.pan_height_m));

    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let diameters = vec![cfg.diameter_m; cfg.particles];
    let bodies = split_into_bodies(&diameters, cfg.triad_fraction, &mut rng)
        .map_err(|e| CliError::Message(format!("heap: {e}")))?;
    let pan = Container::Box { min: [0.0; 3], max: [side, side, height] };
    let packing = cloud(&pan, &bodies, &mut rng, &CloudOptions::default())
        .map_err(|e| CliError::Message(format!("heap: cannot place the grains in the pan: {e}")))?;

    let (mut world, wall_material) = flow_world(law, cfg.materials(), &cfg.run, &packing)?;
    let floor = WallShape::Plane { point: Vec3::new(0.5 * side, 0.5 * side, 0.0), normal: Vec3::z(), bounds: None };
    world.add_wall(Wall::new("floor", floor, wall_material))?;
    let mut sides = Vec::new();
    for (name, axis, at, sign) in
        [("x0", 0, 0.0, 1.0), ("x1", 0, side, -1.0), ("y0", 1, 0.0, 1.0), ("y1", 1, side, -1.0)]
    {
        let mut point = Vec3::new(0.5 * side, 0.5 * side, 0.5 * height);
        point[axis] = at;
        let along = Vec3::ith(1 - axis, 1.0);
        let bounds = Some(Rectangle { axis_u: along, axis_v: Vec3::z(), half_size_m: [0.5 * side, 0.5 * height] });
        let shape = WallShape::Plane { point, normal: Vec3::ith(axis, sign), bounds };
        sides.push(world.add_wall(Wall::new(&format!("side_{name}"), shape, wall_material))?);
    }

    let (world, phases) = settle_then_release(world, &cfg, &cfg.run, &sides, "slump", args, &out)?;

    let fit = super::measure::heap(
        &world,
        cfg.bin_width_diameters * cfg.diameter_m,
        cfg.diameter_m,
        cfg.triad_fraction,
        &out,
    )?;
    let run = RunTotals::of(&world, started, phases);
    let summary = HeapSummary {
        triad_fraction: cfg.triad_fraction,
        heap_height_m: fit.height_m,
        base_radius_m: fit.base_radius_m,
        slope_angle_deg: fit.slope_angle_deg,
        profile_exponent: fit.exponent,
        profile_r2: fit.r2,
        particles: world.spheres().alive_count(),
        clumps: world.clumps().len(),
        warnings: HeapSummary::warnings_of(&fit, &run),
        run,
        fit,
        provenance: provenance(args, cfg.seed),
        config: cfg,
    };
    run_folder::write_summary(&out, &summary)?;
    Ok(summary)
}
