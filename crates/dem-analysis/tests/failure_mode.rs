//! Case 3 failure modes on synthetic break clouds.

mod common;

use common::Rng;
use dem_analysis::{classify_failure, AnalysisError, FailureMode, FailureModeOptions};

const R: f64 = 18.5e-3;
const H: f64 = 80e-3;

fn in_cylinder(rng: &mut Rng) -> [f64; 3] {
    loop {
        let (x, y) = (rng.range(-R, R), rng.range(-R, R));
        if x * x + y * y <= R * R {
            return [x, y, rng.range(0.0, H)];
        }
    }
}

/// `n` events within ±`half` of the plane through (0, 0, H/2) with unit
/// normal `nrm`, inside the cylinder, plus `n_noise` random events. Normals:
/// the plane normal with some scatter (plane events), random (noise).
fn plane_cloud(rng: &mut Rng, n: usize, n_noise: usize, nrm: [f64; 3], half: f64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut pos = Vec::new();
    let mut nor = Vec::new();
    while pos.len() < n {
        let p = in_cylinder(rng);
        let c = [0.0, 0.0, 0.5 * H];
        let d = (p[0] - c[0]) * nrm[0] + (p[1] - c[1]) * nrm[1] + (p[2] - c[2]) * nrm[2];
        let off = rng.range(-half, half);
        let q = [p[0] - (d - off) * nrm[0], p[1] - (d - off) * nrm[1], p[2] - (d - off) * nrm[2]];
        if q[0] * q[0] + q[1] * q[1] <= R * R && (0.0..=H).contains(&q[2]) {
            pos.push(q);
            let s = 0.2;
            nor.push([nrm[0] + s * rng.normal(), nrm[1] + s * rng.normal(), nrm[2] + s * rng.normal()]);
        }
    }
    for _ in 0..n_noise {
        pos.push(in_cylinder(rng));
        nor.push([rng.normal(), rng.normal(), rng.normal()]);
    }
    (pos, nor)
}

#[test]
fn vertical_split_is_axial() {
    let mut rng = Rng::new(21);
    let az = 35f64.to_radians();
    let (pos, nor) = plane_cloud(&mut rng, 600, 150, [az.cos(), az.sin(), 0.0], 1e-3);
    let r = classify_failure(&pos, Some(&nor), &FailureModeOptions::default()).unwrap();
    println!("vertical split: {:?}: {}", r.mode, r.reason);
    assert_eq!(r.mode, FailureMode::AxialSplit);
    assert!(r.plane_tilt_deg > 85.0);
    assert!((r.plane_normal[0] * az.cos() + r.plane_normal[1] * az.sin()).abs() > 0.99);
    let ns = r.normals.unwrap();
    assert!(ns.angle_to_plane_normal_deg < 10.0);
    // Without normals the label is the same.
    let r2 = classify_failure(&pos, None, &FailureModeOptions::default()).unwrap();
    assert_eq!(r2.mode, FailureMode::AxialSplit);
}

#[test]
fn off_centre_split_with_grain_sized_band() {
    // A split 6 mm off the axis, band given as 1.5 grain diameters.
    let mut rng = Rng::new(22);
    let (mut pos, _) = plane_cloud(&mut rng, 400, 0, [1.0, 0.0, 0.0], 1e-3);
    for p in &mut pos {
        p[0] += 6e-3;
    }
    pos.retain(|p| p[0] * p[0] + p[1] * p[1] <= R * R);
    for _ in 0..100 {
        pos.push(in_cylinder(&mut rng));
    }
    let o = FailureModeOptions { band_half_width: Some(3e-3), ..Default::default() };
    let r = classify_failure(&pos, None, &o).unwrap();
    println!("off-centre split: {:?}: {}", r.mode, r.reason);
    assert_eq!(r.mode, FailureMode::AxialSplit);
    assert!((r.plane_point[0] - 6e-3).abs() < 1.5e-3);
}

#[test]
fn inclined_band_is_shear() {
    let mut rng = Rng::new(23);
    let (tilt, az) = (50f64.to_radians(), 120f64.to_radians());
    let nrm = [tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos()];
    let (pos, nor) = plane_cloud(&mut rng, 600, 150, nrm, 1e-3);
    let r = classify_failure(&pos, Some(&nor), &FailureModeOptions::default()).unwrap();
    println!("inclined band: {:?}: {}", r.mode, r.reason);
    assert_eq!(r.mode, FailureMode::ShearBand);
    assert!((r.plane_tilt_deg - 50.0).abs() < 3.0, "{}", r.plane_tilt_deg);
}

#[test]
fn random_breaks_are_diffuse() {
    for seed in [24u64, 25, 26] {
        let mut rng = Rng::new(seed);
        let pos: Vec<[f64; 3]> = (0..800).map(|_| in_cylinder(&mut rng)).collect();
        let nor: Vec<[f64; 3]> = (0..800).map(|_| [rng.normal(), rng.normal(), rng.normal()]).collect();
        let r = classify_failure(&pos, Some(&nor), &FailureModeOptions::default()).unwrap();
        println!("random (seed {seed}): {:?}: {}", r.mode, r.reason);
        assert_eq!(r.mode, FailureMode::Diffuse);
        assert!(r.inlier_fraction < 0.4);
    }
}

#[test]
fn horizontal_crack_and_edge_cases() {
    let mut rng = Rng::new(27);
    let (pos, _) = plane_cloud(&mut rng, 500, 50, [0.0, 0.0, 1.0], 1e-3);
    let r = classify_failure(&pos, None, &FailureModeOptions::default()).unwrap();
    assert_eq!(r.mode, FailureMode::HorizontalCrack);
    // Too few events, none, NaN, bad option.
    let o = FailureModeOptions::default();
    assert_eq!(classify_failure(&pos[..5], None, &o).unwrap().mode, FailureMode::Undetermined);
    assert_eq!(classify_failure(&[], None, &o).unwrap().mode, FailureMode::Undetermined);
    let same = vec![[0.0, 0.0, 0.0]; 50];
    assert_eq!(classify_failure(&same, None, &o).unwrap().mode, FailureMode::Undetermined);
    let mut bad = pos.clone();
    bad[3][1] = f64::NAN;
    assert!(matches!(classify_failure(&bad, None, &o), Err(AnalysisError::NonFinite { what: "positions", index: 3 })));
    assert!(matches!(
        classify_failure(&pos, Some(&pos[..3]), &o),
        Err(AnalysisError::LengthMismatch { what: "normals", .. })
    ));
    let bo = FailureModeOptions { planar_fraction: 2.0, ..o };
    assert!(classify_failure(&pos, None, &bo).is_err());
}
