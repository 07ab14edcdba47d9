//! The sample measures against hand values: a simple cubic array of spheres
//! squeezed by its box carries kn·δ in every contact, so its Love–Weber
//! stress is N²·kn·δ / L² on each axis, its fabric one third of the
//! identity and its coordination 6; a touching array fills π/6 of its box;
//! rattlers and spheres with a single contact leave the mechanical
//! coordination number. Through a recorder, the sample between the box's
//! walls follows a wall that moves.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::record::{Recorder, RecorderSettings, SampleRegion};
use dem_core::{WallShape, World};
use dem_tests::*;
use std::collections::HashMap;

const N: usize = 3;

/// N³ prescribed spheres on a cubic lattice of spacing 2R − δ, in a box whose
/// walls overlap the outer spheres by δ; returns the world after one step
/// and the box side L, m.
fn squeezed_array(delta: f64) -> (World<CohesiveFrictional>, f64) {
    let dt = 0.1 * material(0.3, 0.5).p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), material(0.3, 0.5));
    let spacing = 2.0 * RADIUS - delta;
    let side = 2.0 * (RADIUS - delta) + (N - 1) as f64 * spacing;
    for k in 0..N * N * N {
        let (i, j, l) = (k % N, (k / N) % N, k / (N * N));
        let at = |m: usize| RADIUS - delta + m as f64 * spacing;
        add_prescribed(&mut world, Vec3::new(at(i), at(j), at(l)), RADIUS, mat, Vec3::zeros());
    }
    add_box(&mut world, Vec3::zeros(), Vec3::repeat(side), mat);
    world.step();
    (world, side)
}

#[test]
fn a_squeezed_cubic_array_gives_the_applied_stress_an_isotropic_fabric_and_six_contacts() {
    let delta = 1e-4 * RADIUS;
    let (world, side) = squeezed_array(delta);
    let m = world.sample_measures(Vec3::zeros(), Vec3::repeat(side)).unwrap();
    let applied = (N * N) as f64 * YOUNG * RADIUS * delta / (side * side);
    for a in 0..3 {
        assert!(
            rel_err(m.stress_pa[(a, a)], applied) < 1e-9,
            "σ_{a}{a} = {} Pa, applied {applied} Pa",
            m.stress_pa[(a, a)]
        );
        assert!((m.fabric[(a, a)] - 1.0 / 3.0).abs() < 1e-12);
        for b in (0..3).filter(|&b| b != a) {
            assert!(m.stress_pa[(a, b)].abs() < 1e-9 * applied, "σ_{a}{b} = {}", m.stress_pa[(a, b)]);
            assert!(m.fabric[(a, b)].abs() < 1e-12);
        }
    }
    assert!(rel_err(m.mean_stress_pa(), applied) < 1e-9);
    assert_eq!((m.spheres, m.sphere_contacts), (27, 3 * N * N * (N - 1)));
    assert_eq!(m.mechanical_coordination, 6.0);
}

#[test]
fn a_touching_cubic_array_fills_pi_over_six_of_its_box() {
    let (world, _) = squeezed_array(0.0);
    let side = N as f64 * 2.0 * RADIUS;
    let m = world.sample_measures(Vec3::zeros(), Vec3::repeat(side)).unwrap();
    assert!((m.porosity - (1.0 - std::f64::consts::PI / 6.0)).abs() < 1e-12, "porosity {}", m.porosity);
    // A box a third as wide holds the one layer of spheres whose centres are in it.
    let half = world.sample_measures(Vec3::zeros(), Vec3::new(side / 3.0, side, side)).unwrap();
    assert_eq!(half.spheres, N * N);
    assert!(world.sample_measures(Vec3::zeros(), Vec3::new(side, 0.0, side)).is_none(), "a flat box has no volume");
}

