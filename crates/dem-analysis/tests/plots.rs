//! Every plot is written and is a valid PNG. The example outputs go to
//! $ANALYSIS_PNG_DIR (default /tmp/analysis_png) for looking at.

mod common;

use common::{check_png, png_dir, Rng};
use dem_analysis::plot::{
    broken_bond_counts, displacement_magnitudes, plot_crack_map, plot_crack_maps, plot_failed_sample,
    plot_heap_profiles, plot_mean_force, plot_pile, plot_stress_strain, CrackPanel, PlotOptions, SampleView,
    StressStrainCurve,
};
use dem_analysis::{
    analyse_stress_strain, classify_failure, crack_map, force_trend, heap_profile, pile_profile, AnalysisError,
    ColorRange, CrackMapOptions, Cylinder, FailureMode, FailureModeOptions, HeapProfileOptions, PileProfileOptions,
    StressStrainOptions,
};
use std::f64::consts::TAU;

const D: f64 = 2e-3;

#[test]
fn pile_plot() {
    // A hexagonal-lattice pile of 37° in an 8 mm slot, with a little jitter.
    let mut rng = Rng::new(31);
    let (h, xp, r) = (0.03, 0.06, 0.5 * D);
    let t = 37f64.to_radians().tan();
    let mut pos = Vec::new();
    for row in 0..40 {
        let z = r + row as f64 * D * 3f64.sqrt() / 2.0;
        for col in 0..80 {
            let x = if row % 2 == 1 { r } else { 0.0 } + col as f64 * D;
            for y in [2e-3, 6e-3] {
                if z + r <= (h - t * (x - xp).abs()).max(D) {
                    pos.push([x + 5e-5 * rng.normal(), y, z]);
                }
            }
        }
    }
    let radii = vec![r; pos.len()];
    let p = pile_profile(&pos, &radii, &PileProfileOptions::new(D)).unwrap();
    let f = png_dir().join("pile.png");
    plot_pile(&f, &pos, &radii, &p, &PlotOptions::default()).unwrap();
    check_png(&f, 600, 300);
    // Profile only, no grains.
    let f = png_dir().join("pile_profile_only.png");
    plot_pile(&f, &[], &[], &p, &PlotOptions::default()).unwrap();
    check_png(&f, 600, 300);
}

fn heap(rng: &mut Rng, n_target: usize, h0: f64, r0: f64, n: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let rad = 0.5 * D;
    let mut pos = Vec::new();
    while pos.len() < n_target {
        let (x, y) = (rng.range(-1.2 * r0, 1.2 * r0), rng.range(-1.2 * r0, 1.2 * r0));
        let rho = (x * x + y * y).sqrt();
        if rho > 1.2 * r0 {
            continue;
        }
        let surf = if rho < r0 { h0 * (1.0 - (rho / r0).powf(n)) } else { 0.0 };
        let z = if surf < D { rad } else { rng.range(rad, h0) };
        if z + rad <= surf.max(D) + 0.3e-3 * rng.normal() {
            pos.push([x, y, z]);
        }
    }
    let radii = vec![rad; pos.len()];
    (pos, radii)
}

#[test]
fn heap_plot() {
    let mut rng = Rng::new(32);
    let (p1, r1) = heap(&mut rng, 40_000, 0.018, 0.036, 1.0);
    let (p2, r2) = heap(&mut rng, 40_000, 0.024, 0.03, 1.8);
    let o = HeapProfileOptions::new(D);
    let a = heap_profile(&p1, &r1, &o).unwrap();
    let b = heap_profile(&p2, &r2, &o).unwrap();
    let f = png_dir().join("heap_profiles.png");
    plot_heap_profiles(
        &f,
        &[("loose (synthetic cone)", &a), ("triads (synthetic, n = 1.8)", &b)],
        &PlotOptions::default(),
    )
    .unwrap();
    check_png(&f, 1000, 700);
    let f = png_dir().join("heap_empty.png");
    plot_heap_profiles(&f, &[], &PlotOptions::default()).unwrap();
    check_png(&f, 1000, 700);
}

#[test]
fn stress_strain_plot() {
    let mut rng = Rng::new(33);
    let mk = |e_mod: f64, e0: f64, rng: &mut Rng| -> (Vec<f64>, Vec<f64>) {
        let strain: Vec<f64> = (0..=400).map(|i| i as f64 * 1e-4).collect();
        let stress = strain.iter().map(|e| e_mod * e * (-e / e0).exp() * (1.0 + 0.01 * rng.normal())).collect();
        (strain, stress)
    };
    let (e1, s1) = mk(150e6, 0.008, &mut rng);
    let (e2, s2) = mk(100e6, 0.011, &mut rng);
    let o = StressStrainOptions::default();
    let a = analyse_stress_strain(&e1, &s1, &o).unwrap();
    let b = analyse_stress_strain(&e2, &s2, &o).unwrap();
    let f = png_dir().join("stress_strain.png");
    plot_stress_strain(
        &f,
        &[
            StressStrainCurve { label: "jawad (synthetic)", strain: &e1, stress: &s1, summary: Some(&a) },
            StressStrainCurve { label: "porter (synthetic)", strain: &e2, stress: &s2, summary: Some(&b) },
        ],
        &PlotOptions::default(),
    )
    .unwrap();
    check_png(&f, 1000, 700);
}

