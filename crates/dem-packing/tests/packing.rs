//! Packings at small N: porosity reached, mass distribution, overlaps,
//! triads, determinism, refusals.

use dem_contact::Vec3;
use dem_packing::cloud::{cloud, CloudOptions};
use dem_packing::io::{read_packing_csv, write_packing_csv};
use dem_packing::psd::sample_mass_passing;
use dem_packing::triad::split_into_bodies;
use dem_packing::{pack, Body, Container, Method, PackError, PackSpec, Packing, Psd};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn quiet() -> impl FnMut(&dem_packing::Progress) {
    |_| {}
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dem-packing-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Packs and checks the porosity, stability and that the spheres stay inside.
fn check_expand(container: Container, psd: Psd, n: usize, target: f64) -> Packing {
    let spec = PackSpec::new(container, psd, n, target);
    let r = pack(&spec, &mut quiet()).unwrap_or_else(|e| panic!("{}: {e}", container.describe()));
    let s = &r.summary;
    assert!((s.porosity - target).abs() <= 0.005, "porosity {} for target {target}", s.porosity);
    // The summary's porosity is the exact one of the packing written.
    assert!((r.packing.porosity(&container) - s.porosity).abs() < 1e-12);
    assert!(s.unbalanced_force < 0.01, "unbalanced {}", s.unbalanced_force);
    assert!(s.mean_overlap_rel <= 0.02, "mean overlap {}", s.mean_overlap_rel);
    assert!(s.jammed, "not jammed: load-bearing fraction {}", s.load_bearing_fraction);
    assert_eq!(r.packing.len(), n);
    // Nothing escaped through a wall (pressed into it by at most a small overlap).
    let r_max = r.packing.radii.iter().copied().fold(0.0, f64::max);
    for (x, &rad) in r.packing.positions.iter().zip(&r.packing.radii) {
        assert!(container.contains_sphere(x, rad - 0.1 * r_max), "sphere at {x:?} left the container");
    }
    r.packing
}

#[test]
fn porosity_reached_in_a_box_one_size() {
    check_expand(Container::cuboid([0.012, 0.012, 0.016]).unwrap(), Psd::parse("mono").unwrap(), 400, 0.40);
}

#[test]
fn porosity_reached_in_a_cylinder_one_size() {
    check_expand(Container::cylinder(0.015, 0.02).unwrap(), Psd::parse("mono").unwrap(), 400, 0.41);
}

#[test]
fn porosity_reached_in_a_box_graded() {
    check_expand(
        Container::cuboid([0.012, 0.012, 0.016]).unwrap(),
        Psd::parse("loguniform:1e-4:3e-4").unwrap(),
        500,
        0.38,
    );
}

#[test]
fn porosity_reached_in_a_cylinder_graded() {
    check_expand(Container::cylinder(0.015, 0.02).unwrap(), Psd::parse("uniform:1e-4:2e-4").unwrap(), 500, 0.39);
}

/// The `porter` sizes (mass log-uniform, d_max/d_min = 6.4) at porosity
/// 0.3767, looser than their frictionless jammed packing: grown without
/// friction the grains float (refused without the fallback); grown by the
/// frictional compaction they jam at the target.
#[test]
fn graded_sample_is_jammed_at_a_loose_target_by_frictional_compaction() {
    let target = 0.3767;
    let container = Container::cylinder(0.016, 0.024).unwrap();
    let mut spec = PackSpec::new(container, Psd::porter(), 1000, target);
    spec.densify.fallback_friction = 0.0;
    let floating = pack(&spec, &mut quiet()).unwrap_err();
    assert!(matches!(floating, PackError::Floating { .. }), "frictionless: {floating}");

    spec.densify.friction = 0.4;
    let r = pack(&spec, &mut quiet()).unwrap();
    let s = &r.summary;
    eprintln!("{}", serde_json::to_string_pretty(s).unwrap());
    // The porosity correction brings it within a tenth of the ±0.005 tolerance.
    assert!((s.porosity - target).abs() <= 0.0005, "porosity {}", s.porosity);
    assert!(s.jammed && s.unbalanced_force < 0.01, "{s:?}");
    // A frictional sphere packing is rigid from the isostatic coordination
    // d + 1 = 4 (3 force components per contact against 6 degrees of freedom
    // per sphere); below it the network would be a mechanism.
    assert!(s.mechanical_coordination > 4.0, "mechanical coordination {}", s.mechanical_coordination);
    assert!(
        s.mean_overlap_rel < 0.01 && s.max_overlap_rel < 0.05,
        "overlaps {} / {}",
        s.mean_overlap_rel,
        s.max_overlap_rel
    );
    // Held at the compaction stress until the radii reach their size, it
    // keeps most of it when the friction is given back.
    let p_c = spec.densify.compaction_stress_rel * spec.densify.young_pa;
    assert!(
        s.mean_stress_pa > 0.5 * p_c && s.mean_stress_pa < 1.2 * p_c,
        "mean stress {} (p_c {p_c})",
        s.mean_stress_pa
    );
    // Static equilibrium: the grains' mean stress equals the walls' (two
    // thirds side pressure, one third floor and top).
    let walls = (2.0 * s.mould_pressure_pa + s.platen_pressure_pa) / 3.0;
    assert!((s.mean_stress_pa - walls).abs() < 0.05 * walls, "grains {} Pa, walls {walls} Pa", s.mean_stress_pa);
    assert_eq!(s.growth_friction_final, 0.4);
    // Nothing escaped through a wall.
    let r_max = r.packing.radii.iter().copied().fold(0.0, f64::max);
    for (x, &rad) in r.packing.positions.iter().zip(&r.packing.radii) {
        assert!(container.contains_sphere(x, rad - 0.1 * r_max), "sphere at {x:?} left the container");
    }
}

/// 1000 grains log-uniform by mass (d_max/d_min = 3) at porosity 0.40 in
/// a box of 15 mm: without friction the grains jam on the way, then creep
/// at fixed volume and lose their stress (they float and never come to
/// rest). That is detected within seconds; `pack` then makes the packing
/// again by the frictional compaction, whose friction runs out before the
/// final size: the rest of the growth is by overlap and the friction is
/// given back, so the packing comes to rest jammed at the target.
#[test]
fn graded_target_where_frictionless_grains_float_is_packed_by_frictional_compaction() {
    let target = 0.40;
    let container = Container::cuboid([0.015; 3]).unwrap();
    let mut spec = PackSpec::new(container, Psd::parse("loguniform:3e-4:9e-4").unwrap(), 1000, target);

    // Without the fallback the floating packing is refused, at once.
    spec.densify.fallback_friction = 0.0;
    let e = pack(&spec, &mut quiet()).unwrap_err();
    let PackError::Floating { target: t, friction, peak_pa, now_pa, steps } = &e else { panic!("{e}") };
    assert_eq!((*t, *friction), (target, 0.0));
    assert!(*now_pa < 0.1 * peak_pa && *steps < 20_000, "{e}");
    assert!(e.to_string().contains("--growth-friction 0.4"), "{e}");

    // With it (the default), the frictional compaction jams it at the target.
    spec.densify.fallback_friction = 0.4;
    let mut stages = Vec::new();
    let r = pack(&spec, &mut |p| stages.push(p.stage)).unwrap();
    let s = &r.summary;
    assert!(stages.contains(&"restart") && stages.contains(&"compact"), "{stages:?}");
    assert!(s.frictional_fallback && s.growth_friction_final == 0.4, "{s:?}");
    assert!((s.porosity - target).abs() <= 0.0005, "porosity {}", s.porosity);
    assert!(s.jammed && s.unbalanced_force < 0.01, "{s:?}");
    assert!(s.mechanical_coordination > 4.0 && s.rattler_fraction < 0.2, "{s:?}");
    // It bears load: the grains' mean stress is the walls' (static equilibrium).
    let walls = (2.0 * s.mould_pressure_pa + s.platen_pressure_pa) / 3.0;
    assert!(s.mean_stress_pa > 1e3, "mean stress {} Pa", s.mean_stress_pa);
    assert!((s.mean_stress_pa - walls).abs() < 0.05 * walls, "grains {} Pa, walls {walls} Pa", s.mean_stress_pa);
    assert!(s.mean_overlap_rel < 0.02 && s.max_overlap_rel < 0.1, "{s:?}");
}

/// With real sizes a count cannot be asked of the expand method, which packs
/// to a porosity (the count, the sizes and the porosity cannot all hold):
/// before, the porosity won and the sizes were scaled by 2.33 without a word.
#[test]
fn real_sizes_with_a_count_are_refused_for_expand() {
    let container = Container::cuboid([0.02; 3]).unwrap();
    let mut spec = PackSpec::new(container, Psd::parse("loguniform:7e-4:2e-3").unwrap(), 1000, 0.4);
    spec.scale_sizes = false;
    let e = pack(&spec, &mut quiet()).unwrap_err().to_string();
    assert!(e.contains("particles = 1000") && e.contains("with real sizes"), "{e}");
}

#[test]
fn sample_follows_a_sieve_curve_by_mass() {
    // A lab gradation (diameter in mm, percent passing by mass).
    let table = "diameter_mm,percent_passing\n0.075,2\n0.15,8\n0.3,30\n0.6,62\n1.18,88\n2.36,100\n";
    let psd = Psd::parse_sieve(table, "test").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // The curve spans d_max/d_min ≈ 60: with its fines, it needs about
    // 11 000 grains to hold one grain in the coarsest sieve interval.
    let d = psd.sample(20000, &mut rng);
    assert!(psd.max_passing_error_points(&d) < 1e-6);
    let few = psd.sample(2000, &mut rng);
    assert!(psd.max_passing_error_points(&few) > 2.0, "2000 grains cannot follow this curve");
    let mut sieves = Vec::new();
    for line in table.lines().skip(1) {
        let (size, pct) = line.split_once(',').unwrap();
        let (size, pct): (f64, f64) = (size.parse::<f64>().unwrap() * 1e-3, pct.parse().unwrap());
        let got = 100.0 * sample_mass_passing(&d, size);
        assert!((got - pct).abs() <= 2.0, "at {size} m: {got:.2} % passing, asked {pct} %");
        sieves.push(size);
    }
    // Between the sieves too (the curve is log-linear there).
    for w in sieves.windows(2) {
        let mid = (w[0] * w[1]).sqrt();
        let (got, want) = (100.0 * sample_mass_passing(&d, mid), 100.0 * psd.mass_passing(mid));
        assert!((got - want).abs() <= 2.0, "at {mid} m: {got:.2} % passing, the curve says {want:.2} %");
    }
}

#[test]
fn sample_follows_log_uniform_and_discrete_mass_fractions() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let porter = Psd::porter();
    let d = porter.sample(3000, &mut rng);
    assert!(porter.max_passing_error_points(&d) <= 2.0);
    for k in 0..=8 {
        let size = 0.07e-3 * (0.45f64 / 0.07).powf(k as f64 / 8.0);
        let (got, want) = (100.0 * sample_mass_passing(&d, size), 100.0 * porter.mass_passing(size));
        assert!((got - want).abs() <= 2.0, "porter at {size:e}: {got:.2} vs {want:.2}");
    }
    // 30 % of the mass in 1 mm grains, 70 % in 2 mm grains: mostly small grains by number.
    let psd = Psd::parse("mass:0.001=0.3,0.002=0.7").unwrap();
    let d = psd.sample(500, &mut rng);
    let got = 100.0 * sample_mass_passing(&d, 0.0015);
    assert!((got - 30.0).abs() <= 2.0, "{got}");
    let small = d.iter().filter(|x| **x < 0.0015).count();
    assert!(small > 350, "by number the small grains dominate: {small}");
}

