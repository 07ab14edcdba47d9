//! Densification to a target porosity inside rigid walls, by radius
//! expansion, frictionless or by a frictional compaction.
//!
//! The grains' final radii are known from the fit (N grains fill the
//! container at the target porosity, [`crate::fit`]). A loose cloud is made
//! with all radii multiplied by a0 < 1, then a `dem-core` world (the
//! cohesive-frictional law without friction, rolling, twisting, bonds or
//! dashpots; no gravity; Cundall damping) grows every radius by the same
//! factor a, step by step, to a = 1: fast while the grains barely touch
//! (the mean overlap below 10 % of the limit), slowly once they press on
//! each other. Then it runs until the unbalanced-force ratio is below its
//! limit, measures the exact porosity over the container volume and, if it
//! misses the target by more than a tenth of the tolerance (the walls cut
//! a little of the grains pressed into them), corrects a and settles again.
//!
//! A target denser than the frictionless jammed packing is reached by
//! overlap: the packing ends pre-stressed against the mould (reported as
//! the mould pressure, with the mean and largest overlap). If the mean
//! overlap exceeds the limit (2 % of R by default) the target is refused:
//! the radii are shrunk until the mean overlap is back within the limit,
//! and the error reports the porosity reached there.
//!
//! A target looser than the frictionless jammed packing (a graded sand at
//! 0.3767) would float without friction. With a starting friction
//! ([`DensifyOptions::friction`] > 0) the growth is a frictional compaction
//! instead: the growth rate is servoed to hold the grains at a small mean
//! stress once they jam, and the friction is lowered step by step while they
//! are held there, so the packing densifies until the radii reach their
//! final size; the starting friction is then given back and the packing
//! settles, jammed, at the target porosity (see `compact_with_friction`).
//! If the friction runs out before the final size, the rest of the growth
//! is by overlap without friction, as above, and the starting friction is
//! given back for the settle all the same: without it a frictionless
//! packing close to its jamming point relaxes at fixed volume, losing its
//! stress, until it floats.
//! Keeping a constant friction instead jams the packing looser than the
//! target (at 0.39–0.41 for μ = 0.3–0.5 with the `porter` sizes), and the
//! rest of the growth is then taken up by overlaps, which are largest on
//! small grains pressed between large ones (an affine growth Δa closes a
//! pair by Δa·(R1 + R2), up to 7.4·Δa·R_min for d_max/d_min = 6.4).
//!
//! A frictionless growth whose grains float at the target (their mean
//! stress falls to a tenth of its peak in the settle before they come to
//! rest, or they end without a load-bearing network) is started again from
//! the same cloud as a frictional compaction from
//! [`DensifyOptions::fallback_friction`] (0.4, the porter sample's), unless
//! that is 0: then it is refused ([`PackError::Floating`]).
//!
//! Pairs are rebuilt by this module whenever the radii grown since the
//! last rebuild plus the largest displacement could have used up the
//! Verlet skin, so no contact is missed while radii change.

