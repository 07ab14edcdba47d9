//! Densification to a target porosity inside rigid walls, by radius
//! expansion with friction switched off.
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
//! Pairs are rebuilt by this module whenever the radii grown since the
//! last rebuild plus the largest displacement could have used up the
//! Verlet skin, so no contact is missed while radii change.

use crate::container::Container;
use crate::error::{PackError, Result};
use crate::fit::check_porosity;
use crate::packing::Packing;
use dem_contact::law::CohesiveFrictional;
use dem_contact::{Material, Vec3};
use dem_core::spheres::Motion;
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
    /// Friction coefficient during the growth (0: frictionless, the
    /// default; a positive value jams the packing looser, for targets
    /// above the frictionless jammed porosity of the distribution).
    pub friction: f64,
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
    /// The grains form a load-bearing network: a mould pressure and at
    /// least half of the solid volume in the skeleton. False when the
    /// target is looser than the jammed packing of this distribution under
    /// this friction: the grains then float, barely touching.
    pub jammed: bool,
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
}

pub(crate) fn measure(world: &World<CohesiveFrictional>, lateral: &[bool]) -> WorldMeasures {
    let s = &world.spheres;
    let mut m = WorldMeasures::default();
    let mut sum = 0.0;
    for (p, r) in world.sphere_pairs.pairs.iter().zip(&world.sphere_pairs.results) {
        if r.law.alive && r.overlap_m > 0.0 {
            let rel = r.overlap_m / s.radius[p[0] as usize].min(s.radius[p[1] as usize]);
            sum += rel;
            m.max_overlap_rel = m.max_overlap_rel.max(rel);
            m.contacts += 1;
        }
    }
    if m.contacts > 0 {
        m.mean_overlap_rel = sum / m.contacts as f64;
    }
    for (p, r) in world.wall_pairs.pairs.iter().zip(&world.wall_pairs.results) {
        if r.law.alive && r.overlap_m > 0.0 {
            m.wall_contacts += 1;
            m.wall_max_overlap_rel = m.wall_max_overlap_rel.max(r.overlap_m / s.radius[p[0] as usize]);
            if lateral.get(p[1] as usize).copied().unwrap_or(false) {
                m.lateral_force_n += r.law.normal_force_n;
            } else {
                m.platen_force_n += r.law.normal_force_n;
            }
        }
    }
    m
}

/// Unbalanced-force ratio, 0 when no contact carries force (nothing is unbalanced).
pub(crate) fn unbalanced(world: &World<CohesiveFrictional>) -> f64 {
    if world.mean_contact_force_n() == 0.0 {
        0.0
    } else {
        world.unbalanced_force_ratio()
    }
}

/// The frictionless law of the densification.
pub(crate) fn frictionless_law() -> CohesiveFrictional {
    CohesiveFrictional { friction: false, rolling: false, twisting: false, cohesion: false, viscous: false }
}

struct Grower<'a> {
    world: World<CohesiveFrictional>,
    final_radii: Vec<f64>,
    r_max_final: f64,
    factor: f64,
    reference: Vec<Vec3>,
    grown_since_rebuild_m: f64,
    skin_m: f64,
    rebuilds_seen: u64,
    options: &'a DensifyOptions,
    lateral: Vec<bool>,
}

