//! Containers (an axis-aligned box or a vertical cylinder): volume, inside
//! tests, random placement, the rigid walls that hold a packing, and the
//! exact volume of a sphere inside the container (for the porosity).
//!
//! # Volume of a sphere inside the container
//!
//! The porosity of a packing is 1 − Σᵢ V(sphereᵢ ∩ container) / V(container):
//! spheres cut by the walls count with the part inside only (sphere–sphere
//! overlaps, a few 1e-3 of a grain's volume after compaction, are not
//! subtracted, as in YADE's `porosity()`).
//!
//! * A sphere inside the container counts 4/3·π·r³.
//! * A sphere cut by planes normal to one axis only (one face of a box, or
//!   the floor or top of a cylinder away from its side wall) is computed
//!   analytically: the sphere minus its spherical caps, V_cap = π·h²·(3r − h)/3.
//! * Otherwise (a box edge or corner, or the side wall of a cylinder) the
//!   volume is ∫ A(z) dz over horizontal slices: A(z) is the area of the
//!   slice's disc (radius √(r² − (z − z_c)²)) inside the container's cross
//!   section, exact in closed form (disc ∩ rectangle by inclusion–exclusion
//!   of disc–quadrant areas; disc ∩ circle by the lens formula). The limits
//!   of z are the container's floor and top, so cuts by those planes are
//!   exact; the integral over z is numerical, split where the slice starts
//!   to touch a side (where A is not smooth) and done by adaptive 8-point
//!   Gauss–Legendre quadrature to an absolute tolerance of 1e-10 of the
//!   sphere's volume. The tests check it against closed forms (a sphere on a
//!   box edge or corner, a sphere on the axis of a thin cylinder) and
//!   against an independent polar integration, to better than 1e-8 of the
//!   sphere's volume (the brief asks for 1e-4).

use crate::error::{PackError, Result};
use dem_contact::Vec3;
use dem_core::exact_sum::ExactSum;
use dem_core::wall::{box_faces, Wall, WallShape};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Where a packing lives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Container {
    /// The axis-aligned box [min, max].
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// The inside of a vertical cylinder (axis along z).
    Cylinder {
        /// x of the axis, m.
        axis_x: f64,
        /// y of the axis, m.
        axis_y: f64,
        /// Radius, m.
        radius_m: f64,
        /// Floor, m.
        z_min_m: f64,
        /// Top, m.
        z_max_m: f64,
    },
}

impl Container {
    /// A cylinder of this diameter and height, axis through the origin, floor at z = 0.
    pub fn cylinder(diameter_m: f64, height_m: f64) -> Result<Self> {
        let c = Container::Cylinder {
            axis_x: 0.0,
            axis_y: 0.0,
            radius_m: 0.5 * diameter_m,
            z_min_m: 0.0,
            z_max_m: height_m,
        };
        c.validate()?;
        Ok(c)
    }

    /// The box [0, x] × [0, y] × [0, z].
    pub fn cuboid(size_m: [f64; 3]) -> Result<Self> {
        let c = Container::Box { min: [0.0; 3], max: size_m };
        c.validate()?;
        Ok(c)
    }