use crate::container::Container;
use crate::error::{PackError, Result};
use crate::fit::check_porosity;
use crate::growth_world::{self, GrowthWorld, Placing, Plan, Start};
use crate::packing::Packing;
use dem_contact::law::CohesiveFrictional;
use dem_contact::{Material, Vec3};
use dem_core::domain::comm::Comm;
use dem_core::exact_sum::ExactSum;
use dem_core::{Settings, World};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Options of [`densify`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DensifyOptions {
    /// Young's modulus of the grains and walls, Pa (sets the pre-stress for a given overlap).
    pub young_pa: f64,
    /// Density of the grains, kg/m³.
    pub density_kg_m3: f64,
    /// Cundall local damping.
    pub damping: f64,
    /// The porosity must end within ± this of the target.
    pub porosity_tolerance: f64,
    /// Stable when the unbalanced-force ratio is below this.
    pub unbalanced_force: f64,
    /// Refuse targets that need a mean overlap above this fraction of R.
    pub max_mean_overlap_rel: f64,
    /// Porosity of the loose cloud the growth starts from.
    pub cloud_porosity: f64,
    /// Time step as a fraction of the P-wave estimate min R·sqrt(ρ/E)
    /// (0.8: without friction nor rotation, 0.39·sqrt(m/kn), still well
    /// inside the stable range; it saves a third of the steps against 0.5).
    pub time_step_factor: f64,
    /// Relative radius growth per step while the grains barely touch.
    pub fast_growth: f64,
    /// Relative radius growth per step once they press on each other.
    pub slow_growth: f64,
    /// Cap on the steps of the whole densification.
    pub max_steps: u64,
    /// Friction coefficient at the start of the growth (0: frictionless,
    /// the default). A positive value starts a frictional compaction: the
    /// radii grow under friction, held at the compaction stress, and the
    /// friction is lowered step by step until the target porosity is
    /// reached (for targets looser than the frictionless jammed packing of
    /// the distribution, e.g. a graded sand at 0.3767).
    pub friction: f64,
    /// Mean stress of the frictional compaction, relative to `young_pa`
    /// (5e-4: 8.5 kPa for E = 17 MPa; the largest overlaps, on small grains
    /// between large ones, grow in proportion).
    pub compaction_stress_rel: f64,
    /// Largest relative radius growth per step of the frictional compaction
    /// once the grains touch (the servo slows it near the compaction stress).
    pub compaction_growth: f64,
    /// Factor applied to the friction at each lowering.
    pub friction_decay: f64,
    /// Steps between two lowerings of the friction (at the compaction stress).
    pub friction_interval: u64,
    /// Below this the friction is set to 0 and the growth goes on without it.
    pub min_friction: f64,
    /// Starting friction of the frictional compaction that a frictionless
    /// growth falls back to when its grains float at the target (0: no
    /// fallback, the floating packing is refused).
    #[serde(default)]
    pub fallback_friction: f64,
}

impl Default for DensifyOptions {
    fn default() -> Self {
        DensifyOptions {
            young_pa: 17e6,
            density_kg_m3: 2500.0,
            damping: 0.7,
            porosity_tolerance: 0.005,
            unbalanced_force: 0.01,
            max_mean_overlap_rel: 0.02,
            cloud_porosity: 0.75,
            time_step_factor: 0.8,
            fast_growth: 1e-3,
            slow_growth: 2e-5,
            max_steps: 100_000,
            friction: 0.0,
            compaction_stress_rel: 5e-4,
            compaction_growth: 1e-4,
            friction_decay: 0.8,
            friction_interval: 500,
            min_friction: 0.01,
            fallback_friction: 0.4,
        }
    }
}

/// What a densification reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DensifyReport {
    /// Porosity over the container volume.
    pub porosity: f64,
    /// Steps simulated.
    pub steps: u64,
    /// Unbalanced-force ratio at the end.
    pub unbalanced_force: f64,
    /// Mean sphere–sphere overlap over contacts, relative to the smaller radius.
    pub mean_overlap_rel: f64,
    /// Largest sphere–sphere overlap, relative to the smaller radius.
    pub max_overlap_rel: f64,
    /// Largest sphere–wall overlap, relative to the radius.
    pub wall_max_overlap_rel: f64,
    /// Mean normal pressure on the side walls (the mould), Pa.
    pub mould_pressure_pa: f64,
    /// Mean normal pressure on the floor and the top, Pa.
    pub platen_pressure_pa: f64,
    /// Mean number of contacts per sphere (walls included).
    pub mean_coordination: f64,
    /// Final radius factor relative to the fitted radii (1 unless corrected).
    pub radius_correction: f64,
    /// Fraction of the solid volume in spheres with at least 3 contacts
    /// (walls included): the load-bearing skeleton.
    pub load_bearing_fraction: f64,
    /// Mean number of contacts of the grains that are not rattlers (grains
    /// with 2 contacts or more, walls included): the mechanical
    /// coordination number Σ_{z≥2} z / N_{z≥2}.
    pub mechanical_coordination: f64,
    /// Fraction of the grains (by number) with fewer than 2 contacts.
    pub rattler_fraction: f64,
    /// Mean stress of the grains, Pa (trace of Σ f⊗l / V over the contacts, / 3).
    pub mean_stress_pa: f64,
    /// Friction coefficient at the end of the growth (the frictional
    /// compaction lowers it from [`DensifyOptions::friction`]).
    pub final_friction: f64,
    /// The grains form a load-bearing network: a mould pressure and at
    /// least half of the solid volume in the skeleton. False when the
    /// target is looser than the jammed packing of this distribution under
    /// this friction: the grains then float, barely touching.
    pub jammed: bool,
    /// The frictionless growth floated and the packing was made again by a
    /// frictional compaction from [`DensifyOptions::fallback_friction`]
    /// (`steps` counts both).
    #[serde(default)]
    pub frictional_fallback: bool,
}

/// The elastic shear force of a sphere–sphere contact at the end of a
/// frictional compaction. The packing is in equilibrium with these and the
/// normal forces together (a frictionless one with the normal forces
/// alone), so a simulation that starts from the packing and keeps its
/// contact forces (cementation that keeps the pre-stress) needs them too.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactShear {
    /// The two spheres (indices in the packing), the first the smaller.
    pub spheres: [u32; 2],
    /// Shear force on the first sphere, N (in the contact plane, global axes).
    pub shear_force_n: Vec3,
}

/// Where a long run is, for progress output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// `grow`, `settle`, `correct`, `back off`, `deposit`.
    pub stage: &'static str,
    /// Steps so far.
    pub step: u64,
    /// Radius factor relative to the final radii.
    pub radius_factor: f64,
    /// Mean overlap relative to R.
    pub mean_overlap_rel: f64,
    /// Unbalanced-force ratio (NaN if not computed).
    pub unbalanced_force: f64,
    /// Friction coefficient of the grains at this moment.
    pub friction: f64,
}

/// A settle after the growth in which the grains' mean stress falls below
/// this fraction of its peak, before they come to rest, floats: the target
/// is looser than the jammed packing at this friction. Measured: a
/// frictionless graded sample in that state (8000 grains, d_max/d_min = 3,
/// porosity 0.37) loses half its stress every 1000 steps or so and never
/// comes to rest; the jawad sample, jammed, comes to rest with 38 % of its
/// peak.
const FLOATING_STRESS_DROP: f64 = 0.1;