fn assert_no_overlap(p: &Packing) {
    let o = p.overlaps();
    let r_min = p.radii.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(o.max_rel <= 1e-3, "overlap {} R ({} pairs, R_min {r_min})", o.max_rel, o.pairs);
}

#[test]
fn loose_clouds_have_no_overlaps() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for container in [Container::cuboid([0.02, 0.02, 0.03]).unwrap(), Container::cylinder(0.02, 0.03).unwrap()] {
        let d = Psd::parse("uniform:0.8e-3:1.6e-3").unwrap().sample(1500, &mut rng);
        let bodies = split_into_bodies(&d, 0.5, &mut rng).unwrap();
        let p = cloud(&container, &bodies, &mut rng, &CloudOptions::default()).unwrap();
        assert_eq!(p.len(), 1500);
        assert_no_overlap(&p);
        for (x, r) in p.positions.iter().zip(&p.radii) {
            assert!(container.contains_sphere(x, *r));
        }
    }
}

#[test]
fn cloud_that_cannot_fit_says_so() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let bodies = vec![Body { radius_m: 1e-3, triad: false }; 2000];
    let e = cloud(&Container::cuboid([0.02, 0.02, 0.02]).unwrap(), &bodies, &mut rng, &CloudOptions::default())
        .unwrap_err();
    assert!(matches!(e, PackError::CloudTooDense { .. }), "{e}");
    assert!(e.to_string().contains("of 2000 grains"), "{e}");
}

