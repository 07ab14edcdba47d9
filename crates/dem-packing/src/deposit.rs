//! Gravity deposition: the grains (single spheres and triads) are placed as
//! a loose cloud in the container extended upwards as far as needed, then
//! fall under gravity with friction and Cundall damping until the
//! unbalanced-force ratio is below its limit. The bed must end inside the
//! container. Its porosity is measured over the container cut at the bed's
//! surface (the mean, over columns one largest diameter wide, of the
//! highest grain top).

use crate::cloud::{cloud, CloudOptions};
use crate::container::{sphere_volume, Container};
use crate::densify::{measure, unbalanced, Progress};
use crate::error::{PackError, Result};
use crate::packing::Packing;
use crate::triad::Body;
use dem_contact::law::CohesiveFrictional;
use dem_contact::{Material, Vec3};
use dem_core::spheres::{Motion, NO_CLUMP};
use dem_core::{Settings, World};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Options of [`deposit`] (defaults: the glass beads of case 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepositOptions {
    /// Young's modulus, Pa.
    pub young_pa: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// ks/kn.
    pub stiffness_ratio: f64,
    /// Sliding friction coefficient, grains and walls.
    pub friction: f64,
    /// Rolling friction η.
    pub rolling_friction: f64,
    /// Rolling stiffness β.
    pub rolling_stiffness: f64,
    /// Cundall local damping.
    pub damping: f64,
    /// Porosity of the loose cloud the grains fall from.
    pub fill_porosity: f64,
    /// Settled when the unbalanced-force ratio is below this.
    pub unbalanced_force: f64,
    /// Cap on simulated time, s.
    pub max_time_s: f64,
    /// Time step as a fraction of the P-wave estimate.
    pub time_step_factor: f64,
}

impl Default for DepositOptions {
    fn default() -> Self {
        DepositOptions {
            young_pa: 2.16e6,
            density_kg_m3: 2500.0,
            stiffness_ratio: 0.3,
            friction: 0.5,
            rolling_friction: 0.05,
            rolling_stiffness: 2.0,
            damping: 0.4,
            fill_porosity: 0.75,
            unbalanced_force: 0.01,
            max_time_s: 10.0,
            time_step_factor: 0.5,
        }
    }
}

/// What a deposition reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DepositReport {
    /// Porosity of the bed (container cut at the surface).
    pub porosity: f64,
    /// Height of the bed's surface above the floor, m.
    pub bed_height_m: f64,
    /// Steps simulated.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_time_s: f64,
    /// Unbalanced-force ratio at the end.
    pub unbalanced_force: f64,
    /// Mean sphere–sphere overlap relative to the smaller radius.
    pub mean_overlap_rel: f64,
    /// Largest sphere–sphere overlap relative to the smaller radius.
    pub max_overlap_rel: f64,
    /// Mean normal pressure on the side walls, Pa.
    pub mould_pressure_pa: f64,
}

