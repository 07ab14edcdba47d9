//! Case 3: stress–strain processing on σ = E·ε·exp(−ε/ε0).

mod common;

use common::Rng;
use dem_analysis::{analyse_stress_strain, AnalysisError, StressStrainOptions};

const E: f64 = 50e6;
const E0: f64 = 0.01;

fn curve(de: f64, emax: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (emax / de).round() as usize;
    let strain: Vec<f64> = (0..=n).map(|i| i as f64 * de).collect();
    let stress = strain.iter().map(|e| E * e * (-e / E0).exp()).collect();
    (strain, stress)
}

#[test]
fn exponential_curve_peak_modulus_and_drop() {
    for de in [1e-4, 3.7e-5] {
        let (strain, stress) = curve(de, 0.05);
        let s = analyse_stress_strain(&strain, &stress, &StressStrainOptions::default()).unwrap();
        let argmax = (0..stress.len()).fold(0, |m, i| if stress[i] > stress[m] { i } else { m });
        let m = s.modulus.unwrap();
        // Analytic drop: x·exp(−x) = exp(−1)/2 beyond x = 1.
        let mut x: f64 = 2.0;
        for _ in 0..100 {
            x = (x.ln() + 1.0 + 2f64.ln()).max(1.0);
        }
        let drop_analytic = x * E0;
        println!(
            "Δε = {de:e}: peak {:.6} MPa (exact {:.6}) at ε = {:.6} (exact {E0}), tangent E = {:.4} MPa ({:+.3}%), linear fit E = {:.4} MPa ({:+.2}%) over {} samples, drop at ε = {:.5} (analytic {:.5})",
            s.peak_stress / 1e6,
            E * E0 / std::f64::consts::E / 1e6,
            s.strain_at_peak,
            m.tangent_modulus / 1e6,
            100.0 * (m.tangent_modulus / E - 1.0),
            m.linear_modulus / 1e6,
            100.0 * (m.linear_modulus / E - 1.0),
            m.n_points,
            s.drop_strain.unwrap(),
            drop_analytic
        );
        assert_eq!(s.peak_index, argmax);
        assert_eq!(s.peak_stress, stress[argmax]);
        assert!((s.strain_at_peak - E0).abs() <= 0.5 * de + 1e-15);
        assert!((m.tangent_modulus / E - 1.0).abs() < 0.01);
        assert!(!s.peak_at_end);
        let di = s.drop_index.unwrap();
        assert!(stress[di] < 0.5 * s.peak_stress && stress[di - 1] >= 0.5 * s.peak_stress);
        assert!((s.drop_strain.unwrap() - drop_analytic).abs() <= de);
    }
}

#[test]
fn noisy_curve_and_later_reloading() {
    let (strain, mut stress) = curve(1e-4, 0.06);
    let mut rng = Rng::new(7);
    for s in stress.iter_mut() {
        *s += 0.002 * E * E0 * rng.normal();
    }
    // Debris compaction after the failure: the curve rises above the peak.
    let n = stress.len();
    for s in &mut stress[n - 50..] {
        *s = 1.5 * E * E0;
    }
    let s = analyse_stress_strain(&strain, &stress, &StressStrainOptions::default()).unwrap();
    println!(
        "noisy: peak at ε = {:.4} ({:.4} MPa), global max at ε = {:.4}, tangent E = {:.2} MPa, linear E = {:.2} MPa",
        s.strain_at_peak,
        s.peak_stress / 1e6,
        strain[s.global_max_index],
        s.modulus.unwrap().tangent_modulus / 1e6,
        s.modulus.unwrap().linear_modulus / 1e6
    );
    assert!((s.strain_at_peak - E0).abs() < 0.002);
    assert!(s.global_max_index >= n - 50);
    assert!(s.drop_index.unwrap() < n - 50);
    assert!((s.modulus.unwrap().tangent_modulus / E - 1.0).abs() < 0.1);
}

#[test]
fn rising_curve_has_peak_at_end() {
    let strain: Vec<f64> = (0..100).map(|i| i as f64 * 1e-4).collect();
    let stress: Vec<f64> = strain.iter().map(|e| 1e7 * e).collect();
    let s = analyse_stress_strain(&strain, &stress, &StressStrainOptions::default()).unwrap();
    assert!(s.peak_at_end && s.drop_index.is_none());
    assert!((s.modulus.unwrap().tangent_modulus - 1e7).abs() < 1e-3);
}

#[test]
fn bad_inputs() {
    let o = StressStrainOptions::default();
    assert!(matches!(analyse_stress_strain(&[], &[], &o), Err(AnalysisError::Empty { what: "strain" })));
    assert!(matches!(
        analyse_stress_strain(&[0.0, 1.0], &[0.0], &o),
        Err(AnalysisError::LengthMismatch { what: "stress", .. })
    ));
    assert!(matches!(
        analyse_stress_strain(&[0.0, 1.0], &[0.0, f64::NAN], &o),
        Err(AnalysisError::NonFinite { what: "stress", index: 1 })
    ));
    let bad = StressStrainOptions { drop_fraction: 1.5, ..o };
    assert!(matches!(
        analyse_stress_strain(&[0.0, 1.0], &[0.0, 1.0], &bad),
        Err(AnalysisError::InvalidParameter { name: "drop_fraction", .. })
    ));
    // One sample: a peak, no modulus.
    let s = analyse_stress_strain(&[0.0], &[5.0], &o).unwrap();
    assert!(s.modulus.is_none() && s.peak_index == 0);
}