    /// Checks that every size is a positive finite number.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(PackError::invalid(name, v, "must be a positive number (m)"))
            }
        };
        match *self {
            Container::Box { min, max } => {
                for (k, axis) in ["size x", "size y", "size z"].iter().enumerate() {
                    if !min[k].is_finite() {
                        return Err(PackError::invalid(format!("box min {}", &axis[5..]), min[k], "must be finite"));
                    }
                    positive(&format!("box {axis}"), max[k] - min[k])?;
                }
                Ok(())
            }
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => {
                if !(axis_x.is_finite() && axis_y.is_finite() && z_min_m.is_finite()) {
                    return Err(PackError::invalid(
                        "cylinder axis",
                        format!("({axis_x}, {axis_y}, {z_min_m})"),
                        "must be finite",
                    ));
                }
                positive("cylinder diameter", 2.0 * radius_m)?;
                positive("cylinder height", z_max_m - z_min_m)
            }
        }
    }

    /// "cylinder D = 37 mm, H = 80 mm" or "box 40 × 40 × 60 mm".
    pub fn describe(&self) -> String {
        match *self {
            Container::Box { min, max } => format!(
                "box {:.4} x {:.4} x {:.4} mm",
                (max[0] - min[0]) * 1e3,
                (max[1] - min[1]) * 1e3,
                (max[2] - min[2]) * 1e3
            ),
            Container::Cylinder { radius_m, z_min_m, z_max_m, .. } => {
                format!("cylinder D = {:.4} mm, H = {:.4} mm", 2e3 * radius_m, (z_max_m - z_min_m) * 1e3)
            }
        }
    }

    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        self.base_area() * self.height()
    }

    /// Area of the horizontal cross section, m².
    pub fn base_area(&self) -> f64 {
        match *self {
            Container::Box { min, max } => (max[0] - min[0]) * (max[1] - min[1]),
            Container::Cylinder { radius_m, .. } => PI * radius_m * radius_m,
        }
    }

    /// Area of the side walls, m².
    pub fn lateral_area(&self) -> f64 {
        match *self {
            Container::Box { min, max } => 2.0 * ((max[0] - min[0]) + (max[1] - min[1])) * (max[2] - min[2]),
            Container::Cylinder { radius_m, z_min_m, z_max_m, .. } => 2.0 * PI * radius_m * (z_max_m - z_min_m),
        }
    }

    /// Floor and top, m.
    pub fn z_range(&self) -> (f64, f64) {
        match *self {
            Container::Box { min, max } => (min[2], max[2]),
            Container::Cylinder { z_min_m, z_max_m, .. } => (z_min_m, z_max_m),
        }
    }

    /// Height, m.
    pub fn height(&self) -> f64 {
        let (a, b) = self.z_range();
        b - a
    }

    /// The same footprint with the top at `z_max_m`.
    pub fn with_top(&self, z_max_m: f64) -> Self {
        match *self {
            Container::Box { min, mut max } => {
                max[2] = z_max_m;
                Container::Box { min, max }
            }
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, .. } => {
                Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m }
            }
        }
    }

    /// Axis-aligned bounding box [min, max].
    pub fn bounds(&self) -> [Vec3; 2] {
        match *self {
            Container::Box { min, max } => [Vec3::from(min), Vec3::from(max)],
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => [
                Vec3::new(axis_x - radius_m, axis_y - radius_m, z_min_m),
                Vec3::new(axis_x + radius_m, axis_y + radius_m, z_max_m),
            ],
        }
    }

    /// Smallest horizontal size (box side or cylinder diameter), m.
    pub fn min_width(&self) -> f64 {
        match *self {
            Container::Box { min, max } => (max[0] - min[0]).min(max[1] - min[1]),
            Container::Cylinder { radius_m, .. } => 2.0 * radius_m,
        }
    }

    /// True if the sphere lies entirely inside (touching counts as inside).
    pub fn contains_sphere(&self, x: &Vec3, r: f64) -> bool {
        match *self {
            Container::Box { min, max } => (0..3).all(|k| x[k] - r >= min[k] && x[k] + r <= max[k]),
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => {
                let rho = (x.x - axis_x).hypot(x.y - axis_y);
                rho + r <= radius_m && x.z - r >= z_min_m && x.z + r <= z_max_m
            }
        }
    }

    /// A uniformly random centre for a sphere of radius `r` lying entirely
    /// inside, or `None` if the sphere cannot fit.
    pub fn random_center(&self, r: f64, rng: &mut impl RngExt) -> Option<Vec3> {
        match *self {
            Container::Box { min, max } => {
                let mut x = Vec3::zeros();
                for k in 0..3 {
                    let (a, b) = (min[k] + r, max[k] - r);
                    if a > b {
                        return None;
                    }
                    x[k] = if a == b { a } else { rng.random_range(a..b) };
                }
                Some(x)
            }
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => {
                let (a, b) = (z_min_m + r, z_max_m - r);
                let room = radius_m - r;
                if a > b || room < 0.0 {
                    return None;
                }
                let rho = room * rng.random_range(0.0..1.0f64).sqrt();
                let theta = rng.random_range(0.0..2.0 * PI);
                let z = if a == b { a } else { rng.random_range(a..b) };
                Some(Vec3::new(axis_x + rho * theta.cos(), axis_y + rho * theta.sin(), z))
            }
        }
    }

    /// The rigid walls that hold a packing, all of `material`: the six faces
    /// of a box (`<name>.xmin` …), or a cylinder's side (`<name>.side`),
    /// floor (`<name>.floor`) and top (`<name>.top`), in that order.
    pub fn walls(&self, name: &str, material: u32) -> Vec<Wall> {
        match *self {
            Container::Box { min, max } => box_faces(name, &Vec3::from(min), &Vec3::from(max), material),
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => {
                // The side reaches a little beyond floor and top so that spheres
                // pressed into them still feel it.
                let margin = 0.5 * radius_m;
                vec![
                    Wall::new(
                        &format!("{name}.side"),
                        WallShape::Cylinder {
                            axis_point: Vec3::new(axis_x, axis_y, 0.0),
                            radius_m,
                            z_min_m: z_min_m - margin,
                            z_max_m: z_max_m + margin,
                        },
                        material,
                    ),
                    Wall::new(
                        &format!("{name}.floor"),
                        WallShape::Plane { point: Vec3::new(axis_x, axis_y, z_min_m), normal: Vec3::z(), bounds: None },
                        material,
                    ),
                    Wall::new(
                        &format!("{name}.top"),
                        WallShape::Plane {
                            point: Vec3::new(axis_x, axis_y, z_max_m),
                            normal: -Vec3::z(),
                            bounds: None,
                        },
                        material,
                    ),
                ]
            }
        }
    }

    /// Which of [`Container::walls`] are side walls (true) or floor/top (false).
    pub fn wall_is_lateral(&self) -> Vec<bool> {
        match self {
            Container::Box { .. } => vec![true, true, true, true, false, false],
            Container::Cylinder { .. } => vec![true, false, false],
        }
    }

    /// Exact volume of the part of a sphere inside the container, m³ (see
    /// the [module documentation](self)).
    pub fn sphere_volume_inside(&self, x: &Vec3, r: f64) -> f64 {
        if r.is_nan() || r <= 0.0 {
            return 0.0;
        }
        match *self {
            Container::Box { min, max } => sphere_box_volume(x, r, &min, &max),
            Container::Cylinder { axis_x, axis_y, radius_m, z_min_m, z_max_m } => {
                sphere_cylinder_volume(x, r, axis_x, axis_y, radius_m, z_min_m, z_max_m)
            }
        }
    }

    /// Volume of the spheres inside the container, m³ (summed exactly, so
    /// in any order and over any split of the spheres: see
    /// [`dem_core::exact_sum`]).
    pub fn solid_volume(&self, positions: &[Vec3], radii: &[f64]) -> f64 {
        positions.iter().zip(radii).map(|(x, &r)| self.sphere_volume_inside(x, r)).collect::<ExactSum>().value()
    }

    /// Porosity over the container's volume: 1 − (volume of the spheres inside) / V.
    pub fn porosity(&self, positions: &[Vec3], radii: &[f64]) -> f64 {
        1.0 - self.solid_volume(positions, radii) / self.volume()
    }
}