fn triad_geometry_ok(p: &Packing) {
    let members = p.clump_members();
    assert!(!members.is_empty());
    for m in members {
        assert_eq!(m.len(), 3);
        let r = p.radii[m[0]];
        for (a, b) in [(0, 1), (1, 2), (0, 2)] {
            assert_eq!(p.radii[m[a]], r);
            let d = (p.positions[m[a]] - p.positions[m[b]]).norm();
            assert!((d - 2.0 * r).abs() < 1e-9 * r, "members {} and {} at {d}, diameter {}", m[a], m[b], 2.0 * r);
        }
    }
}

#[test]
fn triads_keep_their_geometry_and_fraction_in_a_cloud() {
    for f in [0.0, 0.3, 1.0] {
        let spec = PackSpec {
            method: Method::Cloud,
            triad_fraction: f,
            ..PackSpec::new(Container::cuboid([0.04, 0.04, 0.06]).unwrap(), Psd::Mono { diameter_m: 2e-3 }, 900, 0.8)
        };
        let mut spec = spec;
        spec.scale_sizes = false;
        let r = pack(&spec, &mut quiet()).unwrap();
        let asked = (f * 900.0 / 3.0).round() * 3.0 / 900.0;
        assert_eq!(r.summary.triad_fraction, asked);
        assert_eq!(r.packing.clumped_spheres() as f64 / 900.0, asked);
        assert!((r.summary.triad_fraction - f).abs() <= 1.5 / 900.0);
        assert_no_overlap(&r.packing);
        if f > 0.0 {
            triad_geometry_ok(&r.packing);
        }
    }
}

