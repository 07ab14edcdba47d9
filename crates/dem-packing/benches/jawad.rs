//! Criterion benchmark of the packing chain on a reduced `jawad` sample:
//! 2000 one-size grains at porosity 0.3767 in the jawad cylinder shrunk by
//! (2000/10000)^(1/3), which keeps the grain size (D/d ≈ 10). Measured:
//! 2.9 s per packing (docs/packing.md).
//! The full 10000-grain packing is timed once by
//! `cargo run --release -p dem-packing --example jawad` (docs/packing.md).

use criterion::{criterion_group, criterion_main, Criterion};
use dem_packing::{pack, Container, PackSpec, Psd};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("pack");
    group.sample_size(10).measurement_time(Duration::from_secs(60));
    // 2000 grains: jawad's cylinder scaled by (2000/10000)^(1/3) keeps d and D/d ≈ 10.
    let k = 0.2f64.cbrt();
    let spec =
        PackSpec::new(Container::cylinder(0.037 * k, 0.08 * k).unwrap(), Psd::Mono { diameter_m: 1e-4 }, 2000, 0.3767);
    group.bench_function("jawad_2000", |b| b.iter(|| pack(&spec, &mut |_| {}).unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
