//! `dem pack`: makes a packing of spheres (and triads) in a box or a
//! cylinder, writes `DIR/packing.csv` (id,x,y,z,r,clump) and
//! `DIR/summary.json`. See docs/packing.md.

use clap::{Args, ValueEnum};
use dem_packing::{pack, Container, Method, PackSpec, Psd};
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
    #[arg(long)]
    pub diameter: Option<f64>,
    /// Cylinder height, m.
    #[arg(long)]
    pub height: Option<f64>,
    /// Box size X Y Z, m.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    pub size: Option<Vec<f64>>,
    /// Number of spheres (triad members counted one by one). Optional with
    /// --real-sizes: then as many as fill the container at --porosity.
    #[arg(long)]
    pub particles: Option<usize>,
    /// Target porosity over the container volume (expand, cloud; and to fit sizes).
    #[arg(long)]
    pub porosity: Option<f64>,
    /// Size distribution (diameters in m): mono, mono:D, uniform:DMIN:DMAX,
    /// loguniform:DMIN:DMAX, porter, mass:D1=F1,D2=F2,..., number:D1=F1,...,
    /// sieve:FILE.csv (diameter,percent_passing).
    #[arg(long, default_value = "mono")]
    pub psd: String,
    /// Keep the distribution's sizes instead of scaling them to fill the
    /// container with --particles grains at --porosity.
    #[arg(long)]
    pub real_sizes: bool,
    /// Fraction of the spheres placed as triads, in [0, 1] (cloud and deposit).
    #[arg(long, default_value_t = 0.0)]
    pub triad_fraction: f64,
    /// How: expand (radius expansion without friction to the porosity),
    /// cloud (a loose cloud only) or deposit (gravity deposition).
    #[arg(long, default_value = "expand")]
    pub method: String,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Young's modulus of grains and walls, Pa (default: 17e6 for expand, 2.16e6 for deposit).
    #[arg(long)]
    pub young: Option<f64>,
    /// Grain density, kg/m³.
    #[arg(long, default_value_t = 2500.0)]
    pub density: f64,
    /// Friction coefficient for deposit.
    #[arg(long)]
    pub friction: Option<f64>,
    /// Friction at the start of the radius expansion (default 0: frictionless).
    /// A positive value (e.g. 0.4) makes it a frictional compaction: the
    /// grains are held at a small stress while the friction is lowered step
    /// by step to reach the porosity, then it is given back; for targets
    /// looser than the frictionless jammed packing of a graded distribution.
    #[arg(long, default_value_t = 0.0)]
    pub growth_friction: f64,
    /// Refuse a porosity that needs a mean overlap above this fraction of R (expand).
    #[arg(long, default_value_t = 0.02)]
    pub max_mean_overlap: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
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

/// The packing these arguments describe.
pub fn spec(args: &PackArgs) -> Result<PackSpec, String> {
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
    spec.densify.friction = args.growth_friction;
    spec.deposit.density_kg_m3 = args.density;
    if let Some(e) = args.young {
        spec.densify.young_pa = e;
        spec.deposit.young_pa = e;
    }
    if let Some(mu) = args.friction {
        spec.deposit.friction = mu;
    }
    Ok(spec)
}

/// Runs `dem pack`: prints progress and the summary, writes the files.
pub fn run(args: &PackArgs) -> Result<(), String> {
    let spec = spec(args)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err("--threads = 0: must be at least 1".into());
        }
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| format!("cannot start worker threads: {e}"))?;
    crate::run_folder::claim(&args.out, args.overwrite).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let quiet = args.quiet;
    if !quiet {
        eprintln!(
            "pack: {} in a {}, psd {}, method {}",
            spec.particles.map_or("as many grains as fit".to_string(), |n| format!("{n} spheres")),
            spec.container.describe(),
            spec.psd.label(),
            spec.method.as_str()
        );
    }
    let result = pool
        .install(|| {
            pack(&spec, &mut |p| {
                if !quiet {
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
            })
        })
        .map_err(|e| format!("pack: {e}"))?;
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
                "pack: warning: porosity {:.4} is looser than the frictionless jammed packing of this distribution: \
                 the grains barely touch (mean coordination {:.2}, {:.0} % of the solid volume in grains with 3 \
                 contacts or more); use a lower porosity, or --growth-friction 0.4",
                s.porosity,
                s.mean_coordination,
                100.0 * s.load_bearing_fraction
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
