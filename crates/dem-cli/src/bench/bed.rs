//! The benchmark bed of issue 5: spheres of radius 1 mm dropped from a random
//! loose cloud (solid fraction 0.3 in a cube of side L) into a box of base
//! L × L and height 2L, and settled under gravity.

use dem_contact::law::CohesiveFrictional;
use dem_contact::{Material, Vec3};
use dem_core::spheres::Motion;
use dem_core::wall::box_faces;
use dem_core::{Settings, StopCriteria, StopReason, World};
use dem_packing::cloud::PlacementGrid;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Radius of every sphere of the bed, m.
pub const RADIUS_M: f64 = 1e-3;

/// Solid fraction of the cloud the bed settles from.
const CLOUD_SOLID_FRACTION: f64 = 0.3;

/// Positions tried per sphere when making the cloud.
const MAX_ATTEMPTS: usize = 100_000;

/// Side L of the box base, m: a cube of side L holds `n` spheres at solid fraction 0.3.
pub fn box_side_m(n: usize) -> f64 {
    let sphere_volume = 4.0 / 3.0 * std::f64::consts::PI * RADIUS_M.powi(3);
    (n as f64 * sphere_volume / CLOUD_SOLID_FRACTION).cbrt()
}

/// The bed's material: glass-like beads with rolling and twisting resistance, no bonds.
pub fn material() -> Material {
    let mut m = Material::frictional("beads", 2500.0, 2.16e6, 0.3, 0.5);
    m.rolling_friction = 0.05;
    m.rolling_stiffness = 2.0;
    m.twisting_friction = Some(0.05);
    m.twisting_stiffness = Some(2.0);
    m
}

/// How the spheres are laid out in memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Along a Morton curve over cells of one diameter (neighbours close in memory).
    Morton,
    /// As made (the random cloud's order) or as read.
    Input,
}

/// A world with spheres at `positions` (centres, m) in the box [0, size] (m),
/// stored in `order`.
pub fn world_from_positions(positions: &[Vec3], size_m: [f64; 3], order: Order) -> World<CohesiveFrictional> {
    let mut world = World::new(CohesiveFrictional::default(), Settings { damping: 0.4, ..Settings::default() });
    let mat = world.add_material(material()).expect("the bed material is valid");
    let indices: Vec<usize> = match order {
        Order::Morton => dem_core::ordering::morton_order(positions, 2.0 * RADIUS_M),
        Order::Input => (0..positions.len()).collect(),
    };
    for i in indices {
        world.add_sphere(positions[i], RADIUS_M, mat, Vec3::zeros(), Vec3::zeros(), Motion::Free).expect("finite");
    }
    let [lx, ly, lz] = size_m;
    for wall in box_faces("box", &Vec3::zeros(), &Vec3::new(lx, ly, lz), mat) {
        world.add_wall(wall).expect("the box walls are valid");
    }
    world.set_time_step(0.5 * world.p_wave_time_step_s());
    world
}

/// Centres of the spheres of `world` still alive, m.
pub fn centres(world: &World<CohesiveFrictional>) -> Vec<Vec3> {
    let s = world.spheres();
    (0..s.len()).filter(|&i| s.alive()[i]).map(|i| s.position()[i]).collect()
}

/// `copies` × `copies` copies of the bed at `positions` (box base side
/// `side_m`), side by side in x and y.
pub fn replicate(positions: &[Vec3], side_m: f64, copies: usize) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(positions.len() * copies * copies);
    for a in 0..copies {
        for b in 0..copies {
            let offset = Vec3::new(a as f64 * side_m, b as f64 * side_m, 0.0);
            out.extend(positions.iter().map(|x| x + offset));
        }
    }
    out
}

/// Random centres of `n` non-overlapping spheres in the cube [0, L]³ (wholly inside it).
pub fn random_cloud(n: usize, seed: u64) -> Result<Vec<Vec3>, String> {
    let side = box_side_m(n);
    let (lo, hi) = (RADIUS_M, side - RADIUS_M);
    let mut grid = PlacementGrid::new([Vec3::zeros(), Vec3::repeat(side)], RADIUS_M, n);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut positions = Vec::with_capacity(n);
    for k in 0..n {
        let placed = (0..MAX_ATTEMPTS).find_map(|_| {
            let x = Vec3::new(rng.random_range(lo..hi), rng.random_range(lo..hi), rng.random_range(lo..hi));
            grid.is_free(&x, RADIUS_M).then_some(x)
        });
        let Some(x) = placed else {
            return Err(format!("could not place sphere {k} of {n} in the cloud after {MAX_ATTEMPTS} attempts"));
        };
        grid.insert(x, RADIUS_M);
        positions.push(x);
    }
    Ok(positions)
}

/// Settles `world` until the unbalanced-force ratio is below `threshold` or
/// `max_steps` steps were done; `each_check` sees the world every 200 steps.
pub fn settle(
    world: &mut World<CohesiveFrictional>,
    threshold: f64,
    max_steps: u64,
    mut each_check: impl FnMut(&World<CohesiveFrictional>),
) -> StopReason {
    let criteria = StopCriteria {
        unbalanced_force: Some(threshold),
        max_steps: Some(max_steps),
        check_every: 200,
        ..StopCriteria::default()
    };
    world.run(&criteria, |w| {
        if w.step_count().is_multiple_of(200) {
            each_check(w);
        }
    })
}
