//! Case 1, `dem repose`: 2000 glass beads of 2 mm in an 80 × 8 mm pan,
//! 40 mm high; the two short walls are removed and the beads flow into a
//! pile whose flanks give the angle of repose (paper section 4.1, Table 1;
//! `cases.md` case 1).

use super::config::{at_line, load, positive, within};
use super::phase::{claim_folder, provenance, CaseConfig};
use super::setup::{
    check_material, flow_materials, flow_world, glass_beads, settle_then_release, top_height, RunConfig, RunTotals,
};
use super::CaseArgs;
use crate::budget;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Material, Vec3};
use dem_core::wall::Rectangle;
use dem_core::{Wall, WallShape, World};
use dem_packing::cloud::{cloud, CloudOptions};
use dem_packing::{Body, Container};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Fewest beads of a repose run: a pile of 200 has both flanks (measured:
/// with 100 or fewer one flank or both had no fit).
const MIN_BEADS: usize = 200;

/// The whole config of the repose case; every key has the default of `cases.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReposeConfig {
    /// Random seed of the initial cloud.
    pub seed: u64,
    /// Number of beads.
    pub particles: usize,
    /// Bead diameter, m.
    pub diameter_m: f64,
    /// Bead material (Table 1).
    pub material: Material,
    /// The contact law and its own table (default: cohesive-frictional).
    pub law: crate::law_choice::LawChoice,
    /// Bead–wall friction angle, degrees (Table 1's "friction angle 22°").
    pub wall_friction_angle_deg: f64,
    /// The pan and the floor.
    pub pan: PanConfig,
    /// Time stepping and stop criteria.
    pub run: RunConfig,
    /// The surface-profile measurement.
    pub measure: MeasureConfig,
}

/// Geometry of the pan (interior x ∈ [0, length], y ∈ [0, thickness]) and floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PanConfig {
    /// Length along x between the two short walls, m.
    pub length_m: f64,
    /// Slot thickness along y between the two long walls, m.
    pub thickness_m: f64,
    /// Height of the pan, m (the fill region may be taller).
    pub height_m: f64,
    /// Height of the region the loose cloud is placed in, m.
    pub fill_height_m: f64,
    /// The floor and the long walls span x ∈ [floor_x_min, floor_x_max], m.
    pub floor_x_min_m: f64,
    /// See `floor_x_min_m`.
    pub floor_x_max_m: f64,
}

/// How the free surface is measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeasureConfig {
    /// Bin width along x, in bead diameters.
    pub bin_width_diameters: f64,
    /// Lower end of the fitted band, as a fraction of the pile height.
    pub fit_low: f64,
    /// Upper end of the fitted band.
    pub fit_high: f64,
}

impl Default for ReposeConfig {
    fn default() -> Self {
        ReposeConfig {
            seed: 1,
            particles: 2000,
            diameter_m: 0.002,
            material: glass_beads(),
            law: Default::default(),
            wall_friction_angle_deg: 22.0,
            pan: PanConfig::default(),
            run: RunConfig::default(),
            measure: MeasureConfig::default(),
        }
    }
}

impl CaseConfig for ReposeConfig {
    fn seed(&self) -> u64 {
        self.seed
    }
}

impl Default for PanConfig {
    fn default() -> Self {
        PanConfig {
            length_m: 0.08,
            thickness_m: 0.008,
            height_m: 0.04,
            fill_height_m: 0.08,
            floor_x_min_m: -0.12,
            floor_x_max_m: 0.20,
        }
    }
}

impl Default for MeasureConfig {
    fn default() -> Self {
        MeasureConfig { bin_width_diameters: 1.0, fit_low: 0.15, fit_high: 0.85 }
    }
}