/// The frictional compaction grows at [`DensifyOptions::fast_growth`] only
/// while the grains' mean stress is below this fraction of the compaction
/// stress (and they have fewer than one contact each). Measured on the quick
/// `porter` sample (800 grains, d_max = 13.8 mm in a 30 mm mould): with the
/// contact count alone, half its grains rattling, the fast growth went on at
/// 2–8 times the compaction stress, the servo never held it there, and the
/// packing ended at 5.6 times that stress with a small grain wedged between a
/// large one and the mould by 51 % of its radius (85 % into the mould). One
/// check's fast growth (1 % in radius) raises the stress of a jammed packing
/// by about a third of the compaction stress (that sample's log: 6.8 to
/// 26.6 kPa over 8 % of growth, the compaction stress 8.5 kPa), so starting
/// the servo at a tenth keeps the overshoot below the compaction stress.
const GAS_STRESS_FRACTION: f64 = 0.1;

/// How a settle ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Settled {
    /// The unbalanced force fell below its limit.
    Stable,
    /// The mean stress fell from `peak_pa` to `now_pa` (see [`FLOATING_STRESS_DROP`]).
    Floating { peak_pa: f64, now_pa: f64 },
    /// The step cap came first.
    StepCap,
}

/// Contact measures of a world.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WorldMeasures {
    pub mean_overlap_rel: f64,
    pub max_overlap_rel: f64,
    pub wall_max_overlap_rel: f64,
    pub lateral_force_n: f64,
    pub platen_force_n: f64,
    pub contacts: usize,
    pub wall_contacts: usize,
    /// Pairs active in the last step (sphere–sphere, sphere–wall), pressed or not.
    pub active: (usize, usize),
    /// Mean stress of the grains, Pa ([`mean_stress`]).
    pub mean_stress_pa: f64,
}

/// The sums behind [`WorldMeasures`] over some of the contacts (a rank's).
#[derive(Default, Serialize, Deserialize)]
struct ContactSums {
    overlap_rel: ExactSum,
    max_overlap_rel: f64,
    wall_max_overlap_rel: f64,
    lateral_force_n: ExactSum,
    platen_force_n: ExactSum,
    contacts: u64,
    wall_contacts: u64,
    active: (u64, u64),
    /// Σ f·l over the active contacts (see [`mean_stress`]), N·m.
    force_times_branch: ExactSum,
}

impl ContactSums {
    fn merge(&mut self, other: ContactSums) {
        self.overlap_rel.merge(&other.overlap_rel);
        self.max_overlap_rel = self.max_overlap_rel.max(other.max_overlap_rel);
        self.wall_max_overlap_rel = self.wall_max_overlap_rel.max(other.wall_max_overlap_rel);
        self.lateral_force_n.merge(&other.lateral_force_n);
        self.platen_force_n.merge(&other.platen_force_n);
        self.contacts += other.contacts;
        self.wall_contacts += other.wall_contacts;
        self.active.0 += other.active.0;
        self.active.1 += other.active.1;
        self.force_times_branch.merge(&other.force_times_branch);
    }
}

/// The contact measures of the whole world, the grains' mean stress over
/// `volume_m3` among them; `lateral` marks the mould's side walls
/// (collective).
pub(crate) fn measure<W: GrowthWorld>(world: &W, lateral: &[bool], volume_m3: f64) -> Result<WorldMeasures> {
    let part = world.part();
    let s = part.spheres();
    let mut sums = ContactSums::default();
    let sphere_pairs = part.sphere_pairs();
    for (p, r) in sphere_pairs.pairs().iter().zip(sphere_pairs.results()) {
        let (i, j) = (p[0] as usize, p[1] as usize);
        if !(r.alive && world.owns(i)) {
            continue;
        }
        sums.active.0 += 1;
        sums.force_times_branch.add(r.normal_force_n * (s.position()[i] - s.position()[j]).norm());
        if r.overlap_m > 0.0 {
            let rel = r.overlap_m / s.radius()[i].min(s.radius()[j]);
            sums.overlap_rel.add(rel);
            sums.max_overlap_rel = sums.max_overlap_rel.max(rel);
            sums.contacts += 1;
        }
    }
    let wall_pairs = part.wall_pairs();
    for (p, r) in wall_pairs.pairs().iter().zip(wall_pairs.results()) {
        let i = p[0] as usize;
        if !(r.alive && world.owns(i)) {
            continue;
        }
        sums.active.1 += 1;
        sums.force_times_branch.add(r.normal_force_n * (s.radius()[i] - r.overlap_m));
        if r.overlap_m > 0.0 {
            sums.wall_contacts += 1;
            sums.wall_max_overlap_rel = sums.wall_max_overlap_rel.max(r.overlap_m / s.radius()[i]);
            match lateral.get(p[1] as usize).copied().unwrap_or(false) {
                true => sums.lateral_force_n.add(r.normal_force_n),
                false => sums.platen_force_n.add(r.normal_force_n),
            }
        }
    }
    let sums = world.combined(sums, ContactSums::merge)?;
    let contacts = sums.contacts as usize;
    Ok(WorldMeasures {
        mean_overlap_rel: if contacts > 0 { sums.overlap_rel.value() / contacts as f64 } else { 0.0 },
        max_overlap_rel: sums.max_overlap_rel,
        wall_max_overlap_rel: sums.wall_max_overlap_rel,
        lateral_force_n: sums.lateral_force_n.value(),
        platen_force_n: sums.platen_force_n.value(),
        contacts,
        wall_contacts: sums.wall_contacts as usize,
        active: (sums.active.0 as usize, sums.active.1 as usize),
        mean_stress_pa: sums.force_times_branch.value() / (3.0 * volume_m3),
    })
}

