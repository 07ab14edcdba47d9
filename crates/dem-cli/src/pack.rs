//! `dem pack`: makes a packing of spheres (and triads) in a box or a
//! cylinder, writes `DIR/packing.csv` (id,x,y,z,r,clump) and
//! `DIR/summary.json`. See docs/packing.md.

use crate::budget;
use clap::{Args, ValueEnum};
use dem_packing::{pack, pack_on_ranks, Container, Method, PackSpec, Psd};
use std::path::PathBuf;
use std::time::Instant;

/// Shape of the container.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shape {
    /// Vertical cylinder, floor at z = 0, axis through x = y = 0 (--diameter, --height).
    Cylinder,
    /// Box [0, X] × [0, Y] × [0, Z] (--size X Y Z).
    Box,
}

/// Arguments of `dem pack`.
#[derive(Debug, Args)]
pub struct PackArgs {
    /// Container shape.
    #[arg(long, value_enum, default_value = "cylinder")]
    pub shape: Shape,
    /// Cylinder diameter, m.
    #[arg(long, allow_negative_numbers = true)]
    pub diameter: Option<f64>,
    /// Cylinder height, m.
    #[arg(long, allow_negative_numbers = true)]
    pub height: Option<f64>,
    /// Box size X Y Z, m.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    pub size: Option<Vec<f64>>,
    /// Number of spheres (triad members counted one by one). With
    /// --real-sizes: refused by expand (it fills the container at --porosity
    /// with as many as it takes), optional for cloud and deposit.
    #[arg(long, allow_negative_numbers = true)]
    pub particles: Option<usize>,
    /// Target porosity over the container volume (expand, cloud; and to fit sizes).
    #[arg(long, allow_negative_numbers = true)]
    pub porosity: Option<f64>,
    /// Size distribution (diameters in m): mono, mono:D, uniform:DMIN:DMAX,
    /// loguniform:DMIN:DMAX, porter, mass:D1=F1,D2=F2,..., number:D1=F1,...,
    /// sieve:FILE.csv (diameter,percent_passing).
    #[arg(long, default_value = "mono")]
    pub psd: String,
    /// Keep the distribution's sizes instead of scaling them to fill the
    /// container with --particles grains at --porosity (expand: as many
    /// grains as fill it at --porosity, without --particles).
    #[arg(long)]
    pub real_sizes: bool,
    /// Fraction of the spheres placed as triads, in [0, 1] (cloud and deposit).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub triad_fraction: f64,
    /// How: expand (radius expansion without friction to the porosity),
    /// cloud (a loose cloud only) or deposit (gravity deposition).
    #[arg(long, default_value = "expand")]
    pub method: String,
    /// Random seed.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Young's modulus of grains and walls, Pa (default: 17e6 for expand, 2.16e6 for deposit).
    #[arg(long, allow_negative_numbers = true)]
    pub young: Option<f64>,
    /// Grain density, kg/m³.
    #[arg(long, default_value_t = 2500.0, allow_negative_numbers = true)]
    pub density: f64,
    /// Friction coefficient for deposit.
    #[arg(long, allow_negative_numbers = true)]
    pub friction: Option<f64>,
    /// Friction at the start of the radius expansion. A positive value (e.g.
    /// 0.4) makes it a frictional compaction: the grains are held at a small
    /// stress while the friction is lowered step by step to reach the
    /// porosity, then it is given back; for targets looser than the
    /// frictionless jammed packing of the distribution. 0: frictionless only
    /// (a target at which the grains float is refused). Default: frictionless,
    /// switching to a frictional compaction from 0.4 if the grains float.
    #[arg(long, allow_negative_numbers = true)]
    pub growth_friction: Option<f64>,
    /// Refuse a porosity that needs a mean overlap above this fraction of R (expand).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub max_mean_overlap: f64,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out/pack")]
    pub out: PathBuf,
    /// Replace the outputs of an earlier run in the output directory: the files its manifest.json lists, and nothing else.
    #[arg(long)]
    pub overwrite: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

fn positive(name: &str, v: Option<f64>) -> Result<f64, String> {
    match v {
        None => Err(format!("--{name} is required for this shape")),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(format!("--{name} = {x}: must be a positive length in m")),
    }
}

/// Refuses `--flag value` unless `ok`, saying what is `accepted`.
fn require(flag: &str, value: f64, ok: bool, accepted: &str) -> Result<(), String> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(format!("--{flag} = {value}: {accepted}"))
    }
}

