//! Cost of one step of a bed of spheres settled under gravity in a box
//! (2 mm spheres, E = 2.16e6 Pa, the cohesive-frictional law with rolling
//! resistance, no bonds): the baseline for speed work.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dem_contact::law::CohesiveFrictional;
use dem_contact::{Material, Vec3};
use dem_core::spheres::Motion;
use dem_core::wall::box_faces;
use dem_core::{Settings, World};

/// A bed of `n` spheres of radius 1 mm dropped from a loose lattice into a box and settled.
fn settled_bed(n: usize) -> World<CohesiveFrictional> {
    let r = 1e-3;
    let side = ((n as f64 * 4.19e-9 / 0.3).cbrt()).max(4.0 * r);
    let mut world = World::new(CohesiveFrictional::default(), Settings { damping: 0.4, ..Settings::default() });
    let mut m = Material::frictional("glass", 2500.0, 2.16e6, 0.3, 0.5);
    m.rolling_friction = 0.05;
    m.rolling_stiffness = 2.0;
    m.twisting_friction = Some(0.05);
    m.twisting_stiffness = Some(2.0);
    let mat = world.add_material(m).expect("valid material");
    let per_row = ((side / (2.2 * r)).floor() as usize).max(1);
    for k in 0..n {
        let (ix, iy, iz) = (k % per_row, (k / per_row) % per_row, k / (per_row * per_row));
        // A small deterministic jitter breaks the lattice symmetry.
        let jitter = 0.05 * r * (((k * 7919) % 13) as f64 / 13.0 - 0.5);
        let p = Vec3::new(
            (ix as f64 + 0.5) * 2.2 * r + jitter,
            (iy as f64 + 0.5) * 2.2 * r - jitter,
            (iz as f64 + 0.5) * 2.2 * r,
        );
        world.add_sphere(p, r, mat, Vec3::zeros(), Vec3::zeros(), Motion::Free).expect("valid sphere");
    }
    let height = 2.0 * side.max((n / (per_row * per_row) + 1) as f64 * 2.2 * r);
    for wall in
        box_faces("box", &Vec3::zeros(), &Vec3::new(per_row as f64 * 2.2 * r, per_row as f64 * 2.2 * r, height), mat)
    {
        world.add_wall(wall).expect("valid wall");
    }
    world.set_time_step(0.5 * world.p_wave_time_step_s());
    for _ in 0..3000 {
        world.step();
    }
    world
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step_settled_bed");
    group.sample_size(10);
    for n in [2000usize, 10000] {
        let mut world = settled_bed(n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| b.iter(|| world.step()));
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