/// Surface shell of grains bonded to ring and column neighbours.
fn shell(rng: &mut Rng, radius: f64, height: f64) -> (Vec<[f64; 3]>, Vec<f64>, Vec<[usize; 2]>) {
    let r = 0.5 * D;
    let nth = (TAU * (radius - r) / D) as usize;
    // Triangular lattice on the surface: all neighbours about one diameter
    // apart (arc spacing s, rows s·√3/2 apart, odd rows offset by s/2).
    let s = TAU * (radius - r) / nth as f64;
    let dz = s * 3f64.sqrt() / 2.0;
    let nz = ((height - D) / dz) as usize + 1;
    let mut pos = Vec::new();
    let mut pairs = Vec::new();
    for k in 0..nz {
        for j in 0..nth {
            let th = TAU * (j as f64 + 0.5 * (k % 2) as f64) / nth as f64;
            let rho = radius - r - 0.05e-3 * rng.uniform();
            pos.push([rho * th.cos(), rho * th.sin(), r + k as f64 * dz]);
            let id = k * nth + j;
            pairs.push([id, k * nth + (j + 1) % nth]);
            if k + 1 < nz {
                pairs.push([id, (k + 1) * nth + j]);
                pairs.push([id, (k + 1) * nth + (j + nth - 1 + 2 * (k % 2)) % nth]);
            }
        }
    }
    let radii = vec![r; pos.len()];
    (pos, radii, pairs)
}

#[test]
fn crack_map_plots_at_three_stages() {
    let (radius, height) = (18.5e-3, 80e-3);
    let mut rng = Rng::new(34);
    let (pos0, radii, pairs) = shell(&mut rng, radius, height);
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, radius);
    let th0 = 130f64.to_radians();
    let mut maps = Vec::new();
    for (name, gap, noise) in [
        ("crack_map_pre_peak", 0.0, 0.002e-3),
        ("crack_map_peak", 0.2e-3, 0.004e-3),
        ("crack_map_post_peak", 1.2e-3, 0.006e-3),
    ] {
        // A vertical split opening a wedge at θ0 (a plane through the axis
        // also cuts the surface at θ0 + 180°) with a little scatter; the
        // crack wanders a little with z.
        let pos: Vec<[f64; 3]> = pos0
            .iter()
            .map(|p| {
                let wander = 0.12 * (p[2] / height * 9.0).sin();
                let nrm = [-(th0 + wander).sin(), (th0 + wander).cos()];
                let side = if p[0] * nrm[0] + p[1] * nrm[1] > 0.0 { 0.5 } else { -0.5 };
                [
                    p[0] + side * gap * nrm[0] + noise * rng.normal(),
                    p[1] + side * gap * nrm[1] + noise * rng.normal(),
                    p[2] * (1.0 - 0.5 * gap) + noise * rng.normal(),
                ]
            })
            .collect();
        let map = crack_map(&pairs, &pos0, &pos, &radii, &cyl, &CrackMapOptions::default()).unwrap();
        let f = png_dir().join(format!("{name}.png"));
        plot_crack_map(&f, &map, &PlotOptions::default()).unwrap();
        check_png(&f, 1000, 500);
        println!("{name}: {} of {} separated", map.n_separated, map.segments.len());
        maps.push((name, map));
    }
    // The three in a row on their one scale.
    let panels: Vec<CrackPanel> = maps.iter().map(|(caption, map)| CrackPanel { caption, map }).collect();
    let f = png_dir().join("crack_map_row.png");
    plot_crack_maps(&f, &panels, &PlotOptions { width: 1600, ..Default::default() }).unwrap();
    assert_eq!(check_png(&f, 1600, 200).0, 1600);
    // Maps on different scales cannot share the bar; no map, no figure.
    let per_map = CrackMapOptions { color_range: ColorRange::MinToMax, ..Default::default() };
    let other = crack_map(&pairs, &pos0, &pos0, &radii, &cyl, &per_map).unwrap();
    let mixed = [panels[0], CrackPanel { caption: "per-map scale", map: &other }];
    assert!(matches!(plot_crack_maps(&f, &mixed, &PlotOptions::default()), Err(AnalysisError::Plot { .. })));
    assert!(matches!(plot_crack_maps(&f, &[], &PlotOptions::default()), Err(AnalysisError::Plot { .. })));
}

