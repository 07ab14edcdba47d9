//! Case 2: heap profiles h(r) = H·(1 − (r/R)^n) with known n.

mod common;

use common::Rng;
use dem_analysis::{fit_power_law_profile, heap_profile, AnalysisError, HeapProfileOptions, PowerLawOptions};

#[test]
fn power_law_fit_recovers_n_with_noise_and_outliers() {
    let (h0, r0) = (0.02, 0.04);
    for (k, n) in [0.7, 1.0, 2.0].into_iter().enumerate() {
        let mut rng = Rng::new(10 + k as u64);
        let r: Vec<f64> = (0..40).map(|i| (i as f64 + 0.5) * 1e-3).filter(|r| *r < 0.98 * r0).collect();
        let mut h: Vec<f64> = r.iter().map(|r| h0 * (1.0 - (r / r0).powf(n)) + 0.01 * h0 * rng.normal()).collect();
        // Two noisy bins far off the curve (a perched grain, a missing one).
        h[5] += 0.15 * h0;
        h[20] -= 0.2 * h0;
        let f = fit_power_law_profile(&r, &h, &PowerLawOptions::default()).unwrap();
        let plain = fit_power_law_profile(&r, &h, &PowerLawOptions { robust: false, ..Default::default() }).unwrap();
        println!(
            "n = {n}: robust n = {:.4} ({:+.2}%), H = {:.3} mm, R = {:.3} mm, R² = {:.4}, outliers {}; plain LSQ n = {:.4} ({:+.2}%)",
            f.exponent,
            100.0 * (f.exponent / n - 1.0),
            f.height * 1e3,
            f.radius * 1e3,
            f.r_squared,
            f.n_outliers,
            plain.exponent,
            100.0 * (plain.exponent / n - 1.0)
        );
        assert!((f.exponent / n - 1.0).abs() < 0.03, "n = {n}: got {}", f.exponent);
        assert!((f.height / h0 - 1.0).abs() < 0.02);
        assert!((f.radius / r0 - 1.0).abs() < 0.02);
        assert!(f.n_outliers >= 2);
    }
}

#[test]
fn exact_profile_is_exact() {
    let r: Vec<f64> = (0..30).map(|i| i as f64 * 1e-3).collect();
    let h: Vec<f64> = r.iter().map(|r| 0.015 * (1.0 - (r / 0.032f64).powf(1.6))).collect();
    let f = fit_power_law_profile(&r, &h, &PowerLawOptions::default()).unwrap();
    assert!((f.exponent - 1.6).abs() < 1e-6, "{}", f.exponent);
    assert!((f.radius - 0.032).abs() < 1e-9);
    assert!(f.r_squared > 1.0 - 1e-12);
}

/// Random spheres whose top lies under the surface of revolution
/// z = h0·(1 − (ρ/r0)^n), plus a single floor layer out to 1.3·r0.
fn synthetic_heap(
    rng: &mut Rng,
    n_target: usize,
    rad: f64,
    h0: f64,
    r0: f64,
    n: f64,
    centre: [f64; 2],
) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut pos = Vec::new();
    let rout = 1.3 * r0;
    while pos.len() < n_target {
        let (x, y) = (rng.range(-rout, rout), rng.range(-rout, rout));
        let rho = (x * x + y * y).sqrt();
        if rho > rout {
            continue;
        }
        let surf = if rho < r0 { h0 * (1.0 - (rho / r0).powf(n)) } else { 0.0 };
        // Under the surface, or on the floor where the surface is lower
        // than one grain.
        let z = if surf < 2.0 * rad { rad } else { rng.range(rad, h0) };
        if z + rad <= surf.max(2.0 * rad) {
            pos.push([centre[0] + x, centre[1] + y, z]);
        }
    }
    let radii = vec![rad; pos.len()];
    (pos, radii)
}

#[test]
fn sphere_heaps_cone_and_rounded() {
    let d = 2e-3;
    for (n, seed) in [(1.0, 3u64), (2.0, 4)] {
        let mut rng = Rng::new(seed);
        let (pos, radii) = synthetic_heap(&mut rng, 200_000, 0.5 * d, 0.02, 0.035, n, [0.02, 0.02]);
        let p = heap_profile(&pos, &radii, &HeapProfileOptions::new(d)).unwrap();
        let f = p.power_law.unwrap();
        let cone = p.cone.as_ref().unwrap();
        println!(
            "sphere heap n = {n}: H = {:.2} mm, R_b = {:.2} mm, cone {:.2}°, fit n = {:.3}, R = {:.2} mm, R² = {:.4}, axis ({:.2}, {:.2}) mm",
            p.height * 1e3,
            p.base_radius * 1e3,
            cone.angle_deg,
            f.exponent,
            f.radius * 1e3,
            f.r_squared,
            p.axis_xy[0] * 1e3,
            p.axis_xy[1] * 1e3
        );
        assert!(p.base_reached);
        assert!((p.height - 0.02).abs() < 0.5 * d);
        assert!((p.axis_xy[0] - 0.02).abs() < 1e-3 && (p.axis_xy[1] - 0.02).abs() < 1e-3);
        assert!((f.exponent / n - 1.0).abs() < 0.06, "n = {n}: got {}", f.exponent);
        if n == 1.0 {
            let expected = (0.02f64 / 0.035).atan().to_degrees();
            assert!((cone.angle_deg - expected).abs() < 1.0, "cone {} vs {expected}", cone.angle_deg);
            assert!((p.base_radius - 0.035 * (1.0 - 1.05 * d / 0.02)).abs() < 1.5 * d);
        }
    }
}

#[test]
fn heap_bad_inputs() {
    let o = HeapProfileOptions::new(2e-3);
    assert!(matches!(heap_profile(&[], &[], &o), Err(AnalysisError::Empty { .. })));
    assert!(matches!(
        heap_profile(&[[0.0, 0.0, f64::INFINITY]], &[1e-3], &o),
        Err(AnalysisError::NonFinite { what: "positions", .. })
    ));
    assert!(fit_power_law_profile(&[0.0, 1.0, 2.0], &[1.0, 0.5, 0.0], &PowerLawOptions::default()).is_err());
    assert!(matches!(
        fit_power_law_profile(&[0.0, 1.0, 2.0, 3.0], &[0.0, 0.5, 1.0, 1.5], &PowerLawOptions::default()),
        Err(AnalysisError::Degenerate { what: "h", .. })
    ));
    // One grain: a profile, but no fit (the error is reported, not raised).
    let p = heap_profile(&[[0.0, 0.0, 1e-3]], &[1e-3], &o).unwrap();
    assert!(p.power_law.is_none() && p.fit_error.is_some());
}
