//! The cost of the domain decomposition on one machine without MPI: the
//! bench bed of `dem bench` (read from a CSV that `dem bench --bed-out`
//! wrote) stepped as one world, as one rank of a decomposed world, and as
//! P ranks that are threads of this process (each with a one-thread pool,
//! as MPI ranks would be).
//!
//! cargo run --release -p dem-cli --example domain_overhead -- BED.csv N STEPS [P...]

use dem_cli::bench::{bed, bed_file};
use dem_core::domain::comm::{LocalCluster, SingleRank};
use dem_core::domain::DomainWorld;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, path, n, steps, ranks @ ..] = args.as_slice() else {
        panic!("usage: domain_overhead BED.csv N STEPS [P...]");
    };
    let n: usize = n.parse().expect("N");
    let steps: usize = steps.parse().expect("STEPS");
    let side = bed::box_side_m(n);
    let size = [side, side, 2.0 * side];
    let positions = bed_file::read(path.as_ref(), n, size).expect("the bed");
    let build = || bed::world_from_positions(&positions, size, bed::Order::Morton);
    let one_thread = || rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();

    let alone = one_thread().install(|| {
        let mut world = build();
        world.step();
        let start = Instant::now();
        for _ in 0..steps {
            world.step();
        }
        start.elapsed().as_secs_f64()
    });
    println!("one world, 1 thread: {:.3} s ({:.3} us per particle-step)", alone, 1e6 * alone / (n * steps) as f64);
    let single = one_thread().install(|| {
        let mut world = DomainWorld::scatter(build(), SingleRank).unwrap();
        world.step().unwrap();
        let start = Instant::now();
        for _ in 0..steps {
            world.step().unwrap();
        }
        start.elapsed().as_secs_f64()
    });
    println!("one rank: {:.3} s, {:.3} of the world alone", single, single / alone);
    for p in ranks {
        let p: usize = p.parse().expect("P");
        let threads: Vec<_> = LocalCluster::ranks(p)
            .into_iter()
            .map(|comm| {
                let world = build();
                std::thread::spawn(move || {
                    one_thread().install(|| {
                        let mut world = DomainWorld::scatter(world, comm).unwrap();
                        world.step().unwrap();
                        let start = Instant::now();
                        for _ in 0..steps {
                            world.step().unwrap();
                        }
                        (start.elapsed().as_secs_f64(), world.owned_count(), world.ghost_count())
                    })
                })
            })
            .collect();
        let results: Vec<_> = threads.into_iter().map(|t| t.join().unwrap()).collect();
        let slowest = results.iter().map(|r| r.0).fold(0.0, f64::max);
        let parts: Vec<String> = results.iter().map(|r| format!("{} + {} ghosts", r.1, r.2)).collect();
        println!(
            "{p} ranks (threads): {slowest:.3} s, speed-up {:.2} over one world ({})",
            alone / slowest,
            parts.join(", ")
        );
    }
}
