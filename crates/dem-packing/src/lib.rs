//! # dem-packing
//!
//! Sample preparation for the DEM engine: the paper's samples are "spheres
//! with a specific grain size distribution" packed "to the desired
//! porosity". This crate makes them, in boxes and cylinders:
//!
//! * [`psd`]: size distributions (one size, uniform, discrete fractions by
//!   mass or number, log-uniform by mass, sieve curves) and sampling that
//!   follows the requested *mass* distribution;
//! * [`fit`]: the scale factor that makes N grains fill a volume at a porosity;
//! * [`container`]: box and cylinder, with the exact volume of a sphere
//!   inside them (cut spheres included) for the porosity;
//! * [`cloud`]: a random loose cloud without overlaps (cell grid);
//! * [`triad`]: the clumped triads of the semi-aggregated case;
//! * [`densify`]: radius expansion to a target porosity, without friction
//!   or as a frictional compaction (for graded samples looser than their
//!   frictionless jammed packing), with an error naming the closest
//!   porosity when the target needs unphysical overlaps;
//! * [`growth_world`]: the world the densification grows its grains in,
//!   alone or this rank's part of one on several ranks (MPI);
//! * [`deposit`]: gravity deposition (the heap cases);
//! * [`io`]: `packing.csv` and `summary.json`.
//!
//! [`pack`] runs the whole chain from a [`PackSpec`], as `dem pack` does;
//! [`pack_on_ranks`] the same on several ranks.

#![warn(missing_docs)]

pub mod cloud;
pub mod container;
pub mod densify;
pub mod deposit;
pub mod error;
pub mod fit;
pub mod growth_world;
pub mod io;
pub mod packing;
pub mod psd;
pub mod triad;

pub use container::Container;
pub use densify::{ContactShear, DensifyOptions, DensifyReport, Progress};
pub use deposit::{DepositOptions, DepositReport};
pub use error::{PackError, Result};
pub use packing::{OverlapStats, Packing};
pub use psd::{Basis, Psd, SizeStats};
pub use triad::Body;

use dem_core::domain::comm::Comm;
use dem_core::domain::from_root;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// How the packing is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Loose cloud, then radius expansion to the target porosity (frictionless,
    /// or a frictional compaction with `densify.friction` > 0).
    Expand,
    /// Only the loose cloud, at the final sizes (loose targets, e.g. 0.7).
    Cloud,
    /// Gravity deposition with friction.
    Deposit,
}

impl std::str::FromStr for Method {
    type Err = PackError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "expand" => Ok(Method::Expand),
            "cloud" => Ok(Method::Cloud),
            "deposit" => Ok(Method::Deposit),
            _ => Err(PackError::invalid("method", s, "expected expand, cloud or deposit")),
        }
    }
}

impl Method {
    /// Name used on the command line and in summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Expand => "expand",
            Method::Cloud => "cloud",
            Method::Deposit => "deposit",
        }
    }
}

/// Everything that defines a packing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackSpec {
    /// Where.
    pub container: Container,
    /// The size distribution's shape (and nominal sizes).
    pub psd: Psd,
    /// Number of spheres (triad members counted one by one); `None` with
    /// `scale_sizes = false`: as many as fill the volume at the porosity
    /// (the only choice then for `expand`; `cloud` and `deposit` place a
    /// count of grains at real sizes).
    pub particles: Option<usize>,
    /// Target porosity (needed by `expand` and `cloud`, and to scale sizes).
    pub porosity: Option<f64>,
    /// Scale the sizes so that the particles fill the container at the porosity.
    pub scale_sizes: bool,
    /// Fraction of the spheres placed as triads.
    pub triad_fraction: f64,
    /// Random seed.
    pub seed: u64,
    /// How.
    pub method: Method,
    /// Densification settings.
    pub densify: DensifyOptions,
    /// Deposition settings.
    pub deposit: DepositOptions,
}

impl PackSpec {
    /// A spec with default settings.
    pub fn new(container: Container, psd: Psd, particles: usize, porosity: f64) -> Self {
        PackSpec {
            container,
            psd,
            particles: Some(particles),
            porosity: Some(porosity),
            scale_sizes: true,
            triad_fraction: 0.0,
            seed: 1,
            method: Method::Expand,
            densify: DensifyOptions::default(),
            deposit: DepositOptions::default(),
        }
    }

    /// The `jawad` sample: 10000 one-size grains at porosity 0.3767 in a
    /// cylinder of D = 37 mm, H = 80 mm.
    pub fn jawad() -> Self {
        PackSpec::new(Container::cylinder(0.037, 0.08).expect("valid"), Psd::Mono { diameter_m: 1e-4 }, 10000, 0.3767)
    }

