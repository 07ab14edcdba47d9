//! Case 3 crack maps: a synthetic cylinder whose surface network opens along
//! a vertical line at a known angle.

mod common;

use common::Rng;
use dem_analysis::{crack_map, AnalysisError, CrackMapOptions, Cylinder, DistanceMeasure};
use std::f64::consts::TAU;

pub const R: f64 = 18.5e-3;
pub const H: f64 = 80e-3;
pub const D: f64 = 2e-3;

/// Grains on the lateral surface (rings at ρ = R − r) and on an inner ring
/// (ρ = 8 mm), bonded to their ring and column neighbours. Returns
/// (positions, radii, pairs, n_theta).
#[allow(clippy::type_complexity)]
pub fn shell(rng: &mut Rng) -> (Vec<[f64; 3]>, Vec<f64>, Vec<[usize; 2]>, usize) {
    let r = 0.5 * D;
    let mut pos = Vec::new();
    let mut pairs = Vec::new();
    let nz = (H / D) as usize;
    for (rho, nth) in [(R - r, (TAU * (R - r) / D) as usize), (8e-3, (TAU * 8e-3 / D) as usize)] {
        let base = pos.len();
        for k in 0..nz {
            for j in 0..nth {
                let th = TAU * j as f64 / nth as f64;
                let jit = |rng: &mut Rng| 2e-5 * (rng.uniform() - 0.5);
                pos.push([rho * th.cos() + jit(rng), rho * th.sin() + jit(rng), r + k as f64 * D + jit(rng)]);
                let id = base + k * nth + j;
                pairs.push([id, base + k * nth + (j + 1) % nth]);
                if k + 1 < nz {
                    pairs.push([id, base + (k + 1) * nth + j]);
                }
            }
        }
    }
    let radii = vec![r; pos.len()];
    (pos, radii, pairs, (TAU * (R - r) / D) as usize)
}

/// Rotates the grains with θ ∈ [θ0, θ0 + 60°) by the angle that opens a gap
/// of `gap` at the surface.
fn open_wedge(pos: &[[f64; 3]], th0: f64, gap: f64) -> Vec<[f64; 3]> {
    let dth = gap / R;
    pos.iter()
        .map(|p| {
            let th = p[1].atan2(p[0]).rem_euclid(TAU);
            let rel = (th - th0).rem_euclid(TAU);
            if rel < 60f64.to_radians() {
                let (s, c) = dth.sin_cos();
                [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
            } else {
                *p
            }
        })
        .collect()
}

fn ang_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

#[test]
fn vertical_crack_at_known_theta() {
    let mut rng = Rng::new(5);
    let (pos0, radii, pairs, nth) = shell(&mut rng);
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, R);
    let spacing = TAU / nth as f64;
    for th0_deg in [100.0f64, 0.0, 250.0] {
        // Put the crack between two columns of grains.
        let th0 = (th0_deg.to_radians() / spacing).round() * spacing - 0.5 * spacing;
        let th0 = th0.rem_euclid(TAU);
        let pos = open_wedge(&pos0, th0, 1e-3);
        let map = crack_map(&pairs, &pos0, &pos, &radii, &cyl, &CrackMapOptions::default()).unwrap();
        let sep: Vec<_> = map.segments.iter().filter(|s| s.separated).collect();
        let worst = sep.iter().map(|s| ang_diff(s.theta, th0).to_degrees()).fold(0.0, f64::max);
        let wraps = map.segments.iter().filter(|s| s.wraps).count();
        println!(
            "crack at θ0 = {:.2}°: {} segments drawn, {} separated (expected {}), worst |θ − θ0| = {:.2}°, initial mean {:.4} mm, separated values {:.3}–{:.3} mm, {} seam-crossing segments",
            th0.to_degrees(),
            map.segments.len(),
            sep.len(),
            (H / D) as usize,
            worst,
            map.initial_mean * 1e3,
            sep.iter().map(|s| s.value).fold(f64::INFINITY, f64::min) * 1e3,
            sep.iter().map(|s| s.value).fold(0.0, f64::max) * 1e3,
            wraps
        );
        // Only the surface shell is drawn (the inner ring is excluded).
        assert!(map.segments.iter().all(|s| s.i < nth * (H / D) as usize && s.j < nth * (H / D) as usize));
        assert_eq!(sep.len(), (H / D) as usize);
        assert!(worst < spacing.to_degrees());
        for s in &sep {
            assert!(s.value > map.threshold && s.value - s.initial_value > 0.5e-3);
        }
        // The map's unrolled coordinates are θ·R.
        for s in &map.segments {
            assert!(s.a[0] >= 0.0 && s.a[0] < TAU * R);
            assert!((s.b[0] - s.a[0]).abs() < 0.2 * TAU * R);
        }
        assert!((map.circumference - TAU * R).abs() < 1e-15);
        assert!(wraps >= 1);
    }
}

#[test]
fn unloaded_sample_has_no_crack_and_gap_measure() {
    let mut rng = Rng::new(6);
    let (pos0, radii, pairs, _) = shell(&mut rng);
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, R);
    let map = crack_map(&pairs, &pos0, &pos0, &radii, &cyl, &CrackMapOptions::default()).unwrap();
    assert_eq!(map.n_separated, 0);
    assert!(map.color_min < map.color_max);
    let o = CrackMapOptions { measure: DistanceMeasure::Gap, ..Default::default() };
    let g = crack_map(&pairs, &pos0, &pos0, &radii, &cyl, &o).unwrap();
    assert!((g.initial_mean - (map.initial_mean - D)).abs() < 1e-12);
}

#[test]
fn crack_map_bad_inputs() {
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, R);
    let o = CrackMapOptions::default();
    let p = [[R, 0.0, 0.0], [R, 1e-3, 0.0]];
    let r = [1e-3, 1e-3];
    assert!(matches!(
        crack_map(&[[0, 2]], &p, &p, &r, &cyl, &o),
        Err(AnalysisError::IndexOutOfRange { what: "pairs", entry: 0, index: 2, len: 2 })
    ));
    assert!(matches!(
        crack_map(&[[0, 1]], &p, &p[..1], &r, &cyl, &o),
        Err(AnalysisError::LengthMismatch { what: "positions", .. })
    ));
    let bad = Cylinder { axis_dir: [0.0; 3], ..cyl };
    assert!(crack_map(&[[0, 1]], &p, &p, &r, &bad, &o).is_err());
    let nan = [[f64::NAN, 0.0, 0.0], [R, 1e-3, 0.0]];
    assert!(matches!(
        crack_map(&[[0, 1]], &p, &nan, &r, &cyl, &o),
        Err(AnalysisError::NonFinite { what: "positions", index: 0 })
    ));
    // No pairs: an empty map, not an error.
    let m = crack_map(&[], &p, &p, &r, &cyl, &o).unwrap();
    assert!(m.segments.is_empty() && m.n_separated == 0);
}
