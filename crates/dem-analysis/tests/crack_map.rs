//! Case 3 crack maps: a synthetic cylinder whose surface network opens along
//! a vertical line at a known angle.

mod common;

use common::Rng;
use dem_analysis::plot::colormap;
use dem_analysis::{crack_map, AnalysisError, ColorRange, CrackMapOptions, Cylinder, DistanceMeasure};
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

#[test]
fn fixed_scale_runs_from_the_initial_mean_to_separation_whatever_the_strain() {
    // The shell opened by a 1 mm wedge at 100°, with grain k (on the
    // surface) thrown 25 mm off it: a crack and one outlier.
    let mut rng = Rng::new(7);
    let (pos0, radii, pairs, _) = shell(&mut rng);
    let mut pos = open_wedge(&pos0, 100f64.to_radians(), 1e-3);
    let k = 5;
    pos[k] = [pos[k][0] * 2.35, pos[k][1] * 2.35, pos[k][2]];
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, R);
    let o = CrackMapOptions::default();
    let before = crack_map(&pairs, &pos0, &pos0, &radii, &cyl, &o).unwrap();
    let after = crack_map(&pairs, &pos0, &pos, &radii, &cyl, &o).unwrap();
    // Blue at the initial mean, red at the threshold plus 1 % of r_i + r_j (= D here).
    for m in [&before, &after] {
        assert_eq!(m.color_min, m.initial_mean);
        assert!((m.separation - (m.threshold + 0.01 * D)).abs() < 1e-15);
        assert_eq!(m.color_max, m.separation);
    }
    // The same scale before and after, though one pair is now 25 mm long.
    let outlier = after.segments.iter().filter(|s| s.i == k || s.j == k).map(|s| s.value).fold(0.0, f64::max);
    assert!(outlier > 20e-3, "outlier pair {outlier} m");
    assert_eq!((before.color_min, before.color_max), (after.color_min, after.color_max));
    // Value → colour: dark blue at and below the threshold (the initial
    // mean), green half way, dark red at separation, saturated beyond.
    let colour = |v: f64| colormap(after.color_fraction(v));
    assert_eq!(colour(after.threshold), (0, 0, 128));
    assert_eq!(colour(after.threshold - 1e-3), (0, 0, 128));
    assert_eq!(colour(0.5 * (after.color_min + after.color_max)), (128, 255, 128));
    assert_eq!(colour(after.separation), (128, 0, 0));
    assert_eq!(colour(outlier), (128, 0, 0));
    assert_eq!(colour(f64::NAN), (128, 128, 128));
    // The crack's pairs (opened by 1 mm) are red.
    assert!(after.n_separated > 0);
    assert!(after.segments.iter().filter(|s| s.separated).all(|s| after.color_fraction(s.value) == 1.0));
    // The old per-map scale, for contrast: the outlier sets its red end.
    let per_map = CrackMapOptions { color_range: ColorRange::MinToMax, ..o };
    assert_eq!(crack_map(&pairs, &pos0, &pos, &radii, &cyl, &per_map).unwrap().color_max, outlier);
}

#[test]
fn a_pair_across_the_seam_is_cut_at_both_edges() {
    let cyl = Cylinder::vertical(0.0, 0.0, 0.0, R);
    let rho = R - 0.5 * D;
    let at = |deg: f64, z: f64| {
        let t = deg.to_radians();
        [rho * t.cos(), rho * t.sin(), z]
    };
    // Grains 1° either side of θ = 0 at z = 10 and 12 mm, and a pair away from the seam.
    let pos = [at(-1.0, 10e-3), at(1.0, 12e-3), at(90.0, 10e-3), at(92.0, 12e-3)];
    let radii = [0.5 * D; 4];
    let pairs = [[0, 1], [1, 0], [2, 3]];
    let map = crack_map(&pairs, &pos, &pos, &radii, &cyl, &CrackMapOptions::default()).unwrap();
    let c = map.circumference;
    let step = 1f64.to_radians() * R;
    assert_eq!(map.segments.iter().map(|s| s.wraps).collect::<Vec<_>>(), [true, true, false]);
    for s in &map.segments[..2] {
        let pieces = s.pieces(c);
        assert_eq!(pieces.len(), 2, "{s:?}");
        // Each piece stays on the map and is as short as the pair: none
        // runs across the map.
        for [a, b] in &pieces {
            for p in [a, b] {
                assert!((0.0..=c).contains(&p[0]), "{pieces:?}");
            }
            assert!((b[0] - a[0]).abs() <= step + 1e-12, "{pieces:?}");
        }
        // They meet the seam at the middle height, one on each edge.
        let seam: Vec<[f64; 2]> = vec![pieces[0][1], pieces[1][0]];
        assert!(seam.iter().all(|p| (p[1] - 11e-3).abs() < 1e-12));
        assert_eq!((seam[0][0] + seam[1][0]).to_bits(), c.to_bits());
        // And the two pieces add up to the segment.
        let ds: f64 = pieces.iter().map(|[a, b]| (b[0] - a[0]).abs()).sum();
        assert!((ds - 2.0 * step).abs() < 1e-12);
    }
    let s = &map.segments[2];
    assert_eq!(s.pieces(c), vec![[s.a, s.b]]);
}