#[test]
fn gravity_deposition_of_triads_settles_in_the_container() {
    let container = Container::cuboid([0.016, 0.016, 0.03]).unwrap();
    let mut spec = PackSpec::new(container, Psd::Mono { diameter_m: 2e-3 }, 240, 0.4);
    spec.method = Method::Deposit;
    spec.scale_sizes = false;
    spec.porosity = None;
    spec.triad_fraction = 0.5;
    let r = pack(&spec, &mut quiet()).unwrap();
    let s = &r.summary;
    assert!(s.unbalanced_force < 0.01);
    assert!(s.bed_height_m > 0.004 && s.bed_height_m < 0.03, "bed {}", s.bed_height_m);
    assert!(s.porosity > 0.3 && s.porosity < 0.6, "porosity {}", s.porosity);
    assert!(s.max_overlap_rel < 0.05, "overlap {}", s.max_overlap_rel);
    triad_geometry_ok(&r.packing);
    for (x, rad) in r.packing.positions.iter().zip(&r.packing.radii) {
        assert!(x.z - rad > -0.05 * rad, "below the floor: {x:?}");
    }
}

#[test]
fn same_seed_same_packing_other_seed_other_packing() {
    let make = |seed: u64| {
        let mut spec =
            PackSpec::new(Container::cylinder(0.012, 0.016).unwrap(), Psd::parse("mono").unwrap(), 250, 0.42);
        spec.seed = seed;
        let r = pack(&spec, &mut quiet()).unwrap();
        static RUN: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let dir = scratch(&format!("seed{seed}-{}", RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed)));
        r.write(&dir).unwrap();
        let csv = std::fs::read(dir.join("packing.csv")).unwrap();
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        for key in [
            "porosity",
            "particles",
            "scale_factor",
            "d50_m",
            "wall_time_s",
            "mean_overlap_rel",
            "max_overlap_rel",
            "mould_pressure_pa",
        ] {
            assert!(json.get(key).is_some(), "summary.json lacks {key}");
        }
        assert_eq!(read_packing_csv(&dir.join("packing.csv")).unwrap(), r.packing);
        csv
    };
    let (a, b, c) = (make(7), make(7), make(8));
    assert_eq!(a, b, "the same seed must give the same packing");
    assert_ne!(a, c);
}