/// Checks the numeric flags that are not lengths (those are checked with the shape).
fn check_numbers(args: &PackArgs) -> Result<(), String> {
    if let Some(n) = args.porosity {
        require("porosity", n, n > 0.0 && n < 1.0, "must be in (0, 1) (pore volume over container volume)")?;
    }
    let f = args.triad_fraction;
    require("triad-fraction", f, (0.0..=1.0).contains(&f), "must be in [0, 1]")?;
    if let Some(e) = args.young {
        require("young", e, e > 0.0, "must be a positive Young's modulus in Pa")?;
    }
    require("density", args.density, args.density > 0.0, "must be a positive density in kg/m³")?;
    if let Some(mu) = args.friction {
        require("friction", mu, mu >= 0.0, "must be a friction coefficient ≥ 0")?;
    }
    if let Some(mu) = args.growth_friction {
        require("growth-friction", mu, mu >= 0.0, "must be a friction coefficient ≥ 0 (0: frictionless)")?;
    }
    let x = args.max_mean_overlap;
    require("max-mean-overlap", x, x > 0.0 && x <= 1.0, "must be in (0, 1] (a fraction of the radius)")?;
    if args.particles == Some(0) {
        return Err("--particles = 0: must be at least 1".into());
    }
    if args.threads == Some(0) {
        return Err("--threads = 0: must be at least 1".into());
    }
    Ok(())
}

/// With `--real-sizes` the grains keep their sizes, so `--particles` and
/// `--porosity` cannot both hold for the expand method, which packs to the
/// porosity: the container is filled to the porosity with as many grains as
/// it takes, and `--particles` is refused (cloud and deposit place a count
/// of grains at real sizes).
fn check_real_sizes(args: &PackArgs, spec: &PackSpec) -> Result<(), String> {
    let (Some(n), true, Method::Expand) = (args.particles, args.real_sizes, spec.method) else {
        return Ok(());
    };
    let volume = spec.container.volume();
    let solid = n as f64 * std::f64::consts::PI / 6.0 * spec.psd.mean_cube_m3();
    let implied = if solid < volume {
        format!("{n} grains of these sizes leave a porosity of {:.4}", 1.0 - solid / volume)
    } else {
        format!("{n} grains of these sizes hold more than its volume")
    };
    let filling = spec.porosity.and_then(|p| Some((p, dem_packing::fit::count_for_volume(&spec.psd, volume, p).ok()?)));
    let fill = match filling {
        Some((p, count)) => {
            format!("leave out --particles to fill it at porosity {p} with as many grains as it takes (about {count})")
        }
        None => "leave out --particles and give --porosity to fill it with as many grains as it takes".into(),
    };
    Err(format!(
        "--particles = {n} with --real-sizes: the expand method packs to a porosity, and the count, the sizes and \
         the porosity cannot all hold (in the {}, {implied}); {fill}, or leave out --real-sizes to scale the \
         sizes to {n} grains (--method cloud or deposit place a count of grains at real sizes)",
        spec.container.describe()
    ))
}