/// Volume of a sphere, m³.
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Volume of a spherical cap of height `h` (clamped to [0, 2r]).
fn cap_volume(r: f64, h: f64) -> f64 {
    let h = h.clamp(0.0, 2.0 * r);
    PI * h * h * (3.0 * r - h) / 3.0
}

/// ∫ π(r² − t²) dt from t0 to t1 (slices of an uncut sphere).
fn full_slices(r: f64, t0: f64, t1: f64) -> f64 {
    let f = |t: f64| PI * (r * r * t - t * t * t / 3.0);
    f(t1) - f(t0)
}

fn sphere_box_volume(x: &Vec3, r: f64, min: &[f64; 3], max: &[f64; 3]) -> f64 {
    let mut cut_axes = Vec::with_capacity(3);
    for k in 0..3 {
        if x[k] + r <= min[k] || x[k] - r >= max[k] {
            return 0.0;
        }
        if x[k] - r < min[k] || x[k] + r > max[k] {
            cut_axes.push(k);
        }
    }
    match cut_axes.as_slice() {
        [] => sphere_volume(r),
        &[k] => {
            // Planes of one axis only: the sphere minus its caps.
            let below = (min[k] - (x[k] - r)).max(0.0);
            let above = ((x[k] + r) - max[k]).max(0.0);
            sphere_volume(r) - cap_volume(r, below) - cap_volume(r, above)
        }
        _ => {
            let (t0, t1) = ((min[2] - x.z).max(-r), (max[2] - x.z).min(r));
            let (x0, x1) = (min[0] - x.x, max[0] - x.x);
            let (y0, y1) = (min[1] - x.y, max[1] - x.y);
            let mut kinks = Vec::with_capacity(16);
            for e in [x0, x1, y0, y1] {
                kinks.push(e.abs());
            }
            for ex in [x0, x1] {
                for ey in [y0, y1] {
                    kinks.push(ex.hypot(ey));
                }
            }
            let area = |t: f64| disc_rectangle_area((r * r - t * t).max(0.0).sqrt(), x0, x1, y0, y1);
            let inside = |t: f64| {
                let rho = (r * r - t * t).max(0.0).sqrt();
                -x0 >= rho && x1 >= rho && -y0 >= rho && y1 >= rho
            };
            slice_integral(r, t0, t1, &kinks, area, inside)
        }
    }
}