    /// The `porter` sample: 10000 grains log-uniform by mass (d_max/d_min =
    /// 0.45/0.07) at porosity 0.3767 in a cylinder of D = 30 mm, H = 60 mm.
    /// Packed by a frictional compaction from the grains' friction of
    /// Table 3 (0.4): without friction these sizes float at 0.3767.
    pub fn porter() -> Self {
        let mut spec = PackSpec::new(Container::cylinder(0.030, 0.06).expect("valid"), Psd::porter(), 10000, 0.3767);
        spec.densify.friction = 0.4;
        spec
    }
}

/// What `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of spheres.
    pub particles: usize,
    /// Number of triads.
    pub clumps: usize,
    /// Fraction of the spheres in triads.
    pub triad_fraction: f64,
    /// Porosity achieved (over the container; over the bed for deposits).
    pub porosity: f64,
    /// Porosity asked for.
    pub porosity_target: Option<f64>,
    /// Factor applied to the distribution's nominal sizes.
    pub scale_factor: f64,
    /// Diameter at 50 % passing by mass, m.
    pub d50_m: f64,
    /// Size statistics of the spheres.
    pub sizes: SizeStats,
    /// Largest gap, in percentage points, between the sample's percent
    /// passing by mass and the requested one at the sieve (check) sizes.
    pub psd_max_error_points: f64,
    /// Mean sphere–sphere overlap over contacts / min(R1, R2).
    pub mean_overlap_rel: f64,
    /// Largest sphere–sphere overlap / min(R1, R2).
    pub max_overlap_rel: f64,
    /// Largest sphere–wall overlap / R.
    pub wall_max_overlap_rel: f64,
    /// Mean normal pressure on the side walls, Pa.
    pub mould_pressure_pa: f64,
    /// Mean normal pressure on floor and top, Pa (expand only).
    pub platen_pressure_pa: f64,
    /// Mean number of contacts per sphere (expand only).
    pub mean_coordination: f64,
    /// Fraction of the solid volume in spheres with at least 3 contacts (expand only).
    pub load_bearing_fraction: f64,
    /// Mean number of contacts of the grains with 2 or more (expand only).
    #[serde(default)]
    pub mechanical_coordination: f64,
    /// Fraction of the grains with fewer than 2 contacts (expand only).
    #[serde(default)]
    pub rattler_fraction: f64,
    /// Mean stress of the grains, Pa (expand only).
    #[serde(default)]
    pub mean_stress_pa: f64,
    /// Friction at the end of the growth (expand; lowered from the starting
    /// friction by the frictional compaction).
    #[serde(default)]
    pub growth_friction_final: f64,
    /// The frictionless growth floated at the target and the packing was
    /// made again by a frictional compaction (expand only).
    #[serde(default)]
    pub frictional_fallback: bool,
    /// The grains form a load-bearing network (expand: a mould pressure and
    /// at least half of the solid volume in spheres with ≥ 3 contacts;
    /// deposit: settled; cloud: false).
    pub jammed: bool,
    /// Unbalanced-force ratio at the end.
    pub unbalanced_force: f64,
    /// Height of the bed, m (deposit only; the container's height otherwise).
    pub bed_height_m: f64,
    /// Steps simulated.
    pub steps: u64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Method used.
    pub method: Method,
    /// The container.
    pub container: Container,
    /// The size distribution (nominal sizes, before scaling).
    pub psd: Psd,
    /// Random seed.
    pub seed: u64,
}

/// A packing and its summary.
#[derive(Clone, Debug)]
pub struct PackResult {
    /// The spheres.
    pub packing: Packing,
    /// What was reached.
    pub summary: Summary,
    /// Shear forces of the contacts (frictional compaction only; empty
    /// otherwise): with the normal forces of the overlaps, the packing's
    /// equilibrium.
    pub shear_forces: Vec<ContactShear>,
}

impl PackResult {
    /// Writes `dir/packing.csv` and `dir/summary.json` (creating `dir`).
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| PackError::Io { path: dir.display().to_string(), message: e.to_string() })?;
        io::write_packing_csv(&dir.join("packing.csv"), &self.packing)?;
        io::write_json(&dir.join("summary.json"), &self.summary)
    }
}

/// Makes the packing `spec` describes: samples the sizes, fits them to the
/// container, places a cloud and densifies or deposits it.
pub fn pack(spec: &PackSpec, progress: &mut dyn FnMut(&Progress)) -> Result<PackResult> {
    pack_with(spec, None, progress)
}