impl Grower<'_> {
    fn set_factor(&mut self, factor: f64) {
        let old = self.factor;
        self.factor = factor;
        let rho = self.options.density_kg_m3;
        let s = &mut self.world.spheres;
        for i in 0..s.len() {
            let r = self.final_radii[i] * factor;
            let m = 4.0 / 3.0 * PI * r * r * r * rho;
            s.radius[i] = r;
            s.mass[i] = m;
            s.body_mass[i] = m;
            s.inertia[i] = 0.4 * m * r * r;
        }
        self.grown_since_rebuild_m += ((factor - old) * self.r_max_final).max(0.0);
        self.world.settings.dt_s = self.options.time_step_factor * self.world.p_wave_time_step_s();
    }

    fn rebuild(&mut self) {
        self.world.rebuild_pairs();
        self.reference.clone_from(&self.world.spheres.position);
        self.grown_since_rebuild_m = 0.0;
        self.rebuilds_seen = self.world.timings.rebuilds;
    }

    fn advance(&mut self) {
        if self.world.timings.rebuilds != self.rebuilds_seen {
            // The engine rebuilt on its own (its skin test): new reference.
            self.reference.clone_from(&self.world.spheres.position);
            self.grown_since_rebuild_m = 0.0;
            self.rebuilds_seen = self.world.timings.rebuilds;
        }
        let moved = self
            .world
            .spheres
            .position
            .iter()
            .zip(&self.reference)
            .map(|(x, x0)| (x - x0).norm_squared())
            .fold(0.0, f64::max)
            .sqrt();
        if 2.0 * moved + 2.0 * self.grown_since_rebuild_m >= self.skin_m {
            self.rebuild();
        }
        self.world.step();
    }

    fn steps(&self) -> u64 {
        self.world.step_count
    }

    fn measures(&self) -> WorldMeasures {
        measure(&self.world, &self.lateral)
    }

    fn cap_reached(&self) -> bool {
        self.steps() >= self.options.max_steps
    }

    /// Steps until stable (unbalanced force below the limit); false at the step cap.
    fn settle(&mut self, stage: &'static str, progress: &mut dyn FnMut(&Progress)) -> bool {
        let mut since_report = 0;
        loop {
            for _ in 0..100 {
                self.advance();
            }
            let uf = unbalanced(&self.world);
            since_report += 100;
            if since_report >= 2000 {
                since_report = 0;
                let m = self.measures();
                progress(&Progress {
                    stage,
                    step: self.steps(),
                    radius_factor: self.factor,
                    mean_overlap_rel: m.mean_overlap_rel,
                    unbalanced_force: uf,
                });
            }
            if uf < self.options.unbalanced_force {
                return true;
            }
            if self.cap_reached() {
                return false;
            }
        }
    }

    fn not_stable(&self) -> PackError {
        PackError::NotStable {
            stage: "densify".into(),
            steps: self.steps(),
            unbalanced: unbalanced(&self.world),
            limit: self.options.unbalanced_force,
            hint: "raise the step cap or the damping, or loosen the target porosity".into(),
        }
    }

    fn packing(&self) -> Packing {
        let s = &self.world.spheres;
        Packing { positions: s.position.clone(), radii: s.radius.clone(), clump: vec![-1; s.len()] }
    }
}

