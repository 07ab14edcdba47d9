//! Narrow phase: contact geometry of a sphere with a sphere, a plane or the
//! inside of a vertical cylinder, and the relative motion at the contact.

use crate::lanes::{Real, V3};
use crate::math::{tangential_part, Vec3};
use serde::{Deserialize, Serialize};

/// Where and how deep two bodies touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal pointing from body 1 to body 2.
    pub normal: Vec3,
    /// Overlap (interpenetration depth), m; negative is a gap.
    pub overlap_m: f64,
    /// Contact point (middle of the overlap zone), m.
    pub point: Vec3,
}

/// Sphere–sphere geometry; `None` if the centres coincide.
/// The overlap is r1 + r2 − |x2 − x1| and may be negative (a gap).
#[inline]
pub fn sphere_sphere(x1: &Vec3, r1: f64, x2: &Vec3, r2: f64) -> Option<ContactGeometry> {
    let d = x2 - x1;
    let dist = centre_distance(&d)?;
    let (normal, overlap_m, point) = sphere_pair_frame(&V3::from(*x1), r1, r2, &V3::from(d), dist);
    Some(ContactGeometry { normal: normal.into(), overlap_m, point: point.into() })
}

/// The overlap [`sphere_sphere`] gives, without its normal and contact point
/// (the cheap test of whether a pair touches).
#[inline(always)]
pub fn sphere_sphere_overlap(x1: &Vec3, r1: f64, x2: &Vec3, r2: f64) -> Option<f64> {
    Some(r1 + r2 - centre_distance(&(x2 - x1))?)
}

/// |d|, or `None` if it is zero or NaN (no normal).
#[inline(always)]
fn centre_distance(d: &Vec3) -> Option<f64> {
    let dist = d.norm();
    (!dist.is_nan() && dist > 0.0).then_some(dist)
}

/// Normal, overlap and contact point of spheres of radii `r1`, `r2` at `x1`
/// and `x1 + d`, `dist = |d| > 0` apart, over [`Real`] (the formulas of
/// [`sphere_sphere`]).
#[inline(always)]
fn sphere_pair_frame<R: Real>(x1: &V3<R>, r1: R, r2: R, d: &V3<R>, dist: R) -> (V3<R>, R, V3<R>) {
    let normal = d.unscale(dist);
    let overlap = r1 + r2 - dist;
    (normal, overlap, *x1 + normal.scale(r1 - R::splat(0.5) * overlap))
}

/// Sphere (body 1) against a plane through `plane_point` with unit normal
/// `plane_normal` pointing to the side where particles are (body 2 is the wall).
/// `None` when the centre lies behind the plane (one-sided wall).
#[inline]
pub fn sphere_plane(x: &Vec3, r: f64, plane_point: &Vec3, plane_normal: &Vec3) -> Option<ContactGeometry> {
    let distance = (x - plane_point).dot(plane_normal);
    if distance < 0.0 {
        return None;
    }
    // The contact point is the middle of the overlap zone, as for two spheres:
    // halfway between the plane and the sphere's deepest point.
    Some(ContactGeometry {
        normal: -plane_normal,
        overlap_m: r - distance,
        point: x - plane_normal * (0.5 * (r + distance)),
    })
}

/// Sphere (body 1) inside a vertical cylinder of axis through (`axis_x`, `axis_y`)
/// and radius `cylinder_radius_m` (body 2 is the wall). `None` on the axis itself
/// (no defined normal) or outside the cylinder.
#[inline]
pub fn sphere_cylinder_inside(
    x: &Vec3,
    r: f64,
    axis_x: f64,
    axis_y: f64,
    cylinder_radius_m: f64,
) -> Option<ContactGeometry> {
    let radial = Vec3::new(x.x - axis_x, x.y - axis_y, 0.0);
    let rho = radial.norm();
    if rho.is_nan() || rho <= 0.0 || rho > cylinder_radius_m {
        return None;
    }
    let normal = radial / rho;
    let gap = cylinder_radius_m - rho;
    Some(ContactGeometry { normal, overlap_m: r - gap, point: x + normal * (0.5 * (r + gap)) })
}

