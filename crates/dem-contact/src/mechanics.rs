//! What an integrator needs from a contact besides its force: the reduced
//! mass of the pair (for the dashpots, [`crate::PairInfo::reduced_mass_kg`])
//! and the torques the force and couple put on each body.
//!
//! Each torque helper comes for one contact on [`Vec3`] and, with the same
//! arithmetic, for several side by side over [`Real`] (the `_of` versions,
//! see [`crate::lanes`]).

use crate::lanes::{Real, V3};
use crate::math::Vec3;

/// Reduced mass m1·m2/(m1 + m2) of two bodies of masses `m1_kg` and `m2_kg`,
/// kg.
///
/// A body that forces do not move (a wall, a body whose motion is imposed)
/// is passed as `f64::INFINITY`: the result is then the other mass (both
/// infinite: infinite). Two zero masses give 0. Negative or NaN masses are
/// not checked: the formula is applied as it stands.
#[inline(always)]
pub fn reduced_mass_kg(m1_kg: f64, m2_kg: f64) -> f64 {
    match (m1_kg == f64::INFINITY, m2_kg == f64::INFINITY) {
        (true, true) => f64::INFINITY,
        (true, false) => m2_kg,
        (false, true) => m1_kg,
        (false, false) if m1_kg + m2_kg == 0.0 => 0.0,
        (false, false) => m1_kg * m2_kg / (m1_kg + m2_kg),
    }
}

/// Torque about `center` (m) of `force` (N) acting at `point` (m) plus the
/// pure couple `couple` (N·m): (point − center) × force + couple, N·m.
#[inline]
pub fn torque_about(center: &Vec3, point: &Vec3, force: &Vec3, couple: &Vec3) -> Vec3 {
    torque_about_of(&V3::from(*center), &V3::from(*point), &V3::from(*force), &V3::from(*couple)).into()
}

/// [`torque_about`] for one contact or several side by side.
#[inline(always)]
pub fn torque_about_of<R: Real>(center: &V3<R>, point: &V3<R>, force: &V3<R>, couple: &V3<R>) -> V3<R> {
    (*point - *center).cross(force) + *couple
}

/// The torques of a contact between two bodies, N·m: on body 1 about
/// `center_1` (m) from `force_on_1` (N) at `point` (m) and the couple
/// `moment_on_1` (N·m), and on body 2 about `center_2` (m) from the opposite
/// force and couple (what [`crate::LawOutput`] says body 2 gets).
///
/// With both bodies' centres and the contact point, the two torques and the
/// moments of the two forces about any origin sum to zero: the contact
/// conserves angular momentum.
#[inline]
pub fn contact_torques(
    point: &Vec3,
    center_1: &Vec3,
    center_2: &Vec3,
    force_on_1: &Vec3,
    moment_on_1: &Vec3,
) -> [Vec3; 2] {
    let v = |x: &Vec3| V3::from(*x);
    let [t1, t2] = contact_torques_of(&v(point), &v(center_1), &v(center_2), &v(force_on_1), &v(moment_on_1));
    [t1.into(), t2.into()]
}