/// Lets `bodies` settle under gravity in `container` (see the module documentation).
pub fn deposit(
    container: &Container,
    bodies: &[Body],
    rng: &mut impl RngExt,
    options: &DepositOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Packing, DepositReport)> {
    container.validate()?;
    if bodies.is_empty() {
        return Err(PackError::invalid("particles", 0, "must be at least 1"));
    }
    if !(options.fill_porosity > 0.0 && options.fill_porosity < 1.0) {
        return Err(PackError::invalid("fill porosity", options.fill_porosity, "must be in (0, 1)"));
    }
    let solid: f64 = bodies.iter().map(|b| b.sphere_count() as f64 * sphere_volume(b.radius_m)).sum();
    let (z0, z1) = container.z_range();
    let fill_height = solid / (1.0 - options.fill_porosity) / container.base_area();
    let fill = container.with_top(z1.max(z0 + fill_height));
    let cloud = cloud(&fill, bodies, rng, &CloudOptions::default())?;

    let law = CohesiveFrictional {
        friction: true,
        rolling: options.rolling_friction > 0.0,
        twisting: false,
        cohesion: false,
        viscous: false,
    };
    let mut world = World::new(law, Settings { damping: options.damping, ..Settings::default() });
    let mut material = Material::frictional(
        "grains",
        options.density_kg_m3,
        options.young_pa,
        options.stiffness_ratio,
        options.friction,
    );
    material.rolling_friction = options.rolling_friction;
    material.rolling_stiffness = options.rolling_stiffness;
    let mat = world.add_material(material)?;
    for members in cloud.clump_members() {
        let centers: Vec<Vec3> = members.iter().map(|&i| cloud.positions[i]).collect();
        let radii: Vec<f64> = members.iter().map(|&i| cloud.radii[i]).collect();
        world.add_clump(&centers, &radii, mat, Vec3::zeros(), Vec3::zeros())?;
    }
    for i in (0..cloud.len()).filter(|&i| cloud.clump[i] < 0) {
        world.add_sphere(cloud.positions[i], cloud.radii[i], mat, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
    }
    for wall in fill.walls("container", mat) {
        world.add_wall(wall)?;
    }
    world.set_time_step(options.time_step_factor * world.p_wave_time_step_s());
    let lateral = container.wall_is_lateral();
    let max_steps = (options.max_time_s / world.settings().dt_s).ceil() as u64;
    let mut uf;
    loop {
        for _ in 0..200 {
            world.step();
        }
        uf = unbalanced(&world)?;
        let (contacts, _) = world.contact_counts();
        if world.step_count().is_multiple_of(4000) {
            let m = measure(&world, &lateral, container.volume())?;
            progress(&Progress {
                stage: "deposit",
                step: world.step_count(),
                radius_factor: 1.0,
                mean_overlap_rel: m.mean_overlap_rel,
                unbalanced_force: uf,
                friction: options.friction,
            });
        }
        if contacts > 0 && uf < options.unbalanced_force {
            break;
        }
        if world.step_count() >= max_steps {
            return Err(PackError::NotStable {
                stage: "deposit".into(),
                steps: world.step_count(),
                unbalanced: uf,
                limit: options.unbalanced_force,
                hint: format!("raise the time cap (now {} s) or the damping", options.max_time_s),
            });
        }
    }

    let s = world.spheres();
    let packing = Packing {
        positions: s.position().to_vec(),
        radii: s.radius().to_vec(),
        clump: s.clump().iter().map(|&c| if c == NO_CLUMP { -1 } else { c as i64 }).collect(),
    };
    let top = packing.positions.iter().zip(&packing.radii).map(|(x, r)| x.z + r).fold(f64::NEG_INFINITY, f64::max);
    if top > z1 + 1e-9 {
        return Err(PackError::invalid(
            "particles",
            packing.len(),
            format!("the settled bed reaches z = {top:.6} m, above the container top {z1:.6} m; use fewer grains or a taller container"),
        ));
    }
    let surface = surface_height(container, &packing);
    let m = measure(&world, &lateral, container.volume())?;
    let bed = container.with_top(surface);
    let bed_lateral_area = container.lateral_area() * (surface - z0) / (z1 - z0);
    let report = DepositReport {
        porosity: packing.porosity(&bed),
        bed_height_m: surface - z0,
        steps: world.step_count(),
        simulated_time_s: world.time_s(),
        unbalanced_force: uf,
        mean_overlap_rel: m.mean_overlap_rel,
        max_overlap_rel: m.max_overlap_rel,
        mould_pressure_pa: m.lateral_force_n / bed_lateral_area.max(f64::MIN_POSITIVE),
    };
    Ok((packing, report))
}

/// Mean over horizontal columns (one largest diameter wide) of the highest grain top, m.
pub fn surface_height(container: &Container, packing: &Packing) -> f64 {
    let [lo, hi] = container.bounds();
    let w = 2.0 * packing.radii.iter().copied().fold(0.0, f64::max);
    let nx = (((hi.x - lo.x) / w).floor() as usize).max(1);
    let ny = (((hi.y - lo.y) / w).floor() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; nx * ny];
    for (x, r) in packing.positions.iter().zip(&packing.radii) {
        let i = (((x.x - lo.x) / (hi.x - lo.x) * nx as f64) as usize).min(nx - 1);
        let j = (((x.y - lo.y) / (hi.y - lo.y) * ny as f64) as usize).min(ny - 1);
        top[j * nx + i] = top[j * nx + i].max(x.z + r);
    }
    let filled: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    filled.iter().sum::<f64>() / filled.len().max(1) as f64
}