/// How the relative velocity of two touching spheres is formed. Its
/// tangential part is the shear increment per unit time; its normal part,
/// (v1 − v2)·n, is the same in both.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelativeVelocity {
    /// From the branch vectors R·n, with the centres' relative velocity
    /// scaled by α = (R1 + R2)/|x2 − x1|: α·(v1 − v2) + (R1·ω1 + R2·ω2) × n
    /// (YADE's `Ig2_Sphere_Sphere_ScGeom::avoidGranularRatcheting`, its
    /// default): a closed cycle of small motions leaves no shear force.
    #[default]
    BranchVectors,
    /// The velocities of the two bodies' material points at the contact
    /// point: v1 + ω1 × (c − x1) − v2 − ω2 × (c − x2). Walls always use it
    /// (as YADE's box–sphere geometry does).
    ContactPoints,
}

/// Motion of one rigid body at a contact point.
#[derive(Clone, Copy, Debug)]
pub struct BodyMotion {
    /// Centre of the body (the sphere's centre, not a clump's centroid), m.
    pub center: Vec3,
    /// Velocity of the body's material point at `center`, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
}

impl BodyMotion {
    /// A body at rest at `center` (or a wall point).
    pub fn at_rest(center: Vec3) -> Self {
        BodyMotion { center, velocity: Vec3::zeros(), angular_velocity: Vec3::zeros() }
    }
}

/// Everything a contact law needs to know about the pair's motion this step.
#[derive(Clone, Copy, Debug)]
pub struct ContactKinematics {
    /// Geometry of the contact.
    pub geometry: ContactGeometry,
    /// Velocity of body 1 relative to body 2 at the contact point, m/s.
    pub relative_velocity: Vec3,
    /// ω1 − ω2, rad/s.
    pub relative_angular_velocity: Vec3,
    /// Mean spin of the pair about the normal, ½(ω1 + ω2)·n, rad/s: the rate at
    /// which the contact plane turns about its normal.
    pub mean_normal_spin: f64,
}

impl ContactKinematics {
    /// Kinematics of the pair from the motion of its two bodies.
    #[inline]
    pub fn new(geometry: ContactGeometry, body_1: &BodyMotion, body_2: &BodyMotion) -> Self {
        let (b1, b2) = (BodyMotionOf::from(body_1), BodyMotionOf::from(body_2));
        let (relative_velocity, relative_angular_velocity, mean_normal_spin) =
            relative_motion(&geometry.point.into(), &geometry.normal.into(), &b1, &b2);
        ContactKinematics {
            geometry,
            relative_velocity: relative_velocity.into(),
            relative_angular_velocity: relative_angular_velocity.into(),
            mean_normal_spin,
        }
    }

    /// Rate of change of the overlap, m/s (positive when approaching).
    #[inline]
    pub fn normal_velocity(&self) -> f64 {
        self.relative_velocity.dot(&self.geometry.normal)
    }

    /// Tangential part of the relative velocity, m/s.
    #[inline]
    pub fn tangential_velocity(&self) -> Vec3 {
        tangential_part(&self.relative_velocity, &self.geometry.normal)
    }
}

/// Relative velocity at `point`, ω1 − ω2 and the mean normal spin of two
/// bodies, over [`Real`] (the formulas of [`ContactKinematics::new`]).
#[inline(always)]
fn relative_motion<R: Real>(
    point: &V3<R>,
    normal: &V3<R>,
    body_1: &BodyMotionOf<R>,
    body_2: &BodyMotionOf<R>,
) -> (V3<R>, V3<R>, R) {
    (
        body_1.velocity_at(point) - body_2.velocity_at(point),
        body_1.angular_velocity - body_2.angular_velocity,
        R::splat(0.5) * (body_1.angular_velocity + body_2.angular_velocity).dot(normal),
    )
}

/// The relative velocity of [`RelativeVelocity::BranchVectors`] for spheres
/// of radii `r1`, `r2` whose centres are `dist` apart along `normal`.
#[inline(always)]
fn branch_vector_velocity<R: Real>(
    normal: &V3<R>,
    dist: R,
    r1: R,
    r2: R,
    body_1: &BodyMotionOf<R>,
    body_2: &BodyMotionOf<R>,
) -> V3<R> {
    let centres = body_1.velocity - body_2.velocity;
    let approach = normal.scale(centres.dot(normal));
    let scale = (r1 + r2) / dist;
    let rolling = (body_1.angular_velocity.scale(r1) + body_2.angular_velocity.scale(r2)).cross(normal);
    approach + (centres - approach).scale(scale) + rolling
}