/// [`contact_torques`] for one contact or several side by side.
#[inline(always)]
pub fn contact_torques_of<R: Real>(
    point: &V3<R>,
    center_1: &V3<R>,
    center_2: &V3<R>,
    force_on_1: &V3<R>,
    moment_on_1: &V3<R>,
) -> [V3<R>; 2] {
    let minus_one = R::splat(-1.0);
    [
        torque_about_of(center_1, point, force_on_1, moment_on_1),
        torque_about_of(center_2, point, &force_on_1.scale(minus_one), &moment_on_1.scale(minus_one)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::{Lanes, LANES};
    use std::f64::consts::PI;

    #[test]
    fn reduced_mass_of_two_spheres() {
        // Glass spheres of radii 1 mm and 2 mm: m = 4/3 π R³ ρ.
        let mass = |r: f64| 4.0 / 3.0 * PI * r.powi(3) * 2500.0;
        let (m1, m2) = (mass(1e-3), mass(2e-3));
        // m2 = 8 m1, so m* = 8 m1² / 9 m1 = 8/9 m1.
        let expected = 8.0 / 9.0 * m1;
        assert!((reduced_mass_kg(m1, m2) - expected).abs() <= 1e-15 * expected);
        assert_eq!(reduced_mass_kg(m1, m2), reduced_mass_kg(m2, m1));
        assert_eq!(reduced_mass_kg(3.0, 3.0), 1.5);
        // Against a wall (or an imposed body): the sphere's own mass.
        assert_eq!(reduced_mass_kg(m1, f64::INFINITY), m1);
        assert_eq!(reduced_mass_kg(f64::INFINITY, m2), m2);
        assert_eq!(reduced_mass_kg(f64::INFINITY, f64::INFINITY), f64::INFINITY);
        assert_eq!(reduced_mass_kg(0.0, 0.0), 0.0);
        assert_eq!(reduced_mass_kg(0.0, 2.0), 0.0);
    }

    #[test]
    fn torque_is_r_cross_f_plus_the_couple() {
        // F = (0, 0, 2) N at 0.5 m along x: r × F = (0, −1, 0) N·m.
        let t = torque_about(&Vec3::zeros(), &Vec3::new(0.5, 0.0, 0.0), &Vec3::new(0.0, 0.0, 2.0), &Vec3::zeros());
        assert_eq!(t, Vec3::new(0.0, -1.0, 0.0));
        let couple = Vec3::new(0.25, 0.0, 0.0);
        let center = Vec3::new(1.0, 1.0, 1.0);
        let t = torque_about(&center, &(center + Vec3::new(0.0, 3.0, 0.0)), &Vec3::new(1.0, 0.0, 0.0), &couple);
        assert_eq!(t, Vec3::new(0.25, 0.0, -3.0));
    }

    #[test]
    fn contact_torques_conserve_angular_momentum() {
        // Spheres of radii 1 mm and 0.5 mm touching on the x axis; shear
        // force F along y on body 1 at the contact point: both spin about z,
        // by R1·F and R2·F.
        let (r1, r2, f) = (1e-3, 0.5e-3, 2.0);
        let (c1, c2) = (Vec3::zeros(), Vec3::new(r1 + r2, 0.0, 0.0));
        let point = Vec3::new(r1, 0.0, 0.0);
        let force = Vec3::new(0.0, f, 0.0);
        let [t1, t2] = contact_torques(&point, &c1, &c2, &force, &Vec3::zeros());
        assert_eq!(t1, Vec3::new(0.0, 0.0, r1 * f));
        assert_eq!(t2, Vec3::new(0.0, 0.0, r2 * f));
        // About the origin: the torques plus the moment of body 2's force.
        let total = t1 + t2 + c2.cross(&-force);
        assert!(total.norm() < 1e-15, "{total:?}");
        // A couple goes to body 1 and, reversed, to body 2.
        let m = Vec3::new(0.0, 0.0, 1e-4);
        let [u1, u2] = contact_torques(&point, &c1, &c2, &Vec3::zeros(), &m);
        assert_eq!((u1, u2), (m, -m));
    }

    #[test]
    fn lanes_give_the_bits_of_one_contact() {
        let v = |k: usize, s: f64| Vec3::new(s * k as f64 + 0.1, -0.3 * s, s / (k as f64 + 1.0));
        let lane = |f: &dyn Fn(usize) -> Vec3| V3::<Lanes>::from_fn(f);
        let (p, c1, c2) = (lane(&|k| v(k, 1.0)), lane(&|k| v(k, 2.0)), lane(&|k| v(k, -3.0)));
        let (f, m) = (lane(&|k| v(k, 0.7)), lane(&|k| v(k, 1e-3)));
        let [t1, t2] = contact_torques_of(&p, &c1, &c2, &f, &m);
        for l in 0..LANES {
            let one = contact_torques(&p.lane(l), &c1.lane(l), &c2.lane(l), &f.lane(l), &m.lane(l));
            assert_eq!(one, [t1.lane(l), t2.lane(l)]);
        }
    }
}
