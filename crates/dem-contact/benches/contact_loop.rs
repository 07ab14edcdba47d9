//! Throughput of the cohesive-frictional law alone on plain arrays: one
//! geometry + kinematics + law evaluation per contact, as in the engine's
//! inner loop, without any world.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dem_contact::geometry::{sphere_sphere, BodyMotion};
use dem_contact::law::CohesiveFrictional;
use dem_contact::{ContactKinematics, ContactLaw, Material, PairInfo, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bench_law(c: &mut Criterion) {
    let n = 100_000;
    let r = 1e-3;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut material = Material::frictional("sand", 2500.0, 2.16e6, 0.3, 0.5);
    material.rolling_friction = 0.05;
    material.rolling_stiffness = 2.0;
    let law = CohesiveFrictional::default();
    let bodies: Vec<(BodyMotion, BodyMotion)> = (0..n)
        .map(|_| {
            let dir = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
                .normalize();
            let a = BodyMotion {
                center: Vec3::zeros(),
                velocity: Vec3::new(1e-3, 0.0, 0.0),
                angular_velocity: Vec3::new(0.0, 0.1, 0.0),
            };
            let b = BodyMotion::at_rest(dir * (2.0 * r - 1e-6 * rng.random_range(0.0..1.0)));
            (a, b)
        })
        .collect();
    let info = PairInfo {
        material_1: &material,
        material_2: &material,
        radius_1_m: r,
        radius_2_m: r,
        reduced_mass_kg: 5e-6,
        with_wall: false,
    };
    let mut states: Vec<_> = bodies
        .iter()
        .map(|(a, b)| {
            let g = sphere_sphere(&a.center, r, &b.center, r).expect("distinct centres");
            law.new_contact(&info, &ContactKinematics::new(g, a, b))
        })
        .collect();
    let mut group = c.benchmark_group("cohesive_frictional_law");
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("100k_contacts", |bench| {
        bench.iter(|| {
            let mut sum = Vec3::zeros();
            for ((a, b), state) in bodies.iter().zip(states.iter_mut()) {
                let g = sphere_sphere(&a.center, r, &b.center, r).expect("distinct centres");
                let kin = ContactKinematics::new(g, a, b);
                sum += law.compute(&info, &kin, state, 1e-6).force_on_1;
            }
            sum
        })
    });
    group.finish();
}

criterion_group!(benches, bench_law);
criterion_main!(benches);