/// [`BodyMotion`] over [`Real`]: one body, or one per lane.
#[derive(Clone, Copy, Debug)]
pub struct BodyMotionOf<R: Real> {
    /// Centre, m.
    pub center: V3<R>,
    /// Velocity of the centre, m/s.
    pub velocity: V3<R>,
    /// Angular velocity, rad/s.
    pub angular_velocity: V3<R>,
}

impl From<&BodyMotion> for BodyMotionOf<f64> {
    #[inline(always)]
    fn from(b: &BodyMotion) -> Self {
        BodyMotionOf {
            center: b.center.into(),
            velocity: b.velocity.into(),
            angular_velocity: b.angular_velocity.into(),
        }
    }
}

impl<R: Real> BodyMotionOf<R> {
    /// Velocity of the body's material point at `point`, m/s.
    #[inline(always)]
    pub fn velocity_at(&self, point: &V3<R>) -> V3<R> {
        self.velocity + self.angular_velocity.cross(&(*point - self.center))
    }

    /// Lane `l` is `body(l)`.
    #[inline(always)]
    pub fn from_fn(mut body: impl FnMut(usize) -> BodyMotion) -> Self {
        BodyMotionOf {
            center: V3::from_fn(|l| body(l).center),
            velocity: V3::from_fn(|l| body(l).velocity),
            angular_velocity: V3::from_fn(|l| body(l).angular_velocity),
        }
    }
}

/// [`ContactKinematics`] over [`Real`]: one contact, or [`crate::lanes::LANES`] side by side.
#[derive(Clone, Copy, Debug)]
pub struct KinematicsOf<R: Real> {
    /// Unit normal from body 1 to body 2.
    pub normal: V3<R>,
    /// Overlap, m (negative: a gap).
    pub overlap_m: R,
    /// Contact point, m.
    pub point: V3<R>,
    /// Velocity of body 1 relative to body 2 at the contact point, m/s.
    pub relative_velocity: V3<R>,
    /// ω1 − ω2, rad/s.
    pub relative_angular_velocity: V3<R>,
    /// ½(ω1 + ω2)·n, rad/s.
    pub mean_normal_spin: R,
}

impl<R: Real> KinematicsOf<R> {
    /// Two spheres whose centres differ, their relative velocity formed by
    /// `rule`; with [`RelativeVelocity::ContactPoints`], [`sphere_sphere`]
    /// then [`ContactKinematics::new`], with the same bits.
    #[inline(always)]
    pub fn sphere_pair(
        body_1: &BodyMotionOf<R>,
        r1: R,
        body_2: &BodyMotionOf<R>,
        r2: R,
        rule: RelativeVelocity,
    ) -> Self {
        let d = body_2.center - body_1.center;
        let dist = d.norm();
        let (normal, overlap_m, point) = sphere_pair_frame(&body_1.center, r1, r2, &d, dist);
        let (contact_point_velocity, relative_angular_velocity, mean_normal_spin) =
            relative_motion(&point, &normal, body_1, body_2);
        let relative_velocity = match rule {
            RelativeVelocity::BranchVectors => branch_vector_velocity(&normal, dist, r1, r2, body_1, body_2),
            RelativeVelocity::ContactPoints => contact_point_velocity,
        };
        KinematicsOf { normal, overlap_m, point, relative_velocity, relative_angular_velocity, mean_normal_spin }
    }