#[test]
fn unreachable_porosity_is_refused_with_the_closest_value() {
    let spec = PackSpec::new(Container::cuboid([0.012, 0.012, 0.016]).unwrap(), Psd::parse("mono").unwrap(), 300, 0.30);
    let e = pack(&spec, &mut quiet()).unwrap_err();
    let PackError::Unreachable { target, closest, closest_mean_overlap_rel, limit, .. } = &e else { panic!("{e}") };
    assert_eq!(*target, 0.30);
    assert!(*closest > 0.33 && *closest < 0.45, "{e}");
    assert!(*closest_mean_overlap_rel <= *limit, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("porosity = 0.3000 cannot be reached") && msg.contains("closest porosity reached"), "{msg}");
    // Started with friction, the compaction lowers it to zero on the way
    // and meets the same frictionless limit.
    let mut spec = spec;
    spec.densify.friction = 0.4;
    let e = pack(&spec, &mut quiet()).unwrap_err();
    let PackError::Unreachable { closest, closest_mean_overlap_rel, limit, .. } = &e else { panic!("{e}") };
    assert!(*closest > 0.33 && *closest < 0.45 && *closest_mean_overlap_rel <= *limit, "{e}");
}

#[test]
fn bad_inputs_name_the_parameter() {
    let c = Container::cylinder(0.01, 0.01).unwrap();
    let e = pack(&PackSpec::new(c, Psd::parse("mono").unwrap(), 100, 1.3), &mut quiet()).unwrap_err().to_string();
    assert!(e.starts_with("porosity = 1.3"), "{e}");
    let e = Container::cylinder(-1.0, 0.01).unwrap_err().to_string();
    assert!(e.contains("cylinder diameter = -1"), "{e}");
    let mut spec = PackSpec::new(c, Psd::parse("mono").unwrap(), 100, 0.4);
    spec.triad_fraction = 0.5;
    let e = pack(&spec, &mut quiet()).unwrap_err().to_string();
    assert!(e.contains("triad fraction"), "{e}");
    spec.triad_fraction = 0.0;
    spec.densify.friction = 0.4;
    spec.densify.friction_decay = 1.5;
    let e = pack(&spec, &mut quiet()).unwrap_err().to_string();
    assert!(e.contains("friction decay = 1.5"), "{e}");
    spec.densify.friction_decay = 0.8;
    spec.densify.friction_interval = 0;
    let e = pack(&spec, &mut quiet()).unwrap_err().to_string();
    assert!(e.contains("friction interval"), "{e}");
    spec.densify.friction_interval = 500;
    spec.densify.friction = f64::NAN;
    let e = pack(&spec, &mut quiet()).unwrap_err().to_string();
    assert!(e.contains("densify friction"), "{e}");
}

#[test]
fn csv_round_trip() {
    let dir = scratch("csv");
    let mut p = Packing::default();
    p.push(Vec3::new(0.1, -2e-5, 1.0 / 3.0), 1e-3, -1);
    p.push(Vec3::new(0.2, 0.3, 0.4), 2e-3, 0);
    let path = dir.join("packing.csv");
    write_packing_csv(&path, &p).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("id,x,y,z,r,clump\n0,0.1,-2e-5,"), "{text}");
    assert_eq!(read_packing_csv(&path).unwrap(), p);
}