/// Densifies `cloud` (single spheres, no overlaps, radii a0 times
/// `final_radii`) inside `container` by growing the radii to `final_radii`
/// and settling, to `target_porosity` ± the tolerance (see the module
/// documentation). Returns the packing and what was reached.
pub fn densify(
    container: &Container,
    cloud: &Packing,
    final_radii: &[f64],
    target_porosity: f64,
    options: &DensifyOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Packing, DensifyReport)> {
    check_porosity("porosity", target_porosity)?;
    container.validate()?;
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
    ] {
        if !(v >= lo && v <= hi) {
            return Err(PackError::invalid(name, v, format!("must be in [{lo}, {hi}]")));
        }
    }

    if !(options.friction >= 0.0 && options.friction.is_finite()) {
        return Err(PackError::invalid("densify friction", options.friction, "must be a non-negative number"));
    }
    let law = if options.friction > 0.0 {
        CohesiveFrictional { friction: true, ..frictionless_law() }
    } else {
        frictionless_law()
    };
    let mut world = World::new(
        law,
        Settings { gravity: Vec3::zeros(), damping: options.damping, dt_s: 0.0, skin_m: 0.0, domain: None },
    );
    let material = world.add_material(Material::frictional(
        "packing",
        options.density_kg_m3,
        options.young_pa,
        0.3,
        options.friction,
    ))?;
    for (x, r) in cloud.positions.iter().zip(&cloud.radii) {
        world.add_sphere(*x, *r, material, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
    }
    for wall in container.walls("mould", material) {
        world.add_wall(wall)?;
    }
    let r_max_final = final_radii.iter().copied().fold(0.0, f64::max);
    let r_min_final = final_radii.iter().copied().fold(f64::INFINITY, f64::min);
    let start_factor = cloud.radii.iter().zip(final_radii).map(|(a, b)| a / b).fold(f64::INFINITY, f64::min).min(1.0);
    // The skin: a tenth of the largest radius (at least a fifth of the smallest).
    let skin_m = (0.1 * r_max_final).max(0.2 * r_min_final) * start_factor;
    world.settings.skin_m = skin_m;
    let mut g = Grower {
        world,
        final_radii: final_radii.to_vec(),
        r_max_final,
        factor: start_factor,
        reference: Vec::new(),
        grown_since_rebuild_m: 0.0,
        skin_m,
        rebuilds_seen: 0,
        options,
        lateral: container.wall_is_lateral(),
    };
    g.set_factor(start_factor);
    g.rebuild();

    // Grow.
    let limit = options.max_mean_overlap_rel;
    let mut overlap = 0.0;
    let mut gave_up = false;
    while g.factor < 1.0 {
        let rate = if overlap < 0.1 * limit { options.fast_growth } else { options.slow_growth };
        for _ in 0..10 {
            let f = (g.factor * (1.0 + rate)).min(1.0);
            g.set_factor(f);
            g.advance();
        }
        let m = g.measures();
        overlap = m.mean_overlap_rel;
        if g.steps() % 2000 < 10 {
            progress(&Progress {
                stage: "grow",
                step: g.steps(),
                radius_factor: g.factor,
                mean_overlap_rel: overlap,
                unbalanced_force: f64::NAN,
            });
        }
        if overlap > 2.0 * limit {
            gave_up = true;
            break;
        }
        if g.cap_reached() {
            return Err(g.not_stable());
        }
    }

    // Settle, check the porosity, correct.
    let mut porosity = f64::NAN;
    if !gave_up {
        for attempt in 0..4 {
            if !g.settle(if attempt == 0 { "settle" } else { "correct" }, progress) {
                return Err(g.not_stable());
            }
            let p = g.packing();
            porosity = p.porosity(container);
            if (porosity - target_porosity).abs() <= 0.1 * options.porosity_tolerance || attempt == 3 {
                break;
            }
            let f = g.factor * ((1.0 - target_porosity) / (1.0 - porosity)).cbrt();
            g.set_factor(f);
        }
    }
    let m = g.measures();
    if gave_up || m.mean_overlap_rel > limit {
        return Err(back_off(&mut g, container, target_porosity, porosity, progress));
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
    let n = g.world.spheres.len() as f64;
    let z = g.world.coordination_numbers();
    let volume = |i: usize| g.world.spheres.radius[i].powi(3);
    let skeleton: f64 = (0..z.len()).filter(|&i| z[i] >= 3).map(volume).sum();
    let load_bearing_fraction = skeleton / (0..z.len()).map(volume).sum::<f64>();
    let report = DensifyReport {
        porosity,
        steps: g.steps(),
        unbalanced_force: unbalanced(&g.world),
        mean_overlap_rel: m.mean_overlap_rel,
        max_overlap_rel: m.max_overlap_rel,
        wall_max_overlap_rel: m.wall_max_overlap_rel,
        mould_pressure_pa: m.lateral_force_n / container.lateral_area(),
        platen_pressure_pa: 0.5 * m.platen_force_n / container.base_area(),
        mean_coordination: (2 * m.contacts + m.wall_contacts) as f64 / n,
        radius_correction: g.factor,
        load_bearing_fraction,
        jammed: load_bearing_fraction >= 0.5 && m.lateral_force_n > 0.0,
    };
    Ok((g.packing(), report))
}

/// The target needs unphysical overlaps: shrink the radii until the mean
/// overlap is within the limit and report the porosity reached there.
fn back_off(
    g: &mut Grower,
    container: &Container,
    target: f64,
    porosity_at_target: f64,
    progress: &mut dyn FnMut(&Progress),
) -> PackError {
    let limit = g.options.max_mean_overlap_rel;
    let at_target = g.measures().mean_overlap_rel;
    let porosity_then =
        if porosity_at_target.is_finite() { porosity_at_target } else { g.packing().porosity(container) };
    let mut closest = (porosity_then, at_target);
    for _ in 0..8 {
        let m = g.measures().mean_overlap_rel;
        // Affine estimate: the overlaps change by about 2·Δa·R.
        let f = g.factor * (1.0 - 0.5 * (m - 0.9 * limit).max(0.1 * limit));
        g.set_factor(f);
        let settled = g.settle("back off", progress);
        let now = g.measures().mean_overlap_rel;
        closest = (g.packing().porosity(container), now);
        if (settled && now <= limit) || g.cap_reached() {
            break;
        }
    }
    PackError::Unreachable {
        target,
        closest: closest.0,
        closest_mean_overlap_rel: closest.1,
        limit,
        detail: format!(
            "at porosity {porosity_then:.4} the grains overlap by {:.2} % of R on average (limit {:.2} %)",
            100.0 * at_target,
            100.0 * limit
        ),
    }
}
