//! The validated scene: plain serde structs with every default resolved.
//!
//! A [`Scene`] is what [`super::load_scene`] returns; it can also be built in
//! code and checked with [`Scene::validate`]. All quantities are SI (m, s, kg,
//! Pa, N, J, rad); vectors are `[x, y, z]` with z up.

pub use dem_contact::Material;
use dem_contact::RelativeVelocity;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole scene, defaults resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the scene file as given to the loader, used in error messages
    /// (`"scene"` for a scene built in code).
    pub file: String,
    /// The particle CSV file, resolved against the scene file's directory.
    pub particles_csv: Option<PathBuf>,
    /// Time stepping, gravity, damping.
    pub simulation: Simulation,
    /// Stop criteria besides `simulation.duration`.
    pub stop: Stop,
    /// Bonding of touching particles at a given time; `None`: no bonds.
    pub cementation: Option<Cementation>,
    /// The contact law: its kind and its own table (checked against the
    /// registered laws when the scene is loaded).
    pub law: crate::law_choice::LawChoice,
    /// What is written to the output directory.
    pub output: Output,
    /// Materials in file order; particles, clumps and walls refer to them by index.
    pub materials: Vec<Material>,
    /// Single spheres: the `[[particles]]` entries first, then the CSV rows.
    pub particles: Vec<ParticleSpec>,
    /// Names of the user columns of the particles CSV (its columns that are
    /// not particle fields, e.g. `calcite`), kept for the contact law.
    pub user_columns: Vec<String>,
    /// Rigid clumps of spheres.
    pub clumps: Vec<ClumpSpec>,
    /// Walls in file order (a box is one entry; see [`WallSpec::expand_box`]).
    pub walls: Vec<WallSpec>,
}

/// `[simulation]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Gravity acceleration, m/s². Default `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Cundall local (non-viscous) damping λ in [0, 1). Default 0.
    pub damping: f64,
    /// Time step, s; `None`: `dt_safety` × the P-wave estimate ([`Scene::time_step`]).
    pub dt: Option<f64>,
    /// Safety factor on the P-wave time step, in (0, 1]. Default 0.5.
    pub dt_safety: f64,
    /// Simulated time to run, s; `None`: only `[stop]` criteria end the run.
    pub duration: Option<f64>,
    /// Worker threads; `None`: the runner's default (`dem run --threads N` overrides).
    pub threads: Option<usize>,
    /// Seed of any random choice the runner makes. Default 1.
    pub seed: u64,
    /// Verlet skin (neighbour-list margin), m. Default 0.1 × the smallest radius.
    pub skin: f64,
    /// Particles leaving this axis-aligned box are deleted; `None`: no limit.
    pub domain: Option<Domain>,
    /// How the relative velocity of two touching spheres is formed:
    /// `"branch_vectors"` (YADE's default) or `"contact_points"`.
    pub relative_velocity: RelativeVelocity,
    /// Start from overlapping particles without `[cementation]` (e.g. a
    /// packing made by `dem pack`, whose grains press on each other).
    /// Default false: overlaps are refused.
    #[serde(default)]
    pub accept_initial_overlaps: bool,
}

/// An axis-aligned box, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner, m.
    pub min: [f64; 3],
    /// Upper corner, m (componentwise greater than `min`).
    pub max: [f64; 3],
}

/// `[stop]`: the run ends at `simulation.duration`, at `max_time`, after
/// `max_steps`, or when any given threshold holds at a check (whichever
/// comes first). Thresholds are checked every `check_every` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stop {
    /// Hard cap on the simulated time, s.
    pub max_time: Option<f64>,
    /// Hard cap on the number of steps.
    pub max_steps: Option<u64>,
    /// Stop when the unbalanced-force ratio (mean resultant force on the
    /// particles / mean contact force) falls below this.
    pub unbalanced_force: Option<f64>,
    /// Stop when the mean contact force falls below this, N.
    pub mean_contact_force: Option<f64>,
    /// Stop when the total kinetic energy falls below this, J.
    pub kinetic_energy: Option<f64>,
    /// Steps between threshold checks (≥ 1). Default 100.
    pub check_every: u64,
}

