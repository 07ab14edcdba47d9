//! Makes the `jawad` packing (10000 one-size grains, porosity 0.3767,
//! cylinder D = 37 mm, H = 80 mm) once and prints the time and what was
//! reached: `cargo run --release -p dem-packing --example jawad [-- N [OUT]]`.
//! `PACK_CASE=porter` makes the `porter` packing instead (10000 graded
//! grains, D = 30 mm, H = 60 mm, frictional compaction from 0.4).
//! With N < 10000 the cylinder is shrunk by (N/10000)^(1/3), keeping the
//! grain size and D/d (for quick trials); OUT (default out/jawad) receives
//! packing.csv and summary.json.

use dem_packing::{pack, Container, PackSpec};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(10000, |s| s.parse().expect("N must be an integer"));
    let out = args.get(2).cloned().unwrap_or_else(|| "out/jawad".into());
    let porter = std::env::var("PACK_CASE").is_ok_and(|c| c == "porter");
    let mut spec = if porter { PackSpec::porter() } else { PackSpec::jawad() };
    let (d, h) = if porter { (0.030, 0.06) } else { (0.037, 0.08) };
    let k = (n as f64 / 10000.0).cbrt();
    spec.container = Container::cylinder(d * k, h * k).expect("valid cylinder");
    spec.particles = Some(n);
    if let Some(p) = args.get(3) {
        spec.porosity = Some(p.parse().expect("porosity"));
    }
    // Tuning knobs for trials (not needed for the benchmark).
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().expect("a number"));
    let d = &mut spec.densify;
    let knobs = [
        ("PACK_DAMPING", &mut d.damping),
        ("PACK_DT_FACTOR", &mut d.time_step_factor),
        ("PACK_SLOW_GROWTH", &mut d.slow_growth),
        ("PACK_FAST_GROWTH", &mut d.fast_growth),
        ("PACK_FRICTION", &mut d.friction),
        ("PACK_STRESS", &mut d.compaction_stress_rel),
        ("PACK_COMPACTION_GROWTH", &mut d.compaction_growth),
        ("PACK_DECAY", &mut d.friction_decay),
    ];
    for (key, field) in knobs {
        if let Some(v) = env(key) {
            *field = v;
        }
    }
    if let Some(v) = env("PACK_INTERVAL") {
        spec.densify.friction_interval = v as u64;
    }
    let start = Instant::now();
    let result = pack(&spec, &mut |p| {
        eprintln!(
            "{:>8} {:<9} a = {:.5} mean overlap {:.5} R, unbalanced {:.4}, friction {:.4}  [{:.1} s]",
            p.step,
            p.stage,
            p.radius_factor,
            p.mean_overlap_rel,
            p.unbalanced_force,
            p.friction,
            start.elapsed().as_secs_f64()
        )
    });
    match result {
        Ok(r) => {
            r.write(std::path::Path::new(&out)).expect("cannot write the packing");
            println!("{}", serde_json::to_string_pretty(&r.summary).unwrap());
            println!("threads: {}", rayon::current_num_threads());
        }
        Err(e) => {
            eprintln!("error: {e} [{:.1} s]", start.elapsed().as_secs_f64());
            std::process::exit(2);
        }
    }
}