/// The packing these arguments describe.
pub fn spec(args: &PackArgs) -> Result<PackSpec, String> {
    check_numbers(args)?;
    let container = match args.shape {
        Shape::Cylinder => {
            if args.size.is_some() {
                return Err("--size is for --shape box; a cylinder takes --diameter and --height".into());
            }
            Container::cylinder(positive("diameter", args.diameter)?, positive("height", args.height)?)
        }
        Shape::Box => {
            if args.diameter.is_some() {
                return Err("--diameter is for --shape cylinder; a box takes --size X Y Z".into());
            }
            let s = args.size.as_deref().ok_or("--size X Y Z is required for --shape box")?;
            for (axis, &v) in ["X", "Y", "Z"].iter().zip(s) {
                require("size", v, v > 0.0, &format!("{axis} must be a positive length in m"))?;
            }
            Container::cuboid([s[0], s[1], s[2]])
        }
    }
    .map_err(|e| e.to_string())?;
    let psd = Psd::parse(&args.psd).map_err(|e| e.to_string())?;
    let method: Method = args.method.parse().map_err(|e: dem_packing::PackError| e.to_string())?;
    let mut spec = PackSpec::new(container, psd, args.particles.unwrap_or(0), args.porosity.unwrap_or(f64::NAN));
    spec.particles = args.particles;
    spec.porosity = args.porosity;
    spec.scale_sizes = !args.real_sizes;
    spec.triad_fraction = args.triad_fraction;
    spec.seed = args.seed;
    spec.method = method;
    spec.densify.density_kg_m3 = args.density;
    spec.densify.max_mean_overlap_rel = args.max_mean_overlap;
    // Without --growth-friction: frictionless, falling back to a frictional
    // compaction if the grains float; with it, that friction and no fallback.
    if let Some(mu) = args.growth_friction {
        spec.densify.friction = mu;
        spec.densify.fallback_friction = 0.0;
    }
    spec.deposit.density_kg_m3 = args.density;
    if let Some(e) = args.young {
        spec.densify.young_pa = e;
        spec.deposit.young_pa = e;
    }
    if let Some(mu) = args.friction {
        spec.deposit.friction = mu;
    }
    check_real_sizes(args, &spec)?;
    Ok(spec)
}

/// Refuses a packing whose spheres would not fit in memory (see
/// [`crate::budget`]), before any is made; on several ranks, where each
/// rank packs its part, when a node cannot hold its ranks' parts.
fn check_memory(spec: &PackSpec) -> Result<(), String> {
    let (count, flag) = match (spec.particles, spec.porosity) {
        (Some(n), _) => (n as u64, "--particles"),
        (None, Some(porosity)) => {
            let count = dem_packing::fit::count_for_volume(&spec.psd, spec.container.volume(), porosity)
                .map_err(|e| format!("--real-sizes: {e}"))?;
            (count as u64, "--real-sizes (grains that fill the container)")
        }
        (None, None) => return Ok(()), // refused by the packer: it needs one or the other
    };
    if crate::ranks::transport().is_none() {
        let need = budget::Need { flag, count, bytes_per_sphere: budget::PACK_BYTES_PER_SPHERE, what: "the packer" };
        return budget::check(&need);
    }
    let per_owned = budget::PACK_PART_BYTES_PER_OWNED_SPHERE;
    let need = budget::Need { flag, count, bytes_per_sphere: per_owned, what: "the packer" };
    budget::check_held(&need, budget::Holding::Parts { rank_zero_bytes: budget::PACK_RANK_ZERO_BYTES_PER_SPHERE })
}

