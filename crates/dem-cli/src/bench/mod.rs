//! `dem bench`: the speed of the step loop on the settled bed of issue 5,
//! printed as one JSON line (docs/performance.md).

pub mod bed;
pub mod bed_file;
pub mod memory;
pub mod ranks;

use crate::error::CliError;
use clap::Args;
use dem_contact::law::CohesiveFrictional;
use dem_core::World;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `dem bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Number of spheres (radius 1 mm).
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true)]
    pub particles: usize,
    /// Steps timed after settling.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    pub steps: u64,
    /// Worker threads.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub threads: usize,
    /// Seed of the random cloud the bed settles from.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Settling ends when the unbalanced-force ratio falls below this...
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub settle_unbalanced_force: f64,
    /// ...or after this many steps.
    #[arg(long, default_value_t = 100_000, allow_negative_numbers = true)]
    pub settle_max_steps: u64,
    /// Make the bed of N/K² spheres and lay K × K copies of it side by side
    /// (a wider bed of the same depth): large beds without settling them whole.
    #[arg(long, value_name = "K", default_value_t = 1, allow_negative_numbers = true)]
    pub replicate: usize,
    /// Memory order of the spheres.
    #[arg(long, value_enum, default_value = "morton")]
    pub order: bed::Order,
    /// Untimed steps on the final bed before timing (contact histories form).
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub warmup_steps: u64,
    /// Start from this settled bed (CSV `x_m,y_m,z_m,radius_m`, as written by
    /// --bed-out) instead of making and settling one.
    #[arg(long, value_name = "FILE", conflicts_with = "copy_bed")]
    pub bed: Option<PathBuf>,
    /// With --replicate K: copy this settled bed of N/K² spheres (as written
    /// by --bed-out) instead of making and settling one.
    #[arg(long, value_name = "FILE")]
    pub copy_bed: Option<PathBuf>,
    /// Write the settled bed to this CSV (for the peer codes, bench/peers).
    #[arg(long, value_name = "FILE")]
    pub bed_out: Option<PathBuf>,
    /// No progress on the terminal.
    #[arg(long)]
    pub quiet: bool,
}

/// Shares of the timed steps' wall time, by stage.
#[derive(Debug, Serialize)]
pub struct StageShares {
    /// Broad-phase rebuilds.
    pub broad_phase: f64,
    /// Narrow phase and contact laws.
    pub contacts: f64,
    /// Force sums and integration.
    pub integration: f64,
    /// Everything else.
    pub other: f64,
}

/// The JSON line `dem bench` prints.
#[derive(Debug, Serialize)]
pub struct BenchReport {
    /// Always "dem".
    pub code: &'static str,
    /// Spheres in the bed.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Worker threads.
    pub threads: usize,
    /// particles × steps / wall time of the timed steps.
    pub particle_steps_per_s: f64,
    /// Wall time per particle-step, µs.
    pub us_per_particle_step: f64,
    /// Wall time of the timed steps, s.
    pub wall_time_s: f64,
    /// Sphere–sphere contacts at the end of the timed steps.
    pub contacts: usize,
    /// Sphere–wall contacts at the end of the timed steps.
    pub wall_contacts: usize,
    /// Candidate sphere–sphere pairs (contacts plus pairs within the skin).
    pub candidate_pairs: usize,
    /// Broad-phase rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Peak resident memory of the process, bytes (null where unknown).
    pub peak_rss_bytes: Option<u64>,
    /// Peak resident memory per particle, bytes.
    pub peak_rss_bytes_per_particle: Option<f64>,
    /// Time step, s.
    pub dt_s: f64,
    /// Box size, m ([L, L, 2L], or [K·L, K·L, 2L] with --replicate K).
    pub box_m: [f64; 3],
    /// Steps spent settling the bed (0 when it was read from --bed; those of
    /// the copies only with --copy-bed).
    pub settle_steps: u64,
    /// Memory order of the spheres.
    pub order: bed::Order,
    /// Copies of the settled bed side by side per axis (--replicate).
    pub replicate: usize,
    /// Unbalanced-force ratio when the timed steps began.
    pub settle_unbalanced_force: f64,
    /// Where the time of the timed steps went.
    pub stage_shares: StageShares,
    /// On several ranks (`mpirun -n P dem bench`): what each rank held and sent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ranks: Option<ranks::RankCounts>,
}

/// Runs `dem bench` on the current thread pool and returns its report.
pub fn run(args: &BenchArgs) -> Result<BenchReport, CliError> {
    if args.particles == 0 {
        return Err(CliError::Message("--particles = 0: the bed needs at least one sphere".into()));
    }
    if args.steps == 0 {
        return Err(CliError::Message("--steps = 0: nothing to time".into()));
    }
    let uf = args.settle_unbalanced_force;
    if !(uf.is_finite() && uf > 0.0) {
        return Err(CliError::Message(format!(
            "--settle-unbalanced-force = {uf}: must be a positive unbalanced-force ratio (e.g. 0.01)"
        )));
    }
    let copies = args.replicate;
    if copies == 0 || !copies.checked_mul(copies).is_some_and(|k2| args.particles.is_multiple_of(k2)) {
        return Err(CliError::Message(format!(
            "--replicate = {copies}: must be at least 1, with --particles ({}) a multiple of its square",
            args.particles
        )));
    }
    let need = crate::budget::Need {
        flag: "--particles",
        count: args.particles as u64,
        bytes_per_sphere: crate::budget::STEP_LOOP_BYTES_PER_SPHERE,
        what: "the bed",
    };
    crate::budget::check(&need).map_err(CliError::Message)?;
    let tile_count = args.particles / (copies * copies);
    let tile_side = bed::box_side_m(tile_count);
    let size = [copies as f64 * tile_side, copies as f64 * tile_side, 2.0 * tile_side];
    let (positions, mut settle_steps) = match (&args.bed, &args.copy_bed) {
        (Some(path), _) => (bed_file::read(path, args.particles, size)?, 0),
        (None, Some(path)) => (bed_file::read(path, tile_count, [tile_side, tile_side, 2.0 * tile_side])?, 0),
        (None, None) => settled_tile(args, tile_side)?,
    };
    let positions = if args.bed.is_none() && copies > 1 {
        // Without the walls between them the copies slump (the walls carried
        // part of each one's weight): settle the whole bed again.
        let mut wide = bed::world_from_positions(&bed::replicate(&positions, tile_side, copies), size, args.order);
        drop(positions);
        settle_steps += settle(args, &mut wide, "settling copies");
        bed::centres(&wide)
    } else {
        positions
    };
    let mut world = bed::world_from_positions(&positions, size, args.order);
    drop(positions); // not part of the engine's memory
    if let Some(path) = &args.bed_out {
        bed_file::write(path, &world)?;
    }
    match crate::ranks::transport() {
        None => {
            for _ in 0..args.warmup_steps {
                world.step();
            }
            let settle_unbalanced_force = world.unbalanced_force_ratio();
            world.reset_timings();
            let start = Instant::now();
            for _ in 0..args.steps {
                world.step();
            }
            let wall_time_s = start.elapsed().as_secs_f64();
            Ok(report(args, &world, size, wall_time_s, settle_steps, settle_unbalanced_force))
        }
        Some(transport) => {
            let settle_unbalanced_force = world.unbalanced_force_ratio();
            let (whole, wall_time_s, ranks) = ranks::time_steps(world, transport, args.warmup_steps, args.steps)?;
            let Some(whole) = whole else { return Err(CliError::Released(0)) };
            let mut report = report(args, &whole, size, wall_time_s, settle_steps, settle_unbalanced_force);
            report.ranks = Some(ranks);
            Ok(report)
        }
    }
}

fn settled_tile(args: &BenchArgs, side: f64) -> Result<(Vec<dem_contact::Vec3>, u64), CliError> {
    let n = args.particles / (args.replicate * args.replicate);
    let cloud = bed::random_cloud(n, args.seed).map_err(CliError::Message)?;
    let mut world = bed::world_from_positions(&cloud, [side, side, 2.0 * side], args.order);
    let steps = settle(args, &mut world, "settling");
    Ok((bed::centres(&world), steps))
}

/// Settles `world` as the arguments say, showing progress; returns the steps taken.
fn settle(args: &BenchArgs, world: &mut World<CohesiveFrictional>, phase: &str) -> u64 {
    let start = world.step_count();
    let bar = crate::progress::Progress::new(phase, args.quiet);
    bed::settle(world, args.settle_unbalanced_force, args.settle_max_steps, |w| {
        let message = format!("step {}, unbal. {:.3}", w.step_count() - start, w.unbalanced_force_ratio());
        bar.update((w.step_count() - start) as f64 / args.settle_max_steps as f64, message);
    });
    bar.finish();
    world.step_count() - start
}

fn report(
    args: &BenchArgs,
    world: &World<CohesiveFrictional>,
    size_m: [f64; 3],
    wall_time_s: f64,
    settle_steps: u64,
    settle_unbalanced_force: f64,
) -> BenchReport {
    let particle_steps = args.particles as f64 * args.steps as f64;
    let t = world.timings();
    let [broad_phase, contacts, integration, other] = t.shares();
    let peak_rss_bytes = memory::peak_rss_bytes();
    BenchReport {
        code: "dem",
        particles: args.particles,
        steps: args.steps,
        threads: args.threads,
        particle_steps_per_s: particle_steps / wall_time_s,
        us_per_particle_step: 1e6 * wall_time_s / particle_steps,
        wall_time_s,
        contacts: world.sphere_pairs().active_count(),
        wall_contacts: world.wall_pairs().active_count(),
        candidate_pairs: world.sphere_pairs().len(),
        rebuilds: t.rebuilds,
        peak_rss_bytes,
        peak_rss_bytes_per_particle: peak_rss_bytes.map(|b| b as f64 / args.particles as f64),
        dt_s: world.settings().dt_s,
        box_m: size_m,
        settle_steps,
        order: args.order,
        replicate: args.replicate,
        settle_unbalanced_force,
        stage_shares: StageShares { broad_phase, contacts, integration, other },
        ranks: None,
    }
}