/// `[cementation]`: at `time`, every pair of spheres closer than
/// `detection_factor` × (R1 + R2) (centre distance) gets a bond; with
/// `walls`, so does every sphere whose centre is closer to a wall than
/// `detection_factor` × R.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cementation {
    /// When the bonds are made, s (≥ 0). Default 0.
    pub time: f64,
    /// Bonding distance factor (≥ 1). Default 1: only touching pairs.
    pub detection_factor: f64,
    /// `false` (default): a bond keeps the force its contact carries at
    /// bonding time (YADE's `setCohesionNow`); `true`: bonds start stress-free.
    pub stress_free: bool,
    /// `true`: also bond every sphere to each wall whose face its centre is
    /// at most `detection_factor` × R from. Default `false`.
    pub walls: bool,
    /// Degree of cementation: the grains' mean calcite content (calcite
    /// volume per grain volume, in [0, 1]), written into the user column
    /// `calcite` before the bonds are made, for a law that sizes its bonds
    /// by it (`calcite_bond`). `None` (default): the grains keep the
    /// particles file's `calcite` column, if any.
    pub degree: Option<f64>,
    /// Coefficient of variation of the grains' calcite contents around
    /// `degree` (lognormal), ≥ 0. Default 0: every grain has `degree`.
    pub degree_spread: f64,
}

/// A single sphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Where it was defined, for messages: `"particles[3]"` or `"cloud.csv line 7"`.
    pub source: String,
    /// The CSV `id` column; `None` for `[[particles]]` entries.
    pub id: Option<u64>,
    /// Centre, m.
    pub position: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
    /// Index into [`Scene::materials`].
    pub material_index: usize,
    /// Initial (for a fixed particle: constant) velocity, m/s. Default 0.
    pub velocity: [f64; 3],
    /// Initial angular velocity, rad/s. Default 0 (and 0 for a fixed particle).
    pub angular_velocity: [f64; 3],
    /// A fixed particle moves at its given velocity and does not rotate. Default false.
    pub fixed: bool,
    /// Its values of [`Scene::user_columns`], in that order (NaN: not
    /// given); empty for a `[[particles]]` entry (no values).
    pub user_values: Vec<f64>,
}

/// A rigid clump of spheres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClumpSpec {
    /// Where it was defined, for messages: `"clumps[2]"`.
    pub source: String,
    /// Index into [`Scene::materials`] (all members share it).
    pub material_index: usize,
    /// Members in world coordinates (≥ 1; they may overlap each other).
    pub members: Vec<ClumpMember>,
    /// Initial velocity of the clump's centre of mass, m/s. Default 0.
    pub velocity: [f64; 3],
    /// Initial angular velocity about the centre of mass (world frame), rad/s. Default 0.
    pub angular_velocity: [f64; 3],
}

/// One sphere of a clump.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClumpMember {
    /// Centre in world coordinates, m.
    pub position: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
    /// Its values of [`Scene::user_columns`], as [`ParticleSpec::user_values`]
    /// (empty for a `[[clumps]]` entry).
    pub user_values: Vec<f64>,
}

/// A wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Unique name; default `wall<i>` (i = index in `[[walls]]`). A box's faces
    /// are `<name>.xmin`, `.xmax`, `.ymin`, `.ymax`, `.zmin`, `.zmax`.
    pub name: String,
    /// Where it was defined, for messages: `"walls[1]"`.
    pub source: String,
    /// Index into [`Scene::materials`].
    pub material_index: usize,
    /// The wall translates at this velocity, m/s. Default 0.
    pub velocity: [f64; 3],
    /// The wall disappears at this time, s; `None`: never.
    pub remove_at: Option<f64>,
    /// Stress control of a plane wall; `None`: it moves at `velocity`.
    pub servo: Option<ServoSpec>,
    /// Shape and placement.
    pub geometry: WallGeometry,
}

/// `servo` of a plane wall: every step its velocity along its normal is set
/// so that the normal stress the particles exert on it approaches
/// `target_stress_pa` (`dem_core::servo`). The force is divided by
/// `area_m2`, or by the product of the distances between the two pairs of
/// walls named in `area_between` (for the top of a box whose sides move).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSpec {
    /// Normal stress to hold, Pa (compression positive, > 0).
    pub target_stress_pa: f64,
    /// A constant area, m² (> 0); give this or `area_between`.
    #[serde(default)]
    pub area_m2: Option<f64>,
    /// Two pairs of parallel plane walls, by name.
    #[serde(default)]
    pub area_between: Option<[[String; 2]; 2]>,
    /// Fraction of the force error closed per step, in (0, 1]. Default 0.25.
    #[serde(default = "default_servo_gain")]
    pub gain: f64,
    /// Largest wall speed, m/s (> 0). Default: 1e-3 × the smallest sphere
    /// radius per time step.
    #[serde(default)]
    pub max_speed_m_s: Option<f64>,
}

fn default_servo_gain() -> f64 {
    dem_core::Servo::DEFAULT_GAIN
}

