//! Broad-phase benchmark: `find_pairs` on a dense, packing-like cloud.
//!
//! Spheres of radius 1 mm on a cubic lattice of spacing 2.05 mm, each centre
//! jittered uniformly by up to ±0.02 mm per axis (seeded), margin 0.1 mm:
//! every sphere has its 6 lattice neighbours within reach. 10 000 and
//! 100 000 spheres, both implementations, on 1 rayon thread and on the
//! default pool (one thread per core). Results: `docs/performance.md`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use dem_contact::broad_phase::BroadPhaseKind;
use dem_contact::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;

const RADIUS_M: f64 = 1e-3;
const SPACING_M: f64 = 2.05e-3;
const JITTER_M: f64 = 0.02e-3;
const MARGIN_M: f64 = 0.1e-3;

/// The first `n` sites of a jittered cubic lattice (m), in lattice order.
fn lattice(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let side = (n as f64).cbrt().ceil() as usize;
    let mut jitter = || rng.random_range(-JITTER_M..=JITTER_M);
    (0..n)
        .map(|k| {
            let (x, y, z) = (k % side, (k / side) % side, k / (side * side));
            Vec3::new(x as f64 * SPACING_M + jitter(), y as f64 * SPACING_M + jitter(), z as f64 * SPACING_M + jitter())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let pools = [rayon::ThreadPoolBuilder::new().num_threads(1).build(), rayon::ThreadPoolBuilder::new().build()];
    let pools: Vec<_> = pools.into_iter().filter_map(Result::ok).collect();
    for n in [10_000, 100_000] {
        let positions = lattice(n, 42);
        let radii = vec![RADIUS_M; n];
        let active = vec![true; n];
        let mut pairs = Vec::new();
        BroadPhaseKind::default().build().find_pairs(&positions, &radii, &active, MARGIN_M, &mut pairs);
        eprintln!("{n} spheres: {} pairs within reach", pairs.len());
        let mut group = c.benchmark_group(format!("find_pairs/{n}"));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(if n > 10_000 { 3 } else { 2 }));
        for pool in &pools {
            let threads = pool.current_num_threads();
            for kind in BroadPhaseKind::ALL {
                let mut bp = kind.build();
                let mut pairs = Vec::new();
                let id = BenchmarkId::new(kind.as_str(), format!("{threads}t"));
                group.bench_function(id, |b| {
                    pool.install(|| {
                        b.iter(|| {
                            bp.find_pairs(&positions, &radii, &active, MARGIN_M, &mut pairs);
                            black_box(pairs.len())
                        })
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