/// Runs `dem pack`: prints progress and the summary, writes the files.
pub fn run(args: &PackArgs) -> Result<(), String> {
    let spec = spec(args)?;
    if crate::ranks::transport().is_some() {
        dem_packing::check_on_ranks(&spec).map_err(|e| format!("--{e}"))?;
    }
    check_memory(&spec)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| format!("cannot start worker threads: {e}"))?;
    // On several ranks every rank packs its part, and rank 0 alone writes.
    let ranks = crate::ranks::transport();
    crate::ranks::on_rank_zero(|| crate::run_folder::claim(&args.out, args.overwrite).map_err(|e| e.to_string()))?;
    let start = Instant::now();
    let quiet = args.quiet || crate::ranks::is_follower();
    if !quiet {
        eprintln!(
            "pack: {} in a {}, psd {}, method {}{}",
            spec.particles.map_or("as many grains as fit".to_string(), |n| format!("{n} spheres")),
            spec.container.describe(),
            spec.psd.label(),
            spec.method.as_str(),
            ranks.map_or(String::new(), |t| format!(", on {} ranks", t.size()))
        );
    }
    let result = pool
        .install(|| {
            let progress = &mut |p: &dem_packing::Progress| {
                if !quiet && p.stage == "restart" {
                    eprintln!(
                        "pack: without friction the grains float at this porosity (it is looser than their \
                         frictionless jammed packing): starting again from the same cloud as a frictional \
                         compaction from friction {} [{:.1} s]",
                        p.friction,
                        start.elapsed().as_secs_f64()
                    );
                } else if !quiet {
                    eprintln!(
                        "  {:<9} step {:>7}  radius factor {:.5}  mean overlap {:.3} % R  unbalanced {:.4}  [{:.1} s]",
                        p.stage,
                        p.step,
                        p.radius_factor,
                        100.0 * p.mean_overlap_rel,
                        p.unbalanced_force,
                        start.elapsed().as_secs_f64()
                    )
                }
            };
            match ranks {
                None => pack(&spec, progress).map(Some),
                Some(t) => pack_on_ranks(&spec, t, progress),
            }
        })
        .map_err(|e| format!("pack: {e}"))?;
    // Only rank 0 gets the packing.
    let Some(result) = result else { return Ok(()) };
    crate::run_folder::will_write(&args.out, &["packing.csv", "summary.json"]).map_err(|e| e.to_string())?;
    result.write(&args.out).map_err(|e| format!("pack: {e}"))?;
    crate::run_folder::finished(&args.out).map_err(|e| e.to_string())?;
    let s = &result.summary;
    if !quiet {
        eprintln!(
            "pack: {} spheres ({} triads), porosity {:.4}{}, scale factor {:.4} (d50 {:.4} mm), \
             mean overlap {:.3} % R, max {:.3} % R, mould pressure {:.4e} Pa, {} steps, {:.2} s -> {}",
            s.particles,
            s.clumps,
            s.porosity,
            s.porosity_target.map_or(String::new(), |t| format!(" (target {t})")),
            s.scale_factor,
            s.d50_m * 1e3,
            100.0 * s.mean_overlap_rel,
            100.0 * s.max_overlap_rel,
            s.mould_pressure_pa,
            s.steps,
            s.wall_time_s,
            args.out.join("packing.csv").display()
        );
        if s.method == Method::Expand && !s.jammed {
            eprintln!(
                "pack: warning: porosity {:.4} is looser than the jammed packing of this distribution at friction \
                 {}: the grains barely touch (mean coordination {:.2}, {:.0} % of the solid volume in grains with 3 \
                 contacts or more); use a lower porosity, or a higher --growth-friction",
                s.porosity,
                s.growth_friction_final,
                s.mean_coordination,
                100.0 * s.load_bearing_fraction
            );
        }
        if s.frictional_fallback {
            eprintln!(
                "pack: made by a frictional compaction from friction {} (the frictionless growth floated); \
                 mechanical coordination {:.2}, {:.0} % rattlers, mean stress {:.4e} Pa",
                spec.densify.fallback_friction,
                s.mechanical_coordination,
                100.0 * s.rattler_fraction,
                s.mean_stress_pa
            );
        }
        if s.psd_max_error_points > 2.0 {
            eprintln!(
                "pack: warning: the sample's percent passing differs from the requested curve by up to {:.1} points: \
                 {} grains are too few for this distribution",
                s.psd_max_error_points, s.particles
            );
        }
    }
    Ok(())
}