/// The shape of a wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallGeometry {
    /// A plane; particles are on the side `normal` points to.
    Plane {
        /// A point of the plane (the rectangle's centre when bounded), m.
        point: [f64; 3],
        /// Unit normal.
        normal: [f64; 3],
        /// `None`: infinite plane.
        bounds: Option<PlaneBounds>,
    },
    /// The inside of the axis-aligned box [min, max] (six inward bounded planes).
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// The inside of a vertical cylinder's lateral surface (no end caps).
    Cylinder {
        /// Axis position (x, y), m.
        center: [f64; 2],
        /// Radius, m.
        radius: f64,
        /// Lower end, m.
        z_min: f64,
        /// Upper end, m.
        z_max: f64,
    },
}

/// The rectangle a bounded plane is limited to, centred at the plane's point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneBounds {
    /// Half sizes along `axis_u` and `axis_v`, m (> 0).
    pub half_size: [f64; 2],
    /// First in-plane unit axis.
    pub axis_u: [f64; 3],
    /// Second in-plane unit axis, `normal × axis_u`.
    pub axis_v: [f64; 3],
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Simulated seconds between VTK frames; `None`: no VTK output.
    pub vtk_every: Option<f64>,
    /// Simulated seconds between rows of the time series. Default: the end
    /// time (duration, else max_time, else max_steps × dt) / 1000.
    pub series_every: f64,
    /// Write the final state. Default true.
    pub final_state: bool,
    /// Include contacts (force chains) in the VTK frames. Default true.
    pub contacts_in_vtk: bool,
    /// The sample whose stress, fabric, coordination and porosity
    /// `series.csv` gets columns for; `None` (default): no such columns.
    pub sample: Option<SampleSpec>,
}

/// `output.sample`: the axis-aligned box whose spheres (by centre) make
/// the sample of the series' stress and fabric columns
/// (`dem_core::record::SampleRegion`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SampleSpec {
    /// A fixed box, `sample = { min = [..], max = [..] }`.
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m (greater than `min` in every component).
        max: [f64; 3],
    },
    /// The box between six plane walls, `sample = { walls = [..] }`,
    /// following them as they move.
    BetweenWalls {
        /// Wall names in the order x-min, x-max, y-min, y-max, z-min,
        /// z-max; each a plane whose normal is that axis, pointing into
        /// the box (a box wall's faces are `<box>.xmin` …).
        walls: [String; 6],
    },
}

impl Default for Simulation {
    /// Defaults of an empty `[simulation]` (skin 0: the loader sets 0.1 × min radius).
    fn default() -> Self {
        Simulation {
            gravity: [0.0, 0.0, -9.81],
            damping: 0.0,
            dt: None,
            dt_safety: 0.5,
            duration: None,
            threads: None,
            seed: 1,
            skin: 0.0,
            domain: None,
            relative_velocity: RelativeVelocity::default(),
            accept_initial_overlaps: false,
        }
    }
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            max_time: None,
            max_steps: None,
            unbalanced_force: None,
            mean_contact_force: None,
            kinetic_energy: None,
            check_every: 100,
        }
    }
}

impl Default for Cementation {
    fn default() -> Self {
        Cementation {
            time: 0.0,
            detection_factor: 1.0,
            stress_free: false,
            walls: false,
            degree: None,
            degree_spread: 0.0,
        }
    }
}

impl Default for Output {
    /// Defaults with `series_every` 0 (the loader derives it from the end time).
    fn default() -> Self {
        Output { vtk_every: None, series_every: 0.0, final_state: true, contacts_in_vtk: true, sample: None }
    }
}

impl Scene {
    /// Index of the material called `name`.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }

    /// Every sphere as (radius, material index): single particles, then clump members.
    fn spheres(&self) -> impl Iterator<Item = (f64, usize)> + '_ {
        self.particles
            .iter()
            .map(|p| (p.radius, p.material_index))
            .chain(self.clumps.iter().flat_map(|c| c.members.iter().map(move |m| (m.radius, c.material_index))))
    }

    /// Smallest sphere radius (particles and clump members), m.
    pub fn min_radius(&self) -> Option<f64> {
        self.spheres().map(|(r, _)| r).reduce(f64::min)
    }

    /// The P-wave time-step estimate min over spheres of R·sqrt(ρ/E), s
    /// (YADE's `PWaveTimeStep`); `None` without spheres.
    pub fn p_wave_time_step(&self) -> Option<f64> {
        self.spheres().filter_map(|(r, m)| self.materials.get(m).map(|mat| mat.p_wave_time_s(r))).reduce(f64::min)
    }

    /// The time step to use: `simulation.dt`, else `dt_safety` × the P-wave estimate.
    pub fn time_step(&self) -> Option<f64> {
        self.simulation.dt.or_else(|| self.p_wave_time_step().map(|t| t * self.simulation.dt_safety))
    }

    /// The time at which the run ends at the latest from `duration` and
    /// `max_time` (the smaller of those given); `None` if neither is given.
    pub fn end_time(&self) -> Option<f64> {
        match (self.simulation.duration, self.stop.max_time) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The default `output.series_every`: end time / 1000, where the end time
    /// is [`Scene::end_time`], else `max_steps` × [`Scene::time_step`].
    pub fn default_series_every(&self) -> Option<f64> {
        let end = self.end_time().or_else(|| {
            let steps = self.stop.max_steps? as f64;
            Some(steps * self.time_step()?)
        })?;
        Some(end / 1000.0)
    }

    /// The default `simulation.skin`: 0.1 × the smallest radius (0 without spheres).
    pub fn default_skin(&self) -> f64 {
        self.min_radius().map_or(0.0, |r| 0.1 * r)
    }
}