fn sphere_cylinder_volume(x: &Vec3, r: f64, ax: f64, ay: f64, radius: f64, z_min: f64, z_max: f64) -> f64 {
    let (t0, t1) = ((z_min - x.z).max(-r), (z_max - x.z).min(r));
    if t1 <= t0 {
        return 0.0;
    }
    let d = (x.x - ax).hypot(x.y - ay);
    if d + r <= radius {
        return full_slices(r, t0, t1);
    }
    if d >= radius + r {
        return 0.0;
    }
    let kinks = [(radius - d).abs(), d + radius];
    let area = |t: f64| disc_in_circle_area((r * r - t * t).max(0.0).sqrt(), d, radius);
    let inside = |t: f64| d + (r * r - t * t).max(0.0).sqrt() <= radius;
    slice_integral(r, t0, t1, &kinks, area, inside)
}

/// ∫ A(t) dt over [t0, t1] ⊂ [−r, r] for slices of a sphere of radius r:
/// split at the heights where the slice radius equals one of `kinks`, exact
/// on pieces whose slice lies entirely inside (`inside` at the midpoint),
/// adaptive Gauss–Legendre elsewhere.
fn slice_integral(
    r: f64,
    t0: f64,
    t1: f64,
    kinks: &[f64],
    area: impl Fn(f64) -> f64,
    inside: impl Fn(f64) -> bool,
) -> f64 {
    if t1 <= t0 {
        return 0.0;
    }
    let mut cuts = vec![t0, t1];
    for &e in kinks {
        if e < r {
            let t = (r * r - e * e).sqrt();
            for c in [-t, t] {
                if c > t0 && c < t1 {
                    cuts.push(c);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let tol = 1e-10 * sphere_volume(r);
    let mut total = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        if inside(0.5 * (a + b)) {
            total += full_slices(r, a, b);
        } else {
            total += adaptive_gauss_legendre(&area, a, b, tol);
        }
    }
    total
}

/// Nodes and weights of 8-point Gauss–Legendre quadrature (published to 16 digits).
#[allow(clippy::excessive_precision)]
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

fn gauss_legendre_8(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
    GL8.iter().map(|&(x, w)| w * (f(m - h * x) + f(m + h * x))).sum::<f64>() * h
}

fn adaptive_gauss_legendre(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    fn recurse(f: &impl Fn(f64) -> f64, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
        let m = 0.5 * (a + b);
        let (left, right) = (gauss_legendre_8(f, a, m), gauss_legendre_8(f, m, b));
        if depth >= 14 || (left + right - whole).abs() <= tol {
            left + right
        } else {
            recurse(f, a, m, left, 0.5 * tol, depth + 1) + recurse(f, m, b, right, 0.5 * tol, depth + 1)
        }
    }
    recurse(f, a, b, gauss_legendre_8(f, a, b), tol, 0)
}

/// ∫ from −ρ to x of √(ρ² − s²) ds (x clamped to [−ρ, ρ]).
fn half_chord_integral(x: f64, rho: f64) -> f64 {
    let x = x.clamp(-rho, rho);
    0.5 * (x * (rho * rho - x * x).max(0.0).sqrt() + rho * rho * (x / rho).clamp(-1.0, 1.0).asin())
        + 0.25 * PI * rho * rho
}

/// Area of the disc of radius ρ centred at the origin within {X ≤ x, Y ≤ y}.
fn disc_quadrant_area(x: f64, y: f64, rho: f64) -> f64 {
    if rho.is_nan() || rho <= 0.0 || x <= -rho || y <= -rho {
        return 0.0;
    }
    let g = |s: f64| half_chord_integral(s, rho);
    let xc = x.min(rho);
    if y >= rho {
        return 2.0 * (g(xc) - g(-rho));
    }
    let a = (rho * rho - y * y).sqrt();
    let mut area = 0.0;
    // |X| > a: the whole chord is below y (y ≥ 0) or above it (y < 0).
    let outer = |lo: f64, hi: f64| if y >= 0.0 { 2.0 * (g(hi) - g(lo)) } else { 0.0 };
    // |X| < a: the chord from −s(X) up to y.
    let inner = |lo: f64, hi: f64| y * (hi - lo) + (g(hi) - g(lo));
    area += outer(-rho, xc.min(-a));
    if xc > -a {
        area += inner(-a, xc.min(a));
    }
    if xc > a {
        area += outer(a, xc);
    }
    area
}

/// Area of the disc of radius ρ at the origin inside the rectangle [x0, x1] × [y0, y1].
fn disc_rectangle_area(rho: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let f = |x: f64, y: f64| disc_quadrant_area(x, y, rho);
    (f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)).max(0.0)
}

/// Area of a disc of radius ρ whose centre is at distance d from the centre
/// of a circle of radius R, inside that circle. Written as the disc's part
/// on the inner side of the common chord plus the circle's segment beyond
/// it, in a form without cancellation when R ≫ ρ.
fn disc_in_circle_area(rho: f64, d: f64, big_r: f64) -> f64 {
    if rho.is_nan() || rho <= 0.0 {
        return 0.0;
    }
    if d + rho <= big_r {
        return PI * rho * rho;
    }
    if d >= big_r + rho {
        return 0.0;
    }
    if d + big_r <= rho {
        return PI * big_r * big_r;
    }
    // e: distance from the disc's centre to the circle, inwards; u: height of
    // the circle's segment beyond the chord; h: signed distance from the
    // disc's centre to the chord (positive: the centre is on the inner side).
    let e = big_r - d;
    let u = ((rho - e) * (rho + e) / (2.0 * d)).max(0.0);
    let h = (e - u).clamp(-rho, rho);
    let y = (u * (2.0 * big_r - u)).max(0.0).sqrt().min(rho);
    let disc_part = rho * rho * (-h / rho).acos() + h * y;
    let theta = y.atan2(big_r - u);
    let x = 2.0 * theta;
    // θ − sinθ·cosθ = (x − sin x)/2, by its series for small x.
    let segment = if x < 0.05 {
        let x2 = x * x;
        x * x2 / 12.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0)))
    } else {
        0.5 * (x - x.sin())
    };
    disc_part + big_r * big_r * segment
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent check for the cylinder: V = ∫₀ʳ 2√(r² − s²)·s·Θ(s) ds in
    /// polar coordinates about the sphere's axis, Θ(s) the angle of the circle
    /// of radius s inside the cylinder, by the midpoint rule (unbounded z).
    fn polar_cylinder_volume(d: f64, r: f64, big_r: f64) -> f64 {
        let n = 400_000;
        let h = r / n as f64;
        (0..n)
            .map(|i| {
                let s = (i as f64 + 0.5) * h;
                // Points at distance s from the sphere's axis, at angle φ from the
                // direction away from the cylinder's axis, are inside when
                // d² + s² + 2ds·cos φ < R².
                let c = ((big_r * big_r - d * d - s * s) / (2.0 * d * s)).clamp(-1.0, 1.0);
                let theta = 2.0 * (PI - c.acos());
                2.0 * (r * r - s * s).sqrt() * s * theta * h
            })
            .sum()
    }

    #[test]
    fn box_edge_and_corner_are_exact_fractions() {
        let min = [0.0; 3];
        let max = [1.0; 3];
        let r = 0.1;
        let v = sphere_volume(r);
        let edge = sphere_box_volume(&Vec3::new(0.0, 0.0, 0.5), r, &min, &max);
        let corner = sphere_box_volume(&Vec3::new(0.0, 0.0, 0.0), r, &min, &max);
        let face = sphere_box_volume(&Vec3::new(0.5, 1.0, 0.5), r, &min, &max);
        assert!((edge / v - 0.25).abs() < 1e-9, "edge {}", edge / v);
        assert!((corner / v - 0.125).abs() < 1e-9, "corner {}", corner / v);
        assert!((face / v - 0.5).abs() < 1e-12);
    }

    #[test]
    fn box_volume_does_not_depend_on_the_slicing_axis() {
        // The same sphere and box with the axes permuted: z-slicing sees different cuts.
        let r = 0.3;
        let x = Vec3::new(0.1, 0.85, 0.45);
        let (min, max) = ([0.0, 0.0, 0.0], [1.0, 1.0, 0.6]);
        let a = sphere_box_volume(&x, r, &min, &max);
        let xp = Vec3::new(x.z, x.x, x.y);
        let b = sphere_box_volume(&xp, r, &[min[2], min[0], min[1]], &[max[2], max[0], max[1]]);
        let c = sphere_box_volume(&Vec3::new(x.y, x.z, x.x), r, &[min[1], min[2], min[0]], &[max[1], max[2], max[0]]);
        let v = sphere_volume(r);
        assert!(((a - b) / v).abs() < 1e-8 && ((a - c) / v).abs() < 1e-8, "{a} {b} {c}");
        assert!(a < v && a > 0.2 * v);
    }

    #[test]
    fn sphere_on_the_axis_of_a_thin_cylinder_is_a_napkin_ring_complement() {
        let (r, big_r) = (1.0f64, 0.6f64);
        let exact = 4.0 / 3.0 * PI * (r * r * r - (r * r - big_r * big_r).powf(1.5));
        let got = sphere_cylinder_volume(&Vec3::new(1e-12, 0.0, 0.0), r, 0.0, 0.0, big_r, -5.0, 5.0);
        assert!(((got - exact) / sphere_volume(r)).abs() < 1e-8, "{got} vs {exact}");
    }

    #[test]
    fn cylinder_side_matches_an_independent_polar_integration() {
        let r = 1.0;
        for (d, big_r) in [(17.5, 18.0), (18.0, 18.0), (17.9, 18.0), (1.5, 2.0), (2.4, 2.0), (0.3, 1.1)] {
            let got = sphere_cylinder_volume(&Vec3::new(d, 0.0, 0.0), r, 0.0, 0.0, big_r, -5.0, 5.0);
            let reference = polar_cylinder_volume(d, r, big_r);
            let err = (got - reference).abs() / sphere_volume(r);
            assert!(err < 1e-7, "d = {d}, R = {big_r}: {got} vs {reference} ({err:e})");
        }
    }

    #[test]
    fn cylinder_floor_and_side_together() {
        // A sphere centred on the rim of the floor of a very wide cylinder: a quarter.
        let r = 1e-3;
        let c = Container::Cylinder { axis_x: 0.0, axis_y: 0.0, radius_m: 1e3, z_min_m: 0.0, z_max_m: 1.0 };
        let got = c.sphere_volume_inside(&Vec3::new(1e3, 0.0, 0.0), r) / sphere_volume(r);
        assert!((got - 0.25).abs() < 1e-6, "{got}");
        // Floor only: analytic cap.
        let got = c.sphere_volume_inside(&Vec3::new(0.0, 0.0, 0.5e-3), r) / sphere_volume(r);
        let exact = 1.0 - cap_volume(r, 0.5e-3) / sphere_volume(r);
        assert!((got - exact).abs() < 1e-12);
    }

    #[test]
    fn porosity_of_an_empty_and_a_full_box() {
        let c = Container::cuboid([1.0, 1.0, 1.0]).unwrap();
        assert_eq!(c.porosity(&[], &[]), 1.0);
        // A sphere much larger than the box fills it.
        let n = c.porosity(&[Vec3::new(0.5, 0.5, 0.5)], &[10.0]);
        assert!(n.abs() < 1e-9, "{n}");
    }
}
