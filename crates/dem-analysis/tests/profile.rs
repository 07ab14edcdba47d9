//! Case 1: angle of repose of synthetic piles whose angle is known.

mod common;

use common::{synthetic_pile, Rng};
use dem_analysis::{pile_profile, pile_profile_from_points, AnalysisError, PileProfileOptions};

const D: f64 = 2e-3;

#[test]
fn random_sphere_cone_of_37_degrees() {
    let mut rng = Rng::new(1);
    let (pos, radii) = synthetic_pile(&mut rng, 60_000, 0.5 * D, 8e-3, 0.06, 0.03, 37.0, 37.0);
    let p = pile_profile(&pos, &radii, &PileProfileOptions::new(D)).unwrap();
    let (l, r) = (p.left.as_ref().unwrap(), p.right.as_ref().unwrap());
    println!(
        "random spheres, 37°: left {:.3}°, right {:.3}°, mean {:.3}°, H = {:.2} mm, {} + {} points, R² {:.4}/{:.4}",
        l.angle_deg,
        r.angle_deg,
        p.mean_angle_deg.unwrap(),
        p.height * 1e3,
        l.points.len(),
        r.points.len(),
        l.line.r_squared,
        r.line.r_squared
    );
    assert!((l.angle_deg - 37.0).abs() < 0.5, "left {}", l.angle_deg);
    assert!((r.angle_deg - 37.0).abs() < 0.5, "right {}", r.angle_deg);
    assert!(l.line.slope > 0.0 && r.line.slope < 0.0);
    assert!((p.height - 0.03).abs() < 0.5 * D);
    assert!(l.points.len() >= 10 && r.points.len() >= 10);
    // Fitted points lie in the 15%–85% band.
    for q in l.points.iter().chain(&r.points) {
        assert!(q[1] >= p.floor_z + 0.15 * p.height - 1e-12 && q[1] <= p.floor_z + 0.85 * p.height + 1e-12);
    }
}

#[test]
fn lattice_pile_of_37_degrees() {
    // Spheres on a hexagonal lattice (x–z), kept under the 37° surface: the
    // binned surface is a staircase, the fit must still give the slope.
    let (h, xp) = (0.03, 0.06);
    let t = 37f64.to_radians().tan();
    let (r, dz) = (0.5 * D, D * 3f64.sqrt() / 2.0);
    let mut pos = Vec::new();
    for row in 0..40 {
        let z = r + row as f64 * dz;
        let off = if row % 2 == 1 { r } else { 0.0 };
        for col in 0..80 {
            let x = off + col as f64 * D;
            for y in [2e-3, 6e-3] {
                let surf = h - t * (x - xp).abs();
                if z + r <= surf.max(D) {
                    pos.push([x, y, z]);
                }
            }
        }
    }
    let radii = vec![r; pos.len()];
    let p = pile_profile(&pos, &radii, &PileProfileOptions::new(D)).unwrap();
    let (l, rr) = (p.left.as_ref().unwrap(), p.right.as_ref().unwrap());
    println!(
        "lattice, 37°: left {:.3}°, right {:.3}°, mean {:.3}°",
        l.angle_deg,
        rr.angle_deg,
        p.mean_angle_deg.unwrap()
    );
    assert!((l.angle_deg - 37.0).abs() < 0.5, "left {}", l.angle_deg);
    assert!((rr.angle_deg - 37.0).abs() < 0.5, "right {}", rr.angle_deg);
}

#[test]
fn surface_points_cone_and_asymmetric_flanks() {
    // Surface points of a pile with 30° on the left and 42° on the right.
    let (h, xp) = (0.025, 0.05);
    let pts: Vec<[f64; 2]> = (0..=500)
        .map(|i| {
            let x = i as f64 * 2e-4;
            let z =
                if x < xp { h - 30f64.to_radians().tan() * (xp - x) } else { h - 42f64.to_radians().tan() * (x - xp) };
            [x, z.max(0.0)]
        })
        .collect();
    let mut o = PileProfileOptions::new(D);
    o.floor_z = Some(0.0);
    let p = pile_profile_from_points(&pts, &o).unwrap();
    let (l, r) = (p.left.unwrap(), p.right.unwrap());
    println!("surface points 30°/42°: left {:.4}°, right {:.4}°", l.angle_deg, r.angle_deg);
    assert!((l.angle_deg - 30.0).abs() < 0.05);
    assert!((r.angle_deg - 42.0).abs() < 0.05);
    assert!((p.mean_angle_deg.unwrap() - 36.0).abs() < 0.05);
}

#[test]
fn one_sided_pile_reports_one_flank() {
    // A ramp: highest point at the right end, so there is no right flank.
    let pts: Vec<[f64; 2]> = (0..=100).map(|i| [i as f64 * 1e-3, i as f64 * 0.5e-3]).collect();
    let mut o = PileProfileOptions::new(D);
    o.floor_z = Some(0.0);
    let p = pile_profile_from_points(&pts, &o).unwrap();
    assert!(p.right.is_none());
    let l = p.left.unwrap();
    assert!((l.angle_deg - 0.5f64.atan().to_degrees()).abs() < 1e-6);
    assert_eq!(p.mean_angle_deg, Some(l.angle_deg));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let o = PileProfileOptions::new(D);
    assert!(matches!(pile_profile(&[], &[], &o), Err(AnalysisError::Empty { what: "positions" })));
    assert!(matches!(
        pile_profile(&[[0.0, 0.0, 0.0]], &[], &o),
        Err(AnalysisError::LengthMismatch { what: "radii", .. })
    ));
    assert!(matches!(
        pile_profile(&[[0.0, f64::NAN, 0.0]], &[1e-3], &o),
        Err(AnalysisError::NonFinite { what: "positions", index: 0 })
    ));
    assert!(matches!(
        pile_profile(&[[0.0, 0.0, 0.0]], &[1e-3], &PileProfileOptions::new(0.0)),
        Err(AnalysisError::InvalidParameter { name: "bin_width", .. })
    ));
    let mut bad = o;
    bad.lower_fraction = 0.9;
    assert!(pile_profile(&[[0.0, 0.0, 1e-3]], &[1e-3], &bad).is_err());
    // A single grain: a pile of height 2r with no flank points; not an error.
    let p = pile_profile(&[[0.0, 0.0, 1e-3]], &[1e-3], &o).unwrap();
    assert!(p.left.is_none() && p.right.is_none() && p.mean_angle_deg.is_none());
}