/// Unbalanced-force ratio, 0 when no contact carries force (nothing is
/// unbalanced); collective.
pub(crate) fn unbalanced<W: GrowthWorld>(world: &W) -> Result<f64> {
    let f = world.figures()?;
    Ok(if f.mean_contact_force_n == 0.0 { 0.0 } else { f.unbalanced_force_ratio })
}

/// Mean stress of the grains in `volume_m3`, Pa: one third of the trace of
/// Σ f⊗l / V over the contacts (l the branch vector: centre to centre, or
/// centre to contact point against a wall; only the normal force has a
/// trace); collective.
pub(crate) fn mean_stress<W: GrowthWorld>(world: &W, volume_m3: f64) -> Result<f64> {
    Ok(measure(world, &[], volume_m3)?.mean_stress_pa)
}

/// The porosity of the whole world's spheres over `container` (exact
/// volumes inside it, summed exactly); collective.
fn porosity<W: GrowthWorld>(world: &W, container: &Container) -> Result<f64> {
    let s = world.part().spheres();
    let mine: ExactSum = (0..s.len())
        .filter(|&i| world.owns(i))
        .map(|i| container.sphere_volume_inside(&s.position()[i], s.radius()[i]))
        .collect();
    let solid = world.combined(mine, |a, b| a.merge(&b))?.value();
    Ok(1.0 - solid / container.volume())
}

/// Sums over the spheres by their coordination number z (sphere and wall
/// contacts): of R³, of R³ for z ≥ 3 (the load-bearing skeleton), and the
/// count and Σ z of the spheres with z ≥ 2 (not rattlers).
#[derive(Default, Serialize, Deserialize)]
struct CoordinationSums {
    volume: ExactSum,
    skeleton_volume: ExactSum,
    not_rattlers: u64,
    not_rattlers_z: u64,
}

impl CoordinationSums {
    fn of<W: GrowthWorld>(world: &W) -> Result<CoordinationSums> {
        let (part, mut sums) = (world.part(), CoordinationSums::default());
        let z = part.coordination_numbers();
        for (i, &k) in z.iter().enumerate().filter(|&(i, _)| world.owns(i)) {
            let volume = part.spheres().radius()[i].powi(3);
            sums.volume.add(volume);
            if k >= 3 {
                sums.skeleton_volume.add(volume);
            }
            if k >= 2 {
                sums.not_rattlers += 1;
                sums.not_rattlers_z += k as u64;
            }
        }
        world.combined(sums, |a, b| {
            a.volume.merge(&b.volume);
            a.skeleton_volume.merge(&b.skeleton_volume);
            a.not_rattlers += b.not_rattlers;
            a.not_rattlers_z += b.not_rattlers_z;
        })
    }
}

/// The shear forces of the frictional contacts of the whole world, by pair,
/// on rank 0 (`None` elsewhere); collective.
fn shear_forces<W: GrowthWorld>(world: &W) -> Result<Option<Vec<ContactShear>>> {
    let pairs = world.part().sphere_pairs();
    let mine = pairs
        .pairs()
        .iter()
        .zip(pairs.results().iter().zip(pairs.states()))
        .filter(|(p, _)| world.owns(p[0] as usize))
        .filter_map(|(p, (r, st))| {
            let st = st.as_ref().filter(|st| r.alive && st.shear_force != Vec3::zeros())?;
            let (a, b) = (world.global_index(p[0] as usize) as u32, world.global_index(p[1] as usize) as u32);
            let (spheres, sign) = if a < b { ([a, b], 1.0) } else { ([b, a], -1.0) };
            Some(ContactShear { spheres, shear_force_n: sign * st.shear_force })
        })
        .collect();
    growth_world::all_on_first(world, mine, |c| c.spheres)
}

/// The frictionless law of the densification.
pub(crate) fn frictionless_law() -> CohesiveFrictional {
    CohesiveFrictional { friction: false, rolling: false, twisting: false, cohesion: false, viscous: false }
}

struct Grower<'a, W> {
    world: W,
    /// The user column of the final radii ([`growth_world::FINAL_RADIUS`]).
    final_radius: usize,
    /// Spheres of the whole world.
    count: usize,
    r_max_final: f64,
    factor: f64,
    reference: Vec<Vec3>,
    grown_since_rebuild_m: f64,
    skin_m: f64,
    rebuilds_seen: u64,
    options: &'a DensifyOptions,
    lateral: Vec<bool>,
    friction: f64,
    /// Volume of the container, m³.
    volume_m3: f64,
}

