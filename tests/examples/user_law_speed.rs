//! How fast a law of one's own runs, against the built-in law, on a settled
//! bed of spheres, one thread, in one run:
//!
//! ```sh
//! cargo run --release -p dem-tests --example user_law_speed [-- SPHERES]
//! ```
//!
//! The bed: SPHERES (default 10 000) spheres of radius 1 mm with the bench
//! bed's material (`dem bench`: E = 2.16e6 Pa, ks/kn 0.3, friction 0.5,
//! rolling and twisting η = 0.05, β = 2, damping 0.4), dropped from a loose
//! lattice into a box and settled with the built-in law until the
//! unbalanced-force ratio is below 0.01 (as `dem bench` settles). Its
//! positions then start three worlds: the built-in law, a law that
//! implements `compute` only, and one that lends its frictional part to the
//! built-in SIMD step (`dem_tests::user_laws`). After 200 untimed steps each,
//! rounds of 300 steps run the three in turn; the ratios are the medians of
//! the rounds' ratios. The three must end on the same bits of positions and
//! velocities (exit 1 if not).

use dem_contact::law::{CalciteBond, CohesiveFrictional};
use dem_contact::{ContactLaw, Material, Vec3};
use dem_core::spheres::Motion;
use dem_core::wall::box_faces;
use dem_core::{Settings, StopCriteria, World};
use dem_tests::state_bits;
use dem_tests::user_laws::{ComputeOnly, Delegating, OneAtATime};
use std::time::Instant;

const RADIUS_M: f64 = 1e-3;
const ROUNDS: usize = 7;
const STEPS_PER_ROUND: usize = 300;

fn material() -> Material {
    Material {
        rolling_friction: 0.05,
        rolling_stiffness: 2.0,
        twisting_friction: Some(0.05),
        twisting_stiffness: Some(2.0),
        ..Material::frictional("beads", 2500.0, 2.16e6, 0.3, 0.5)
    }
}

/// A world of `law` with spheres at `centres` in a box `size` (m).
fn world<L: ContactLaw>(law: L, centres: &[Vec3], size: Vec3) -> World<L> {
    let mut world = World::new(law, Settings { damping: 0.4, ..Settings::default() });
    let mat = world.add_material(material()).expect("valid material");
    for c in centres {
        world.add_sphere(*c, RADIUS_M, mat, Vec3::zeros(), Vec3::zeros(), Motion::Free).expect("valid sphere");
    }
    for wall in box_faces("box", &Vec3::zeros(), &size, mat) {
        world.add_wall(wall).expect("valid wall");
    }
    world.set_time_step(0.5 * world.p_wave_time_step_s());
    world
}

/// Centres on a loose lattice (spacing 2.2 R, jittered, every other layer
/// shifted by half a spacing so that it falls into the hollows of the one
/// below) filling a square base.
fn lattice(n: usize) -> (Vec<Vec3>, Vec3) {
    let per_row = ((n as f64 / 2.0).cbrt().ceil() as usize).max(2);
    let spacing = 2.2 * RADIUS_M;
    let centres = (0..n)
        .map(|k| {
            let (i, j, l) = (k % per_row, (k / per_row) % per_row, k / (per_row * per_row));
            let jitter = 0.05 * RADIUS_M * (((k * 7919) % 13) as f64 / 13.0 - 0.5);
            let shift = if l % 2 == 1 { 0.5 * spacing } else { 0.0 };
            Vec3::new(
                (i as f64 + 0.5) * spacing + shift + jitter,
                (j as f64 + 0.5) * spacing + shift - jitter,
                (l as f64 + 0.5) * spacing,
            )
        })
        .collect::<Vec<_>>();
    let width = (per_row as f64 + 0.5) * spacing;
    let height = (n / (per_row * per_row) + 2) as f64 * spacing * 1.5;
    (centres, Vec3::new(width, width, height))
}

fn time_steps<L: ContactLaw>(world: &mut World<L>, steps: usize) -> f64 {
    let start = Instant::now();
    for _ in 0..steps {
        world.step();
    }
    start.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(10_000, |a| a.parse().expect("SPHERES: a whole number"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a thread pool");
    pool.install(|| {
        let (centres, size) = lattice(n);
        let mut settling = world(CohesiveFrictional::default(), &centres, size);
        let settle = StopCriteria {
            unbalanced_force: Some(0.01),
            max_steps: Some(100_000),
            check_every: 200,
            ..StopCriteria::default()
        };
        settling.run(&settle, |_| {});
        let settled = settling.spheres().position().to_vec();
        let mut builtin = world(CohesiveFrictional::default(), &settled, size);
        let mut compute_only = world(ComputeOnly::default(), &settled, size);
        let mut delegating = world(Delegating::default(), &settled, size);
        let mut calcite = world(CalciteBond::default(), &settled, size);
        let mut calcite_scalar = world(OneAtATime(CalciteBond::default()), &settled, size);
        time_steps(&mut builtin, 200);
        time_steps(&mut compute_only, 200);
        time_steps(&mut delegating, 200);
        time_steps(&mut calcite, 200);
        time_steps(&mut calcite_scalar, 200);
        let bridges = calcite.cement(1.0, true);
        calcite_scalar.cement(1.0, true);
        let mut ratios = [(); 4].map(|_| Vec::new());
        let mut builtin_s = Vec::new();
        for _ in 0..ROUNDS {
            let b = time_steps(&mut builtin, STEPS_PER_ROUND);
            let others = [
                time_steps(&mut compute_only, STEPS_PER_ROUND),
                time_steps(&mut delegating, STEPS_PER_ROUND),
                time_steps(&mut calcite, STEPS_PER_ROUND),
                time_steps(&mut calcite_scalar, STEPS_PER_ROUND),
            ];
            for (ratio, t) in ratios.iter_mut().zip(others) {
                ratio.push(t / b);
            }
            builtin_s.push(b);
        }
        let [ratio_compute_only, ratio_delegating, ratio_calcite, ratio_calcite_scalar] = ratios;
        let contacts = builtin.sphere_pairs().results().iter().filter(|r| r.alive).count();
        let us = median(builtin_s) / (STEPS_PER_ROUND * n) as f64 * 1e6;
        println!("{n} spheres, {contacts} sphere contacts, one thread, {ROUNDS} rounds of {STEPS_PER_ROUND} steps");
        println!("built-in law:               {us:.3} µs per particle-step (median)");
        println!("compute only / built-in:    {:.3} (median of the rounds)", median(ratio_compute_only));
        println!("delegating / built-in:      {:.3} (median of the rounds)", median(ratio_delegating));
        println!("calcite bond ({bridges} bridges), its lanes / built-in:      {:.3}", median(ratio_calcite));
        println!("calcite bond, one contact at a time / built-in: {:.3}", median(ratio_calcite_scalar));
        let same = state_bits(&builtin) == state_bits(&compute_only)
            && state_bits(&builtin) == state_bits(&delegating)
            && state_bits(&calcite) == state_bits(&calcite_scalar);
        println!("same bits after {} steps: {same}", 200 + ROUNDS * STEPS_PER_ROUND);
        if !same {
            std::process::exit(1);
        }
    });
}