#[test]
fn failed_sample_plots_and_classification() {
    // Simple-cubic packing of the jawad cylinder (d = 2.2 mm), split by a
    // vertical plane x = 2 mm whose halves move apart by 1.5 mm.
    let (radius, height, d) = (18.5e-3, 80e-3, 2.2e-3);
    let n = (2.0 * radius / d) as i32;
    let mut pos0 = Vec::new();
    for k in 0..(height / d) as i32 {
        for i in -n / 2..=n / 2 {
            for j in -n / 2..=n / 2 {
                let p = [i as f64 * d, j as f64 * d, 0.5 * d + k as f64 * d];
                if (p[0] * p[0] + p[1] * p[1]).sqrt() + 0.5 * d <= radius {
                    pos0.push(p);
                }
            }
        }
    }
    let radii = vec![0.5 * d; pos0.len()];
    let mut bonds = Vec::new();
    for a in 0..pos0.len() {
        for b in a + 1..pos0.len() {
            let dd: f64 = (0..3).map(|k| (pos0[a][k] - pos0[b][k]).powi(2)).sum::<f64>().sqrt();
            if dd < 1.05 * d {
                bonds.push([a, b]);
            }
        }
    }
    let xs = 1.1e-3;
    let pos: Vec<[f64; 3]> = pos0
        .iter()
        .map(|p| {
            let s = if p[0] > xs { 1.0 } else { -1.0 };
            [p[0] + s * 0.75e-3 + 0.02 * p[0] * p[2] / height, p[1], p[2] * 0.97]
        })
        .collect();
    let broken: Vec<[usize; 2]> =
        bonds.iter().copied().filter(|&[a, b]| (pos0[a][0] > xs) != (pos0[b][0] > xs)).collect();
    let counts = broken_bond_counts(pos0.len(), &broken).unwrap();
    let mid: Vec<[f64; 3]> = broken
        .iter()
        .map(|&[a, b]| {
            [0.5 * (pos0[a][0] + pos0[b][0]), 0.5 * (pos0[a][1] + pos0[b][1]), 0.5 * (pos0[a][2] + pos0[b][2])]
        })
        .collect();
    let nor: Vec<[f64; 3]> = broken
        .iter()
        .map(|&[a, b]| [pos0[b][0] - pos0[a][0], pos0[b][1] - pos0[a][1], pos0[b][2] - pos0[a][2]])
        .collect();
    let report = classify_failure(&mid, Some(&nor), &FailureModeOptions::default()).unwrap();
    println!(
        "lattice split ({} grains, {} bonds, {} broken): {:?}: {}",
        pos0.len(),
        bonds.len(),
        broken.len(),
        report.mode,
        report.reason
    );
    assert_eq!(report.mode, FailureMode::AxialSplit);
    let title = format!("Failed sample: {} broken bonds, mode {:?}", broken.len(), report.mode);
    let f = png_dir().join("failed_sample_broken_bonds.png");
    plot_failed_sample(
        &f,
        &pos,
        &radii,
        &counts,
        &SampleView::default(),
        &PlotOptions { title: Some(title), ..Default::default() },
    )
    .unwrap();
    check_png(&f, 400, 700);
    let disp = displacement_magnitudes(&pos0, &pos).unwrap();
    let f = png_dir().join("failed_sample_displacement.png");
    let view = SampleView { value_scale: 1e3, value_label: "displacement (mm)".into(), ..Default::default() };
    plot_failed_sample(&f, &pos, &radii, &disp, &view, &PlotOptions::default()).unwrap();
    check_png(&f, 400, 700);
    // Degenerate inputs still give a picture.
    let f = png_dir().join("failed_sample_empty.png");
    plot_failed_sample(&f, &[], &[], &[], &SampleView::default(), &PlotOptions::default()).unwrap();
    check_png(&f, 200, 200);
}

#[test]
fn plot_errors_name_the_file() {
    let p =
        dem_analysis::pile_profile_from_points(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], &PileProfileOptions::new(0.5))
            .unwrap();
    let e = plot_pile("/nonexistent_dir_xyz/pile.png", &[], &[], &p, &PlotOptions::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent_dir_xyz/pile.png"), "{e}");
    let e =
        plot_heap_profiles(png_dir().join("x.png"), &[], &PlotOptions { width: 5, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("x.png"), "{e}");
}

#[test]
fn mean_force_plot() {
    let strain: Vec<f64> = (0..=50).map(|k| k as f64 * 1e-3).collect();
    let force: Vec<f64> =
        strain.iter().map(|&e| if e <= 0.04 { 0.1 + 10.0 * e } else { 0.5 - 20.0 * (e - 0.04) }).collect();
    let trend = force_trend(&strain, &force, 0.04).unwrap();
    let f = png_dir().join("mean_force.png");
    plot_mean_force(&f, &strain, &force, 0.04, &trend, &PlotOptions::default()).unwrap();
    check_png(&f, 1000, 600);
    assert!(matches!(
        plot_mean_force(&f, &strain, &force[1..], 0.04, &trend, &PlotOptions::default()),
        Err(AnalysisError::LengthMismatch { what: "force_n", .. })
    ));
}