impl<W: GrowthWorld> Grower<'_, W> {
    /// Every radius at `factor` of its final size, with its mass, and the
    /// time step of the smallest (collective).
    fn set_factor(&mut self, factor: f64) -> Result<()> {
        let old = self.factor;
        self.factor = factor;
        let rho = self.options.density_kg_m3;
        for i in 0..self.world.part().spheres().len() {
            let r = self.world.part().spheres().columns().row(i)[self.final_radius] * factor;
            self.world.set_sphere_size(i, r, 4.0 / 3.0 * PI * r * r * r * rho);
        }
        self.grown_since_rebuild_m += ((factor - old) * self.r_max_final).max(0.0);
        let dt = growth_world::smallest(&self.world, self.world.part().p_wave_time_step_s())?;
        self.world.set_time_step(self.options.time_step_factor * dt);
        Ok(())
    }

    fn rebuild(&mut self) -> Result<()> {
        self.world.rebuild_pairs()?;
        self.new_reference();
        Ok(())
    }

    fn new_reference(&mut self) {
        self.reference = self.world.part().spheres().position().to_vec();
        self.grown_since_rebuild_m = 0.0;
        self.rebuilds_seen = self.world.part().timings().rebuilds;
    }

    fn advance(&mut self) -> Result<()> {
        if self.world.part().timings().rebuilds != self.rebuilds_seen {
            // The engine rebuilt on its own (its skin test): new reference.
            self.new_reference();
        }
        let positions = self.world.part().spheres().position();
        let moved = (positions.iter().zip(&self.reference).enumerate())
            .filter(|&(i, _)| self.world.owns(i))
            .map(|(_, (x, x0))| (x - x0).norm_squared())
            .fold(0.0, f64::max);
        let moved = growth_world::largest(&self.world, moved)?.sqrt();
        if 2.0 * moved + 2.0 * self.grown_since_rebuild_m >= self.skin_m {
            self.rebuild()?;
        }
        self.world.step()
    }

    /// Sets the friction coefficient of the materials: the law takes it from
    /// them at every step, so existing contacts cap their shear force at the
    /// new limit in their next step.
    fn set_friction(&mut self, mu: f64) -> Result<()> {
        self.friction = mu;
        for m in 0..self.world.part().materials().len() {
            self.world.set_material_friction(m as u32, mu)?;
        }
        Ok(())
    }

    fn report(&self, stage: &'static str, mean_overlap_rel: f64, unbalanced_force: f64) -> Progress {
        Progress {
            stage,
            step: self.steps(),
            radius_factor: self.factor,
            mean_overlap_rel,
            unbalanced_force,
            friction: self.friction,
        }
    }

    /// Frictional compaction (after YADE's compaction scripts, with radius
    /// growth in place of moving walls). The radii grow under friction,
    /// the growth rate servoed to the mean stress: `compaction_growth` ×
    /// (1 − p/p_c), so the packing is held at the compaction stress p_c
    /// once it jams. Every `friction_interval` steps at that stress (p
    /// within 10 % of p_c) the friction is multiplied by `friction_decay`:
    /// the packing slides into a denser state and the servo grows the radii
    /// again, until they reach their final size (the target porosity).
    /// There the packing is still at about p_c but creeping under the
    /// lowered friction; the starting friction is given back, which stops
    /// the creep (at the lowered friction it would rearrange, at fixed
    /// volume, until the grains float). Returns false if the friction fell
    /// below `min_friction` before the final size (the target is denser than
    /// the frictionless jammed packing): the friction is then 0 and the
    /// caller grows the rest of the way by overlap, as without friction.
    fn compact_with_friction(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<bool> {
        let o = self.options;
        let p_target = o.compaction_stress_rel * o.young_pa;
        let n = self.count as f64;
        let mut last_lowering = self.steps();
        while self.factor < 1.0 {
            let m = self.measures()?;
            let ((contacts, wall_contacts), p) = (m.active, m.mean_stress_pa);
            // A gas of grains (less than one contact per grain, carrying
            // almost no stress) grows fast; once they touch, the rate follows
            // the stress error. The stress test matters for a coarse graded
            // sample: its large grains jam with so few contacts, the small
            // ones rattling in their voids, that the count alone called it a
            // gas at several times the compaction stress.
            let rate = if ((2 * contacts + wall_contacts) as f64) < n && p < GAS_STRESS_FRACTION * p_target {
                o.fast_growth
            } else {
                o.compaction_growth * (1.0 - p / p_target).clamp(-1.0, 1.0)
            };
            for _ in 0..10 {
                let f = (self.factor * (1.0 + rate)).min(1.0);
                self.set_factor(f)?;
                self.advance()?;
            }
            if self.steps() - last_lowering >= o.friction_interval && (p / p_target - 1.0).abs() < 0.1 {
                let mu = self.friction * o.friction_decay;
                if mu < o.min_friction {
                    self.set_friction(0.0)?;
                    return Ok(false);
                }
                self.set_friction(mu)?;
                last_lowering = self.steps();
            }
            if self.steps() % 1000 < 10 {
                let m = self.measures()?;
                progress(&self.report("compact", m.mean_overlap_rel, unbalanced(&self.world)?));
            }
            if self.cap_reached() {
                return Err(self.not_stable()?);
            }
        }
        self.set_friction(o.friction)?;
        Ok(true)
    }

    fn steps(&self) -> u64 {
        self.world.part().step_count()
    }

    fn measures(&self) -> Result<WorldMeasures> {
        measure(&self.world, &self.lateral, self.volume_m3)
    }

    fn cap_reached(&self) -> bool {
        self.steps() >= self.options.max_steps
    }

    /// Steps until stable (unbalanced force below the limit) or the step
    /// cap; with `watch_floating`, also until the grains float (their mean
    /// stress below [`FLOATING_STRESS_DROP`] of its peak in this settle).
    fn settle(
        &mut self,
        stage: &'static str,
        watch_floating: bool,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<Settled> {
        let mut since_report = 0;
        let mut peak_pa: f64 = 0.0;
        loop {
            for _ in 0..100 {
                self.advance()?;
            }
            let uf = unbalanced(&self.world)?;
            since_report += 100;
            if since_report >= 2000 {
                since_report = 0;
                let m = self.measures()?;
                progress(&self.report(stage, m.mean_overlap_rel, uf));
            }
            if uf < self.options.unbalanced_force {
                return Ok(Settled::Stable);
            }
            if watch_floating {
                let now_pa = mean_stress(&self.world, self.volume_m3)?;
                peak_pa = peak_pa.max(now_pa);
                if now_pa < FLOATING_STRESS_DROP * peak_pa {
                    return Ok(Settled::Floating { peak_pa, now_pa });
                }
            }
            if self.cap_reached() {
                return Ok(Settled::StepCap);
            }
        }
    }

    /// The refusal of a packing still not stable at the step cap (collective).
    fn not_stable(&self) -> Result<PackError> {
        Ok(PackError::NotStable {
            stage: "densify".into(),
            steps: self.steps(),
            unbalanced: unbalanced(&self.world)?,
            limit: self.options.unbalanced_force,
            hint: "raise the step cap or the damping, or loosen the target porosity".into(),
        })
    }
}

/// What a densification gives: the packing, what was reached and the shear
/// forces of its contacts (none without friction).
pub type Densified = (Packing, DensifyReport, Vec<ContactShear>);

/// What a densification gives on each rank: the packing and its shear
/// forces on rank 0 (`None` elsewhere), and on every rank what was reached.
type Grown = (Option<(Packing, Vec<ContactShear>)>, DensifyReport);

/// Densifies `cloud` (single spheres, no overlaps, radii a0 times
/// `final_radii`) inside `container` by growing the radii to `final_radii`
/// and settling, to `target_porosity` ± the tolerance (see the module
/// documentation). A frictionless growth whose grains float is made again
/// as a frictional compaction from [`DensifyOptions::fallback_friction`]
/// (refused with [`PackError::Floating`] when that is 0).
pub fn densify(
    container: &Container,
    cloud: &Packing,
    final_radii: &[f64],
    target_porosity: f64,
    options: &DensifyOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Densified> {
    let task = Task { container, spheres: Some((cloud, final_radii)), target_porosity };
    let (grown, report) = densify_with(&task, options, &growth_world::Alone, progress)?;
    let (packing, shear) = grown.expect("one world gives its packing");
    Ok((packing, report, shear))
}

/// [`densify`] on the ranks of `comm` (collective): rank 0 passes the
/// cloud and the final radii (`spheres`), the others `None`, and every rank
/// the same container, porosity and options. Rank 0 cuts the domain and
/// sends each rank the spheres it is to own; each rank builds and steps
/// only its part, with ghost copies of its neighbours'. Rank 0 gets the
/// packing, report and shear forces, to the bits of [`densify`] alone; the
/// others `None`. A refusal is every rank's (the others get rank 0's as
/// [`PackError::Ranks`]).
pub fn densify_on_ranks<C: Comm>(
    container: &Container,
    spheres: Option<(&Packing, &[f64])>,
    target_porosity: f64,
    options: &DensifyOptions,
    comm: &C,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Option<Densified>> {
    let task = Task { container, spheres, target_porosity };
    let (grown, report) = densify_with(&task, options, &growth_world::OnRanks { comm }, progress)?;
    Ok(grown.map(|(packing, shear)| (packing, report, shear)))
}

/// What is densified: the spheres (where they are held) in their container,
/// to this porosity.
struct Task<'a> {
    container: &'a Container,
    spheres: Option<growth_world::Spheres<'a>>,
    target_porosity: f64,
}

/// [`densify`], with the world the grains grow in made by `placing`.
fn densify_with<P: Placing>(
    task: &Task,
    options: &DensifyOptions,
    placing: &P,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Grown> {
    let fallback = options.fallback_friction;
    if !(fallback >= 0.0 && fallback.is_finite()) {
        return Err(PackError::invalid("fallback friction", fallback, "must be a non-negative number"));
    }
    let first = densify_once(task, options, placing, progress);
    let floated_after_steps = match &first {
        Err(PackError::Floating { steps, .. }) => *steps,
        Ok((_, report)) if !report.jammed => report.steps,
        _ => return first,
    };
    if options.friction > 0.0 || fallback == 0.0 {
        return first;
    }
    progress(&Progress {
        stage: "restart",
        step: floated_after_steps,
        radius_factor: f64::NAN,
        mean_overlap_rel: f64::NAN,
        unbalanced_force: f64::NAN,
        friction: fallback,
    });
    let frictional = DensifyOptions { friction: fallback, ..options.clone() };
    let (grown, mut report) = densify_once(task, &frictional, placing, progress)?;
    report.frictional_fallback = true;
    report.steps += floated_after_steps;
    Ok((grown, report))
}

/// The plan of the spheres `(cloud, final_radii)`: their count, the radius
/// factor the cloud starts at, the range of the final radii and the skin.
fn plan_of((cloud, final_radii): growth_world::Spheres) -> Plan {
    let r_max_final = final_radii.iter().copied().fold(0.0, f64::max);
    let r_min_final = final_radii.iter().copied().fold(f64::INFINITY, f64::min);
    let start_factor = cloud.radii.iter().zip(final_radii).map(|(a, b)| a / b).fold(f64::INFINITY, f64::min).min(1.0);
    // The skin: a tenth of the largest radius (at least a fifth of the smallest).
    let skin_m = (0.1 * r_max_final).max(0.2 * r_min_final) * start_factor;
    Plan { count: cloud.len(), start_factor, final_radius_range_m: (r_max_final, r_min_final), skin_m, cut: None }
}

/// Refuses a task or options that cannot be densified.
fn check(task: &Task, (cloud, final_radii): growth_world::Spheres, options: &DensifyOptions) -> Result<()> {
    check_porosity("porosity", task.target_porosity)?;
    task.container.validate()?;
    if cloud.clump.iter().any(|c| *c >= 0) {
        return Err(PackError::invalid(
            "triad fraction",
            format!("{} spheres in triads", cloud.clumped_spheres()),
            "densification by radius expansion takes single spheres only; use the deposit or cloud method for triads",
        ));
    }
    if cloud.len() != final_radii.len() || cloud.is_empty() {
        return Err(PackError::invalid(
            "particles",
            cloud.len(),
            format!("needs one final radius per sphere ({} given)", final_radii.len()),
        ));
    }
    for (name, v, lo, hi) in [
        ("densify damping", options.damping, 0.0, 0.999),
        ("densify unbalanced force", options.unbalanced_force, 1e-9, 10.0),
        ("max mean overlap", options.max_mean_overlap_rel, 1e-9, 1.0),
        ("porosity tolerance", options.porosity_tolerance, 1e-9, 0.5),
        ("time step factor", options.time_step_factor, 1e-6, 1.0),
        ("compaction stress", options.compaction_stress_rel, 1e-9, 0.1),
        ("compaction growth", options.compaction_growth, 1e-9, 0.1),
        ("friction decay", options.friction_decay, 1e-3, 0.999),
        ("min friction", options.min_friction, 0.0, 10.0),
    ] {
        if !(v >= lo && v <= hi) {
            return Err(PackError::invalid(name, v, format!("must be in [{lo}, {hi}]")));
        }
    }
    if !(options.friction >= 0.0 && options.friction.is_finite()) {
        return Err(PackError::invalid("densify friction", options.friction, "must be a non-negative number"));
    }
    if options.friction_interval == 0 {
        return Err(PackError::invalid("friction interval", 0, "must be at least 1 step"));
    }
    Ok(())
}

/// One densification at the friction of `options`, without fallback.
fn densify_once<P: Placing>(
    task: &Task,
    options: &DensifyOptions,
    placing: &P,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Grown> {
    let mine = task.spheres.map(|spheres| check(task, spheres, options).map(|()| plan_of(spheres)));
    let plan = placing.agree(mine, task.spheres)?;
    let (container, target_porosity) = (task.container, task.target_porosity);
    let law = if options.friction > 0.0 {
        CohesiveFrictional { friction: true, ..frictionless_law() }
    } else {
        frictionless_law()
    };
    let mut frame =
        World::new(law, Settings { gravity: Vec3::zeros(), damping: options.damping, ..Settings::default() });
    let material = frame.add_material(Material::frictional(
        "packing",
        options.density_kg_m3,
        options.young_pa,
        0.3,
        options.friction,
    ))?;
    for wall in container.walls("mould", material) {
        frame.add_wall(wall)?;
    }
    frame.set_skin(plan.skin_m);
    let world = placing.place(Start { frame, material, spheres: task.spheres, plan: &plan })?;
    let final_radius = world.part().spheres().columns().index_of(growth_world::FINAL_RADIUS).expect("placed");
    let (r_max_final, start_factor, skin_m) = (plan.final_radius_range_m.0, plan.start_factor, plan.skin_m);
    let mut g = Grower {
        world,
        final_radius,
        count: plan.count,
        r_max_final,
        factor: start_factor,
        reference: Vec::new(),
        grown_since_rebuild_m: 0.0,
        skin_m,
        rebuilds_seen: 0,
        options,
        lateral: container.wall_is_lateral(),
        friction: options.friction,
        volume_m3: container.volume(),
    };
    g.set_factor(start_factor)?;
    g.rebuild()?;

    // Frictional compaction to the final radii (or until the friction is gone).
    if options.friction > 0.0 {
        g.compact_with_friction(progress)?;
    }

    // Grow.
    let limit = options.max_mean_overlap_rel;
    let mut overlap = 0.0;
    let mut gave_up = false;
    while g.factor < 1.0 {
        let rate = if overlap < 0.1 * limit { options.fast_growth } else { options.slow_growth };
        for _ in 0..10 {
            let f = (g.factor * (1.0 + rate)).min(1.0);
            g.set_factor(f)?;
            g.advance()?;
        }
        let m = g.measures()?;
        overlap = m.mean_overlap_rel;
        if g.steps() % 2000 < 10 {
            progress(&g.report("grow", overlap, f64::NAN));
        }
        if overlap > 2.0 * limit {
            gave_up = true;
            break;
        }
        if g.cap_reached() {
            return Err(g.not_stable()?);
        }
    }

    // Settle, check the porosity, correct. A frictional compaction whose
    // friction ran out grew the rest of the way without it: its friction is
    // given back here too.
    let mut porosity = f64::NAN;
    if !gave_up {
        g.set_friction(options.friction)?;
        for attempt in 0..4 {
            let stage = if attempt == 0 { "settle" } else { "correct" };
            match g.settle(stage, attempt == 0, progress)? {
                Settled::Stable => {}
                Settled::StepCap => return Err(g.not_stable()?),
                Settled::Floating { peak_pa, now_pa } => {
                    return Err(PackError::Floating {
                        target: target_porosity,
                        friction: options.friction,
                        peak_pa,
                        now_pa,
                        steps: g.steps(),
                    })
                }
            }
            porosity = self::porosity(&g.world, container)?;
            if (porosity - target_porosity).abs() <= 0.1 * options.porosity_tolerance || attempt == 3 {
                break;
            }
            let f = g.factor * ((1.0 - target_porosity) / (1.0 - porosity)).cbrt();
            g.set_factor(f)?;
        }
    }
    let m = g.measures()?;
    if gave_up || m.mean_overlap_rel > limit {
        return Err(back_off(&mut g, container, target_porosity, porosity, progress)?);
    }
    if (porosity - target_porosity).abs() > options.porosity_tolerance {
        return Err(PackError::Unreachable {
            target: target_porosity,
            closest: porosity,
            closest_mean_overlap_rel: m.mean_overlap_rel,
            limit,
            detail: format!(
                "the settled packing stays at porosity {porosity:.4} (outside ± {})",
                options.porosity_tolerance
            ),
        });
    }
    let n = plan.count as f64;
    let z = CoordinationSums::of(&g.world)?;
    let load_bearing_fraction = z.skeleton_volume.value() / z.volume.value();
    let mechanical_coordination =
        if z.not_rattlers == 0 { 0.0 } else { z.not_rattlers_z as f64 / z.not_rattlers as f64 };
    let report = DensifyReport {
        porosity,
        steps: g.steps(),
        unbalanced_force: unbalanced(&g.world)?,
        mean_overlap_rel: m.mean_overlap_rel,
        max_overlap_rel: m.max_overlap_rel,
        wall_max_overlap_rel: m.wall_max_overlap_rel,
        mould_pressure_pa: m.lateral_force_n / container.lateral_area(),
        platen_pressure_pa: 0.5 * m.platen_force_n / container.base_area(),
        mean_coordination: (2 * m.contacts + m.wall_contacts) as f64 / n,
        radius_correction: g.factor,
        load_bearing_fraction,
        mechanical_coordination,
        rattler_fraction: 1.0 - z.not_rattlers as f64 / n,
        mean_stress_pa: m.mean_stress_pa,
        final_friction: g.friction,
        jammed: load_bearing_fraction >= 0.5 && m.lateral_force_n > 0.0,
        frictional_fallback: false,
    };
    let grown = growth_world::packing(&g.world)?.zip(shear_forces(&g.world)?);
    Ok((grown, report))
}

/// The target needs unphysical overlaps: shrink the radii until the mean
/// overlap is within the limit and report the porosity reached there
/// (collective: `Err` when the ranks could not go on).
fn back_off<W: GrowthWorld>(
    g: &mut Grower<W>,
    container: &Container,
    target: f64,
    porosity_at_target: f64,
    progress: &mut dyn FnMut(&Progress),
) -> Result<PackError> {
    let limit = g.options.max_mean_overlap_rel;
    let at_target = g.measures()?.mean_overlap_rel;
    let porosity_then =
        if porosity_at_target.is_finite() { porosity_at_target } else { porosity(&g.world, container)? };
    let mut closest = (porosity_then, at_target);
    for _ in 0..8 {
        let m = g.measures()?.mean_overlap_rel;
        // Affine estimate: the overlaps change by about 2·Δa·R.
        let f = g.factor * (1.0 - 0.5 * (m - 0.9 * limit).max(0.1 * limit));
        g.set_factor(f)?;
        let settled = g.settle("back off", false, progress)? == Settled::Stable;
        let now = g.measures()?.mean_overlap_rel;
        closest = (porosity(&g.world, container)?, now);
        if (settled && now <= limit) || g.cap_reached() {
            break;
        }
    }
    Ok(PackError::Unreachable {
        target,
        closest: closest.0,
        closest_mean_overlap_rel: closest.1,
        limit,
        detail: format!(
            "at porosity {porosity_then:.4} the grains overlap by {:.2} % of R on average (limit {:.2} %)",
            100.0 * at_target,
            100.0 * limit
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::spheres::Motion;

    /// One sphere pressed by δ into each face of a cube: six wall forces
    /// F = kn·δ (kn = E·R against a wall) with branch R − δ, so the mean
    /// stress is 6·F·(R − δ) / (3·L³).
    #[test]
    fn mean_stress_of_a_sphere_squeezed_in_a_cube() {
        let (r, delta, young) = (1e-3, 1e-5, 17e6);
        let l = 2.0 * (r - delta);
        let container = Container::cuboid([l, l, l]).unwrap();
        let mut world =
            World::new(frictionless_law(), Settings { gravity: Vec3::zeros(), dt_s: 1e-7, ..Settings::default() });
        let mat = world.add_material(Material::frictional("m", 2500.0, young, 0.3, 0.0)).unwrap();
        let centre = Vec3::new(0.5 * l, 0.5 * l, 0.5 * l);
        world.add_sphere(centre, r, mat, Vec3::zeros(), Vec3::zeros(), Motion::Free).unwrap();
        for wall in container.walls("cube", mat) {
            world.add_wall(wall).unwrap();
        }
        world.step();
        let force = young * r * delta;
        let expected = 6.0 * force * (r - delta) / (3.0 * l * l * l);
        let got = mean_stress(&world, container.volume()).unwrap();
        assert!((got / expected - 1.0).abs() < 1e-9, "mean stress {got} Pa, expected {expected} Pa");
    }
}