impl ReposeConfig {
    /// Applies the command-line overrides. A different number of beads
    /// scales the pan's length, height and floor by sqrt(N/N0), so the pile
    /// keeps its shape in the slot (whose thickness is kept).
    pub fn apply(&mut self, args: &CaseArgs) -> Result<(), CliError> {
        if let Some(seed) = args.seed {
            self.seed = seed;
        }
        let particles = args.particles.or(args.quick.then_some(1000));
        if let Some(n) = particles {
            super::check_base_count(args, self.particles)?;
            let scale = (n as f64 / self.particles as f64).sqrt();
            let p = &mut self.pan;
            p.length_m *= scale;
            p.height_m *= scale;
            p.fill_height_m *= scale;
            p.floor_x_min_m *= scale;
            p.floor_x_max_m *= scale;
            self.particles = n;
        }
        if args.quick {
            self.run.shorten_for_quick(1.5);
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), CliError> {
        positive("diameter_m", self.diameter_m)?;
        check_material(&self.material)?;
        positive("pan.length_m", self.pan.length_m)?;
        positive("pan.thickness_m", self.pan.thickness_m)?;
        positive("pan.fill_height_m", self.pan.fill_height_m)?;
        self.run.validate()?;
        within("measure.fit_low", self.measure.fit_low, 0.0, 1.0)?;
        within("measure.fit_high", self.measure.fit_high, self.measure.fit_low, 1.0)?;
        within("wall_friction_angle_deg", self.wall_friction_angle_deg, 0.0, 89.0)?;
        if self.pan.floor_x_min_m > 0.0 || self.pan.floor_x_max_m < self.pan.length_m {
            return Err(CliError::Message(
                "config: pan.floor_x_min_m/floor_x_max_m: the floor must extend under the whole pan".into(),
            ));
        }
        Ok(())
    }
}

/// The indices of the walls of the pan.
struct PanWalls {
    short: [usize; 2],
}

fn build_pan<L: ContactLaw>(
    world: &mut World<L>,
    cfg: &ReposeConfig,
    wall_material: u32,
) -> Result<PanWalls, CliError> {
    let p = &cfg.pan;
    let span_x = p.floor_x_max_m - p.floor_x_min_m;
    let center_x = 0.5 * (p.floor_x_max_m + p.floor_x_min_m);
    let height = p.fill_height_m.max(p.height_m);
    let rect = |u: Vec3, v: Vec3, hu: f64, hv: f64| Some(Rectangle { axis_u: u, axis_v: v, half_size_m: [hu, hv] });
    let plane = |name: &str, point: Vec3, normal: Vec3, bounds| {
        Wall::new(name, WallShape::Plane { point, normal, bounds }, wall_material)
    };
    world.add_wall(plane(
        "floor",
        Vec3::new(center_x, 0.5 * p.thickness_m, 0.0),
        Vec3::z(),
        rect(Vec3::x(), Vec3::y(), 0.5 * span_x, 0.5 * p.thickness_m),
    ))?;
    for (name, y, ny) in [("side_y0", 0.0, 1.0), ("side_y1", p.thickness_m, -1.0)] {
        world.add_wall(plane(
            name,
            Vec3::new(center_x, y, 0.5 * height),
            Vec3::new(0.0, ny, 0.0),
            rect(Vec3::x(), Vec3::z(), 0.5 * span_x, 0.5 * height),
        ))?;
    }
    let mut short = [0; 2];
    for (k, (name, x, nx)) in [("short_x0", 0.0, 1.0), ("short_x1", p.length_m, -1.0)].into_iter().enumerate() {
        short[k] = world.add_wall(plane(
            name,
            Vec3::new(x, 0.5 * p.thickness_m, 0.5 * height),
            Vec3::new(nx, 0.0, 0.0),
            rect(Vec3::y(), Vec3::z(), 0.5 * p.thickness_m, 0.5 * height),
        ))?;
    }
    Ok(PanWalls { short })
}

/// `summary.json` of the repose case.
#[derive(Debug, Serialize)]
pub struct ReposeSummary {
    /// Mean of the two flank angles, degrees.
    pub angle_of_repose_deg: f64,
    /// Left flank angle, degrees.
    pub angle_left_deg: f64,
    /// Right flank angle, degrees.
    pub angle_right_deg: f64,
    /// Height of the pile, m.
    pub pile_height_m: f64,
    /// Beads at the start.
    pub particles: usize,
    /// Beads still on the floor at the end.
    pub particles_remaining: usize,
    /// Steps, times and phases of the run.
    #[serde(flatten)]
    pub run: RunTotals,
    /// Reference: experiment and the paper's simulation (Zhou et al.).
    pub reference_angle_deg: f64,
    /// Fit details of the left and right flanks.
    pub fit: super::measure::PileFit,
    /// What to know before trusting the figures (see [`crate::report`]).
    pub warnings: Vec<String>,
    /// The config used.
    pub config: ReposeConfig,
    /// Where the result came from.
    pub provenance: Provenance,
}

impl ReposeSummary {
    fn warnings_of(fit: &super::measure::PileFit, run: &RunTotals) -> Vec<String> {
        let mut warnings = report::fit_warnings("left flank", fit.left_r2, fit.left_points);
        warnings.extend(report::fit_warnings("right flank", fit.right_r2, fit.right_points));
        warnings.extend(report::time_cap_warnings(&run.phases));
        warnings
    }
}

impl Report for ReposeSummary {
    fn headline(&self) -> Vec<String> {
        vec![
            format!(
                "angle of repose {:.1}° (left {:.1}°, right {:.1}°; paper {:.0}°)",
                self.angle_of_repose_deg, self.angle_left_deg, self.angle_right_deg, self.reference_angle_deg
            ),
            format!(
                "pile height {:.1} mm, {} of {} beads on the floor",
                1e3 * self.pile_height_m,
                self.particles_remaining,
                self.particles
            ),
            self.run.headline(),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

impl ReposeConfig {
    /// The config of `args` (defaults, the config file, the options), checked.
    pub fn of_args(args: &CaseArgs) -> Result<Self, CliError> {
        let mut cfg: ReposeConfig = load(args.config.as_deref())?;
        cfg.apply(args)?;
        let why = "fewer make a pile a few beads high, too low for its flanks to be fitted";
        super::check_particle_count(
            &args.particles_source(),
            "repose",
            cfg.particles,
            MIN_BEADS,
            why,
            budget::STEP_LOOP_BYTES_PER_SPHERE,
            super::WHOLE,
        )?;
        cfg.validate().map_err(|e| at_line(e, args.config.as_deref()))?;
        Ok(cfg)
    }

    /// The beads' and the walls' materials.
    pub fn materials(&self) -> [Material; 2] {
        flow_materials(&self.material, "glass_wall", self.wall_friction_angle_deg)
    }
}

/// Runs the case with `cfg` (from [`ReposeConfig::of_args`]) and `law`.
pub fn run_with<L: NamedLaw>(args: &CaseArgs, cfg: ReposeConfig, law: L) -> Result<ReposeSummary, CliError> {
    let started = Instant::now();
    let out = args.out_dir("repose");
    crate::ranks::part_ways::<L>()?;
    claim_folder(args, &out)?;
    let r = 0.5 * cfg.diameter_m;

    let fill = Container::Box { min: [0.0; 3], max: [cfg.pan.length_m, cfg.pan.thickness_m, cfg.pan.fill_height_m] };
    let bodies = vec![Body { radius_m: r, triad: false }; cfg.particles];
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let packing = cloud(&fill, &bodies, &mut rng, &CloudOptions::default()).map_err(|e| {
        CliError::Message(format!("repose: cannot place {} beads in the fill region: {e}", cfg.particles))
    })?;

    let (mut world, glass_wall) = flow_world(law, cfg.materials(), &cfg.run, &packing)?;
    let walls = build_pan(&mut world, &cfg, glass_wall)?;
    let margin = 2.0 * cfg.diameter_m;
    world.set_domain(Some([
        Vec3::new(cfg.pan.floor_x_min_m - margin, -margin, -margin),
        Vec3::new(cfg.pan.floor_x_max_m + margin, cfg.pan.thickness_m + margin, 10.0 * cfg.pan.fill_height_m),
    ]));

    let (world, phases) = settle_then_release(world, &cfg, &cfg.run, &walls.short, "flow", args, &out)?;

    let fit = super::measure::pile(
        &world,
        cfg.measure.bin_width_diameters * cfg.diameter_m,
        cfg.measure.fit_low,
        cfg.measure.fit_high,
        &out,
    )?;
    let pile_height = top_height(&world);
    let run = RunTotals::of(&world, started, phases);
    let summary = ReposeSummary {
        angle_of_repose_deg: fit.mean_deg,
        angle_left_deg: fit.left_deg,
        angle_right_deg: fit.right_deg,
        pile_height_m: pile_height,
        particles: cfg.particles,
        particles_remaining: world.spheres().alive_count(),
        warnings: ReposeSummary::warnings_of(&fit, &run),
        run,
        reference_angle_deg: 37.0,
        fit,
        provenance: provenance(args, cfg.seed),
        config: cfg,
    };
    run_folder::write_summary(&out, &summary)?;
    Ok(summary)
}
