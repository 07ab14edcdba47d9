//! A packing densified on P ranks (threads standing in for MPI processes,
//! `dem_core::domain::comm::LocalCluster`), rank 0 making the cloud and
//! each rank building and stepping only its part, is the packing made
//! alone, to the bit: the centres, the radii, every figure of the summary
//! and the shear forces, on rank 0, for P = 1, 2 and 3, frictionless and by
//! the frictional compaction; the other ranks get nothing; and a refusal is
//! every rank's.

use dem_core::domain::comm::{Comm, LocalCluster};
use dem_packing::{pack, pack_on_ranks, Container, Method, PackError, PackResult, PackSpec, Psd};

/// Everything a packing gives but its wall time, as bits.
fn bits(r: &PackResult) -> (Vec<u64>, String, Vec<u64>) {
    let p = &r.packing;
    let mut spheres: Vec<u64> = p.radii.iter().map(|x| x.to_bits()).collect();
    spheres.extend(p.positions.iter().flat_map(|x| x.iter().map(|v| v.to_bits())));
    let summary = dem_packing::Summary { wall_time_s: 0.0, ..r.summary.clone() };
    let summary = format!("{:?}", serde_json::to_value(&summary).unwrap());
    let shear = r
        .shear_forces
        .iter()
        .flat_map(|c| c.spheres.iter().map(|&i| i as u64).chain(c.shear_force_n.iter().map(|v| v.to_bits())))
        .collect();
    (spheres, summary, shear)
}

/// `spec` packed on `ranks` ranks: what each rank got.
fn on_ranks(spec: &PackSpec, ranks: usize) -> Vec<Result<Option<PackResult>, PackError>> {
    let threads: Vec<_> = LocalCluster::ranks(ranks)
        .into_iter()
        .map(|comm| {
            let spec = spec.clone();
            std::thread::spawn(move || pack_on_ranks(&spec, &comm as &dyn Comm, &mut |_| {}))
        })
        .collect();
    threads.into_iter().map(|t| t.join().expect("a rank")).collect()
}

/// Rank 0 gets the packing alone, and the others nothing, on 1, 2 and 3 ranks.
fn same_on_every_rank_count(spec: &PackSpec) -> PackResult {
    let alone = pack(spec, &mut |_| {}).expect("the packing alone");
    for ranks in 1..=3 {
        for (rank, r) in on_ranks(spec, ranks).into_iter().enumerate() {
            let r = r.unwrap_or_else(|e| panic!("rank {rank} of {ranks}: {e}"));
            match (rank, r) {
                (0, Some(r)) => assert!(bits(&r) == bits(&alone), "{ranks} ranks: another packing than alone"),
                (0, None) => panic!("{ranks} ranks: rank 0 got no packing"),
                (_, r) => assert!(r.is_none(), "rank {rank} of {ranks} got a packing"),
            }
        }
    }
    alone
}

/// A tall cylinder (the slabs cut along its axis) of one size, without friction.
#[test]
fn a_frictionless_packing_on_one_two_and_three_ranks_is_the_packing_alone() {
    let spec = PackSpec::new(Container::cylinder(0.012, 0.036).unwrap(), Psd::parse("mono").unwrap(), 600, 0.40);
    let alone = same_on_every_rank_count(&spec);
    assert!((alone.summary.porosity - 0.40).abs() <= 0.005, "{:?}", alone.summary);
    assert!(alone.shear_forces.is_empty());
}

/// A graded sample in a tall box by the frictional compaction: friction
/// lowered and given back, contact shear forces kept.
#[test]
fn a_frictional_compaction_on_one_two_and_three_ranks_is_the_packing_alone() {
    let container = Container::cuboid([0.01, 0.01, 0.03]).unwrap();
    let mut spec = PackSpec::new(container, Psd::parse("loguniform:4e-4:8e-4").unwrap(), 500, 0.42);
    spec.densify.friction = 0.4;
    let alone = same_on_every_rank_count(&spec);
    assert!(alone.summary.jammed && !alone.shear_forces.is_empty(), "{:?}", alone.summary);
}

/// Deposition is refused on ranks, on every rank alike; too many ranks for
/// the domain are refused with the number that fits.
#[test]
fn what_cannot_be_packed_on_ranks_is_refused_on_every_rank() {
    let mut spec = PackSpec::new(Container::cylinder(0.012, 0.036).unwrap(), Psd::parse("mono").unwrap(), 600, 0.40);
    spec.method = Method::Deposit;
    for r in on_ranks(&spec, 2) {
        let e = r.expect_err("refused").to_string();
        assert!(e.contains("method = deposit"), "{e}");
    }
    let short = PackSpec::new(Container::cuboid([0.01, 0.01, 0.01]).unwrap(), Psd::parse("mono").unwrap(), 40, 0.40);
    for r in on_ranks(&short, 3) {
        let e = r.expect_err("refused").to_string();
        assert!(e.contains("3 ranks") && e.contains("ranks or fewer"), "{e}");
    }
}
