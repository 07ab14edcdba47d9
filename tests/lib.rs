//! End-to-end physics tests live in `tests/tests/*.rs`, one file per topic;
//! this library holds the helpers they share: building small worlds,
//! sphere masses, walls, fits and comparisons.

pub mod user_laws;

use dem_contact::law::CohesiveFrictional;
use dem_contact::{ContactLaw, Material, Vec3};
use dem_core::spheres::Motion;
use dem_core::{Settings, Wall, WallShape, World};

/// Density of the test material, kg/m³ (glass).
pub const DENSITY: f64 = 2500.0;
/// Young's modulus of the test material, Pa (soft, so the time step is large).
pub const YOUNG: f64 = 1e7;
/// Radius of the test spheres, m.
pub const RADIUS: f64 = 0.01;

/// Settings with this gravity, Cundall damping and time step (no domain,
/// default skin and relative velocity).
pub fn settings(gravity: Vec3, damping: f64, dt_s: f64) -> Settings {
    Settings { gravity, damping, dt_s, ..Settings::default() }
}

/// Settings without gravity or damping.
pub fn free_space(dt_s: f64) -> Settings {
    settings(Vec3::zeros(), 0.0, dt_s)
}

/// Standard gravity along −z, m/s².
pub fn gravity() -> Vec3 {
    Vec3::new(0.0, 0.0, -9.81)
}

/// A world with `law`, `settings` and a single material; returns the world and the material index.
pub fn world_with<L: ContactLaw>(law: L, settings: Settings, material: Material) -> (World<L>, u32) {
    let mut world = World::new(law, settings);
    let m = world.add_material(material).expect("valid material");
    (world, m)
}

/// A cohesive-frictional world (all parts of the law on) with one material.
pub fn cf_world(settings: Settings, material: Material) -> (World<CohesiveFrictional>, u32) {
    world_with(CohesiveFrictional::default(), settings, material)
}

/// The test material: glass-like density, `YOUNG`, ks/kn = `stiffness_ratio`, friction `friction`.
pub fn material(stiffness_ratio: f64, friction: f64) -> Material {
    Material::frictional("test", DENSITY, YOUNG, stiffness_ratio, friction)
}

/// Mass of a sphere, kg.
pub fn sphere_mass(radius_m: f64, density: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3) * density
}

/// Adds a free sphere.
pub fn add_free<L: ContactLaw>(world: &mut World<L>, x: Vec3, r: f64, mat: u32, v: Vec3, w: Vec3) -> usize {
    world.add_sphere(x, r, mat, v, w, Motion::Free).expect("valid sphere")
}

/// Adds a sphere that moves at velocity `v` and ignores forces.
pub fn add_prescribed<L: ContactLaw>(world: &mut World<L>, x: Vec3, r: f64, mat: u32, v: Vec3) -> usize {
    world.add_sphere(x, r, mat, v, Vec3::zeros(), Motion::Prescribed).expect("valid sphere")
}

/// Adds the infinite floor plane z = `z` (normal +z) and returns its index.
pub fn add_floor<L: ContactLaw>(world: &mut World<L>, z: f64, mat: u32) -> usize {
    let shape = WallShape::Plane { point: Vec3::new(0.0, 0.0, z), normal: Vec3::z(), bounds: None };
    world.add_wall(Wall::new("floor", shape, mat)).expect("valid wall")
}

/// Adds the six faces of the box [min, max] and returns their indices.
pub fn add_box<L: ContactLaw>(world: &mut World<L>, min: Vec3, max: Vec3, mat: u32) -> Vec<usize> {
    dem_core::wall::box_faces("box", &min, &max, mat)
        .into_iter()
        .map(|w| world.add_wall(w).expect("valid wall"))
        .collect()
}

/// Linear-spring normal stiffness of two spheres, N/m: 2·E1R1·E2R2/(E1R1 + E2R2).
pub fn pair_kn(e1: f64, r1: f64, e2: f64, r2: f64) -> f64 {
    2.0 * e1 * r1 * e2 * r2 / (e1 * r1 + e2 * r2)
}

/// Damping ratio of a restitution coefficient: ζ = −ln e / sqrt(π² + ln² e).
pub fn zeta(e: f64) -> f64 {
    let l = e.ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Duration of a linear spring–dashpot impact, s: π / sqrt(k/m − (c/2m)²), c = 2ζ·sqrt(k·m).
pub fn contact_duration(k: f64, m_reduced: f64, e: f64) -> f64 {
    let c = 2.0 * zeta(e) * (k * m_reduced).sqrt();
    std::f64::consts::PI / (k / m_reduced - (c / (2.0 * m_reduced)).powi(2)).sqrt()
}

/// |a − b| / |b|.
pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Least-squares line through (x, y): (slope, intercept).
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    assert_eq!(x.len(), y.len());
    assert!(x.len() >= 2);
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

/// Times at which the sampled signal `(t, y)` changes sign, by linear
/// interpolation between the samples: (first rise through 0, last fall through 0).
pub fn contact_window(samples: &[(f64, f64)]) -> Option<(f64, f64)> {
    let cross = |a: &(f64, f64), b: &(f64, f64)| a.0 + (b.0 - a.0) * (0.0 - a.1) / (b.1 - a.1);
    let start = samples.windows(2).find(|w| w[0].1 <= 0.0 && w[1].1 > 0.0).map(|w| cross(&w[0], &w[1]))?;
    let end = samples.windows(2).rev().find(|w| w[0].1 > 0.0 && w[1].1 <= 0.0).map(|w| cross(&w[0], &w[1]))?;
    Some((start, end))
}

/// Bit patterns of every sphere's position, velocity and angular velocity.
pub fn state_bits<L: ContactLaw>(world: &World<L>) -> Vec<u64> {
    let s = world.spheres();
    s.position()
        .iter()
        .chain(s.velocity())
        .chain(s.angular_velocity())
        .flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
        .collect()
}