impl WallGeometry {
    /// A plane through `point` with normal `normal` (normalised here).
    pub fn plane(point: [f64; 3], normal: [f64; 3], bounds: Option<PlaneBounds>) -> Self {
        WallGeometry::Plane { point, normal: normalized(normal), bounds }
    }

    /// The six inward-facing bounded planes of the box [min, max], with the
    /// suffix of each face's name (`xmin`, `xmax`, `ymin`, `ymax`, `zmin`, `zmax`).
    /// For face normal along axis k, `axis_u` is along (k+1) mod 3 and
    /// `axis_v = normal × axis_u`.
    pub fn box_faces(min: [f64; 3], max: [f64; 3]) -> Vec<(&'static str, WallGeometry)> {
        const NAMES: [[&str; 2]; 3] = [["xmin", "xmax"], ["ymin", "ymax"], ["zmin", "zmax"]];
        let center = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1]), 0.5 * (min[2] + max[2])];
        let half = [0.5 * (max[0] - min[0]), 0.5 * (max[1] - min[1]), 0.5 * (max[2] - min[2])];
        let mut faces = Vec::with_capacity(6);
        for k in 0..3 {
            let (u, v) = ((k + 1) % 3, (k + 2) % 3);
            for (side, sign) in [(0, 1.0), (1, -1.0)] {
                let mut point = center;
                point[k] = if side == 0 { min[k] } else { max[k] };
                let mut normal = [0.0; 3];
                normal[k] = sign;
                let mut axis_u = [0.0; 3];
                axis_u[u] = 1.0;
                let axis_v = cross(normal, axis_u);
                let bounds = PlaneBounds { half_size: [half[u], half[v]], axis_u, axis_v };
                faces.push((NAMES[k][side], WallGeometry::Plane { point, normal, bounds: Some(bounds) }));
            }
        }
        faces
    }
}

impl WallSpec {
    /// A box as its six plane faces named `<name>.xmin` …; any other wall as itself.
    pub fn expand_box(&self) -> Vec<WallSpec> {
        match self.geometry {
            WallGeometry::Box { min, max } => WallGeometry::box_faces(min, max)
                .into_iter()
                .map(|(suffix, geometry)| WallSpec {
                    name: format!("{}.{suffix}", self.name),
                    geometry,
                    ..self.clone()
                })
                .collect(),
            _ => vec![self.clone()],
        }
    }

    /// The names this wall contributes (six for a box).
    pub fn names(&self) -> Vec<String> {
        match self.geometry {
            WallGeometry::Box { .. } => {
                ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"].iter().map(|s| format!("{}.{s}", self.name)).collect()
            }
            _ => vec![self.name.clone()],
        }
    }
}

impl PlaneBounds {
    /// Bounds with half sizes `half_size` on a plane of unit normal `normal`;
    /// `axis_u` is projected onto the plane and normalised, or, when `None`,
    /// chosen deterministically: the world axis least aligned with the normal
    /// (first of x, y, z on a tie), projected onto the plane. `None` if
    /// `axis_u` is (nearly) parallel to the normal.
    pub fn new(normal: [f64; 3], half_size: [f64; 2], axis_u: Option<[f64; 3]>) -> Option<Self> {
        let u = match axis_u {
            Some(u) => u,
            None => {
                let mut k = 0;
                for i in 1..3 {
                    if normal[i].abs() < normal[k].abs() {
                        k = i;
                    }
                }
                let mut e = [0.0; 3];
                e[k] = 1.0;
                e
            }
        };
        let along = dot(u, normal);
        let proj = [u[0] - along * normal[0], u[1] - along * normal[1], u[2] - along * normal[2]];
        if norm(proj) <= 1e-9 * norm(u) || norm(proj) == 0.0 {
            return None;
        }
        let axis_u = normalized(proj);
        Some(PlaneBounds { half_size, axis_u, axis_v: cross(normal, axis_u) })
    }
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn normalized(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