    /// Lane `l` holds `each(l)`.
    #[inline(always)]
    pub fn from_fn<'a>(each: impl Fn(usize) -> &'a ContactKinematics) -> Self {
        KinematicsOf {
            normal: V3::from_fn(|l| each(l).geometry.normal),
            overlap_m: R::from_fn(|l| each(l).geometry.overlap_m),
            point: V3::from_fn(|l| each(l).geometry.point),
            relative_velocity: V3::from_fn(|l| each(l).relative_velocity),
            relative_angular_velocity: V3::from_fn(|l| each(l).relative_angular_velocity),
            mean_normal_spin: R::from_fn(|l| each(l).mean_normal_spin),
        }
    }

    /// The kinematics of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> ContactKinematics {
        ContactKinematics {
            geometry: ContactGeometry {
                normal: self.normal.lane(l),
                overlap_m: self.overlap_m.lane(l),
                point: self.point.lane(l),
            },
            relative_velocity: self.relative_velocity.lane(l),
            relative_angular_velocity: self.relative_angular_velocity.lane(l),
            mean_normal_spin: self.mean_normal_spin.lane(l),
        }
    }
}

/// Carries a vector that lives in the contact plane (a shear force, a rolling
/// moment) from the old contact frame into the new one: removes the part along
/// the new normal, keeping the length, then turns it about the normal by the
/// pair's mean spin over the step.
#[inline]
pub fn rotate_into_contact_plane(v: &Vec3, new_normal: &Vec3, normal_spin_angle_rad: f64) -> Vec3 {
    carry_into_contact_plane(&V3::from(*v), &V3::from(*new_normal), normal_spin_angle_rad).into()
}

/// [`rotate_into_contact_plane`] for one contact or for several side by side
/// ([`crate::lanes`]).
#[inline(always)]
pub fn carry_into_contact_plane<R: Real>(v: &V3<R>, new_normal: &V3<R>, normal_spin_angle_rad: R) -> V3<R> {
    let zero = R::splat(0.0);
    let len = v.norm();
    let projected = v.tangential_part(new_normal);
    let plen = projected.norm();
    let kept = projected.scale(len / plen);
    // Small rotation about the normal: v + θ n × v, renormalised to keep the length.
    let turned = kept + new_normal.cross(&kept).scale(normal_spin_angle_rad);
    let carried = turned.scale(len / turned.norm());
    // A zero vector stays zero; one along the new normal has no part left.
    let carried = V3::select(plen.eq(zero), &V3::zeros(), &carried);
    V3::select(len.eq(zero), v, &carried)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_sphere_overlap_and_point() {
        let g = sphere_sphere(&Vec3::zeros(), 1.0, &Vec3::new(1.5, 0.0, 0.0), 1.0).unwrap();
        assert!((g.overlap_m - 0.5).abs() < 1e-15);
        assert_eq!(g.normal, Vec3::x());
        assert!((g.point.x - 0.75).abs() < 1e-15);
        assert!(sphere_sphere(&Vec3::zeros(), 1.0, &Vec3::zeros(), 1.0).is_none());
    }

    #[test]
    fn sphere_plane_normal_points_into_wall() {
        let g = sphere_plane(&Vec3::new(0.0, 0.0, 0.9), 1.0, &Vec3::zeros(), &Vec3::z()).unwrap();
        assert!((g.overlap_m - 0.1).abs() < 1e-15);
        assert_eq!(g.normal, -Vec3::z());
        // Middle of the overlap zone: between the plane (z = 0) and the sphere's bottom (z = -0.1).
        assert!((g.point - Vec3::new(0.0, 0.0, -0.05)).norm() < 1e-15);
        assert!(sphere_plane(&Vec3::new(0.0, 0.0, -0.1), 1.0, &Vec3::zeros(), &Vec3::z()).is_none());
    }

    #[test]
    fn sphere_inside_cylinder() {
        let g = sphere_cylinder_inside(&Vec3::new(0.0, 1.8, 5.0), 0.3, 0.0, 0.0, 2.0).unwrap();
        assert!((g.overlap_m - 0.1).abs() < 1e-12);
        assert_eq!(g.normal, Vec3::y());
        assert!((g.point - Vec3::new(0.0, 2.05, 5.0)).norm() < 1e-15);
    }

    #[test]
    fn rotation_keeps_length_and_tangency() {
        let v = Vec3::new(1.0, 0.0, 0.0);
        let n = Vec3::new(0.1, 0.0, 1.0).normalize();
        let r = rotate_into_contact_plane(&v, &n, 0.01);
        assert!((r.norm() - 1.0).abs() < 1e-14);
        assert!(r.dot(&n).abs() < 1e-3);
    }
}