/// [`pack`] on several ranks (collective: every rank passes the same
/// `spec`). Rank 0 samples the sizes and makes the loose cloud, as
/// [`pack`] does; the expand method's densification runs on every rank
/// ([`densify::densify_on_ranks`]), each building and stepping only its
/// part. Rank 0 gets the result, to the bits of [`pack`] alone, and the
/// others `None`; a refusal is every rank's. The deposit method is refused.
pub fn pack_on_ranks(
    spec: &PackSpec,
    comm: &dyn Comm,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Option<PackResult>> {
    check_on_ranks(spec)?;
    if comm.rank() != 0 {
        return follow_packing(spec, comm, progress);
    }
    let outcome = pack_with(spec, Some(comm), progress);
    let refusal = outcome.as_ref().err().map(|e| e.to_string());
    from_root::broadcast(&comm, Some(&Announcement::Done(refusal)))?;
    outcome.map(Some)
}

/// What rank 0 tells the others while it packs on several ranks.
#[derive(Serialize, Deserialize)]
enum Announcement {
    /// Densify with me, in the spec's container with its options, to this porosity.
    Densify {
        /// The target porosity.
        porosity: f64,
    },
    /// The packing is made, or refused (rank 0's message).
    Done(Option<String>),
}

/// The part of a rank other than 0 in [`pack_on_ranks`]: it densifies with
/// rank 0 when told, until rank 0 is done.
fn follow_packing(spec: &PackSpec, comm: &dyn Comm, progress: &mut dyn FnMut(&Progress)) -> Result<Option<PackResult>> {
    loop {
        match from_root::broadcast(&comm, None)? {
            Announcement::Densify { porosity } => {
                // A refusal of the densification is rank 0's as well, which
                // says so when done; a rank that stopped fails the next call.
                let refused =
                    densify::densify_on_ranks(&spec.container, None, porosity, &spec.densify, &comm, progress);
                drop(refused);
            }
            Announcement::Done(None) => return Ok(None),
            Announcement::Done(Some(message)) => return Err(PackError::Ranks(message)),
        }
    }
}

/// Refuses what [`pack_on_ranks`] cannot make: the deposit method.
pub fn check_on_ranks(spec: &PackSpec) -> Result<()> {
    match spec.method {
        Method::Deposit => Err(PackError::invalid(
            "method",
            "deposit",
            "is not made on several ranks; use expand (or cloud), or run on one rank",
        )),
        Method::Expand | Method::Cloud => Ok(()),
    }
}

/// [`pack`], the densification on `ranks` when given (this is rank 0).
fn pack_with(spec: &PackSpec, ranks: Option<&dyn Comm>, progress: &mut dyn FnMut(&Progress)) -> Result<PackResult> {
    let start = Instant::now();
    let c = &spec.container;
    c.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    if let Some(n) = spec.porosity {
        fit::check_porosity("porosity", n)?;
    }
    let needs_porosity = spec.scale_sizes || spec.particles.is_none() || spec.method != Method::Deposit;
    let porosity = match (spec.porosity, needs_porosity) {
        (Some(n), _) => n,
        (None, false) => f64::NAN,
        (None, true) => {
            return Err(PackError::invalid(
                "porosity",
                "none",
                format!("is needed by the {} method and to fit sizes or the number of grains", spec.method.as_str()),
            ))
        }
    };
    if let (Some(n), false, Method::Expand) = (spec.particles, spec.scale_sizes, spec.method) {
        return Err(PackError::invalid(
            "particles",
            n,
            "with real sizes the expand method fills the container to the porosity with as many grains as it \
             takes: give no count (or scale the sizes)",
        ));
    }
    let particles = match spec.particles {
        Some(0) => return Err(PackError::invalid("particles", 0, "must be at least 1")),
        Some(n) => n,
        None if !spec.scale_sizes => fit::count_for_volume(&spec.psd, c.volume(), porosity)?,
        None => return Err(PackError::invalid("particles", "none", "is needed to scale the sizes")),
    };
    let nominal = spec.psd.sample(particles, &mut rng);
    let scale = if spec.scale_sizes { fit::scale_factor(&nominal, c.volume(), porosity)? } else { 1.0 };
    let diameters: Vec<f64> = nominal.iter().map(|d| d * scale).collect();
    let d_max = diameters.iter().copied().fold(0.0, f64::max);
    if d_max >= c.min_width() || d_max >= c.height() {
        return Err(PackError::invalid(
            "particles",
            particles,
            format!("the grains ({:.4} mm) would not fit the {}", d_max * 1e3, c.describe()),
        ));
    }
    let bodies = triad::split_into_bodies(&diameters, spec.triad_fraction, &mut rng)?;
    let mut summary = Summary {
        particles,
        clumps: bodies.iter().filter(|b| b.triad).count(),
        triad_fraction: 3.0 * bodies.iter().filter(|b| b.triad).count() as f64 / particles as f64,
        porosity: f64::NAN,
        porosity_target: spec.porosity,
        scale_factor: scale,
        d50_m: 0.0,
        sizes: SizeStats::of(&diameters),
        psd_max_error_points: spec.psd.max_passing_error_points(&nominal),
        mean_overlap_rel: 0.0,
        max_overlap_rel: 0.0,
        wall_max_overlap_rel: 0.0,
        mould_pressure_pa: 0.0,
        platen_pressure_pa: 0.0,
        mean_coordination: 0.0,
        load_bearing_fraction: 0.0,
        mechanical_coordination: 0.0,
        rattler_fraction: 0.0,
        mean_stress_pa: 0.0,
        growth_friction_final: 0.0,
        frictional_fallback: false,
        jammed: false,
        unbalanced_force: 0.0,
        bed_height_m: c.height(),
        steps: 0,
        wall_time_s: 0.0,
        method: spec.method,
        container: *c,
        psd: spec.psd.clone(),
        seed: spec.seed,
    };
    let mut shear_forces = Vec::new();
    let packing = match spec.method {
        Method::Cloud => {
            let p = cloud::cloud(c, &bodies, &mut rng, &cloud::CloudOptions::default())?;
            summary.porosity = p.porosity(c);
            p
        }
        Method::Expand => {
            if spec.triad_fraction > 0.0 {
                return Err(PackError::invalid(
                    "triad fraction",
                    spec.triad_fraction,
                    "the expand method takes single spheres only; use --method deposit or cloud for triads",
                ));
            }
            let final_radii: Vec<f64> = bodies.iter().map(|b| b.radius_m).collect();
            let cloud_porosity = spec.densify.cloud_porosity.max(porosity);
            let a0 = ((1.0 - cloud_porosity) / (1.0 - porosity)).cbrt();
            let small: Vec<Body> = bodies.iter().map(|b| Body { radius_m: b.radius_m * a0, triad: false }).collect();
            // The cloud comes out largest first: keep the final radius of each sphere with it.
            let mut order: Vec<usize> = (0..small.len()).collect();
            order.sort_by(|&a, &b| small[b].radius_m.total_cmp(&small[a].radius_m).then(a.cmp(&b)));
            let loose = cloud::cloud(c, &small, &mut rng, &cloud::CloudOptions::default())?;
            let final_sorted: Vec<f64> = order.iter().map(|&i| final_radii[i]).collect();
            let (p, r, shear) = match ranks {
                None => densify::densify(c, &loose, &final_sorted, porosity, &spec.densify, progress)?,
                Some(comm) => {
                    from_root::broadcast(&comm, Some(&Announcement::Densify { porosity }))?;
                    let spheres = Some((&loose, &final_sorted[..]));
                    let densified = densify::densify_on_ranks(c, spheres, porosity, &spec.densify, &comm, progress)?;
                    densified.expect("rank 0 gets the packing")
                }
            };
            shear_forces = shear;
            summary.porosity = r.porosity;
            summary.mean_overlap_rel = r.mean_overlap_rel;
            summary.max_overlap_rel = r.max_overlap_rel;
            summary.wall_max_overlap_rel = r.wall_max_overlap_rel;
            summary.mould_pressure_pa = r.mould_pressure_pa;
            summary.platen_pressure_pa = r.platen_pressure_pa;
            summary.mean_coordination = r.mean_coordination;
            summary.jammed = r.jammed;
            summary.load_bearing_fraction = r.load_bearing_fraction;
            summary.mechanical_coordination = r.mechanical_coordination;
            summary.rattler_fraction = r.rattler_fraction;
            summary.mean_stress_pa = r.mean_stress_pa;
            summary.growth_friction_final = r.final_friction;
            summary.frictional_fallback = r.frictional_fallback;
            summary.unbalanced_force = r.unbalanced_force;
            summary.steps = r.steps;
            summary.scale_factor = scale * r.radius_correction;
            p
        }
        Method::Deposit => {
            let (p, r) = deposit::deposit(c, &bodies, &mut rng, &spec.deposit, progress)?;
            summary.porosity = r.porosity;
            summary.mean_overlap_rel = r.mean_overlap_rel;
            summary.max_overlap_rel = r.max_overlap_rel;
            summary.mould_pressure_pa = r.mould_pressure_pa;
            summary.unbalanced_force = r.unbalanced_force;
            summary.bed_height_m = r.bed_height_m;
            summary.jammed = true;
            summary.steps = r.steps;
            p
        }
    };
    if spec.method != Method::Expand {
        let o = packing.overlaps();
        summary.mean_overlap_rel = o.mean_rel;
        summary.max_overlap_rel = o.max_rel;
    }
    summary.sizes = packing.size_stats();
    summary.d50_m = summary.sizes.d50_m;
    summary.wall_time_s = start.elapsed().as_secs_f64();
    Ok(PackResult { packing, summary, shear_forces })
}