#[test]
fn rattlers_and_single_contacts_leave_the_mechanical_coordination() {
    let dt = 0.1 * material(0.3, 0.5).p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), material(0.3, 0.5));
    let overlap = 1e-5;
    for k in 0..3 {
        let x = Vec3::new(k as f64 * (2.0 * RADIUS - overlap), 0.0, 0.0);
        add_prescribed(&mut world, x, RADIUS, mat, Vec3::zeros());
    }
    add_prescribed(&mut world, Vec3::new(0.0, 10.0 * RADIUS, 0.0), RADIUS, mat, Vec3::zeros());
    world.step();
    let m = world.sample_measures(Vec3::repeat(-1.0), Vec3::repeat(1.0)).unwrap();
    // A chain of three (the ends have one contact each) and an isolated sphere:
    // (2·2 − 2) / (4 − 1 − 2) = 2.
    assert_eq!((m.spheres, m.sphere_contacts), (4, 2));
    assert_eq!(m.mechanical_coordination, 2.0);
    // The chain carries kn·δ along x only.
    let f = YOUNG * RADIUS * overlap;
    let l = 2.0 * RADIUS - overlap;
    assert!(rel_err(m.stress_pa[(0, 0)], 2.0 * f * l / 8.0) < 1e-9, "σ_xx = {}", m.stress_pa[(0, 0)]);
    assert!(m.stress_pa[(1, 1)].abs() < 1e-12 && m.stress_pa[(2, 2)].abs() < 1e-12);
}

/// The rows of `dir/series.csv`, by column name.
fn series_rows(dir: &std::path::Path) -> Vec<HashMap<String, f64>> {
    let text = std::fs::read_to_string(dir.join("series.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(|v| v.parse().unwrap())).collect())
        .collect()
}

/// Moves wall `index` of `world` along x by `dx`, m.
fn shift_wall(world: &mut World<CohesiveFrictional>, index: usize, dx: f64) {
    let WallShape::Plane { point, normal, bounds } = world.walls()[index].shape else { panic!("a plane") };
    world.place_wall(index, WallShape::Plane { point: point + Vec3::new(dx, 0.0, 0.0), normal, bounds });
}

#[test]
fn the_series_sample_between_walls_follows_a_moved_wall() {
    let delta = 1e-4 * RADIUS;
    let (mut world, side) = squeezed_array(delta);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("sample_between_walls");
    let _ = std::fs::remove_dir_all(&dir);
    let settings = RecorderSettings {
        vtk_every_s: None,
        series_every_s: world.settings().dt_s,
        contacts_in_vtk: false,
        final_state: false,
        sample: Some(SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 5] }),
    };
    let mut recorder = Recorder::start(&dir, settings, &mut world).unwrap();
    // The x-max wall 0.5 R out, then back.
    let gap = 0.5 * RADIUS;
    for dx in [gap, -gap] {
        shift_wall(&mut world, 1, dx);
        world.step();
        recorder.record(&mut world).unwrap();
    }
    recorder.finish(&world).unwrap();
    let rows = series_rows(&dir);
    assert_eq!(rows.len(), 3);
    let kn_delta = YOUNG * RADIUS * delta;
    let squeezed = (N * N) as f64 * kn_delta / (side * side);
    for row in [&rows[0], &rows[2]] {
        for column in ["stress_xx_pa", "stress_yy_pa", "stress_zz_pa", "mean_stress_pa"] {
            assert!(rel_err(row[column], squeezed) < 1e-9, "{column} = {} Pa, applied {squeezed} Pa", row[column]);
        }
        assert!(row["deviatoric_stress_pa"].abs() < 1e-6 * squeezed);
    }
    // Open on x: the box is L + gap long and the x-max contacts are gone, so
    // σ_yy = N²·kn·δ·L / V and σ_xx = N²·kn·δ·(L − (R − δ)) / V, with the
    // x-min wall's force acting R − δ from the centres of its layer.
    let open = &rows[1];
    let volume = (side + gap) * side * side;
    let sigma_xx = (N * N) as f64 * kn_delta * (side - (RADIUS - delta)) / volume;
    let sigma_yy = (N * N) as f64 * kn_delta * side / volume;
    assert!(rel_err(open["stress_xx_pa"], sigma_xx) < 1e-9, "σ_xx = {}, expected {sigma_xx}", open["stress_xx_pa"]);
    for column in ["stress_yy_pa", "stress_zz_pa"] {
        assert!(rel_err(open[column], sigma_yy) < 1e-9, "{column} = {}, expected {sigma_yy}", open[column]);
    }
    let solid = (N * N * N) as f64 * 4.0 / 3.0 * std::f64::consts::PI * RADIUS.powi(3);
    assert!((open["porosity"] - (1.0 - solid / volume)).abs() < 1e-12, "porosity {}", open["porosity"]);
    for row in &rows {
        assert_eq!(row["sample_spheres"], (N * N * N) as f64);
        assert!((row["fabric_xx"] + row["fabric_yy"] + row["fabric_zz"] - 1.0).abs() < 1e-12);
    }
}
