//! Stress-controlled (servo) plane walls, as YADE's
//! `TriaxialStressController` and LIGGGHTS' servo walls: every step the
//! wall's velocity along its normal is set so that the normal stress the
//! particles exert on it approaches a target.
//!
//! The stress on a wall is σ = −F·n / A (Pa, compression positive), with F
//! the force the particles exerted on the wall in the last step, n its unit
//! normal (towards the particles) and A its area. The wall moves towards the
//! particles when σ is below the target and away when above, by
//!
//! Δx = gain · (σ_target − σ)·A / K per step, at most `max_speed`·dt,
//!
//! where K (N/m) is the sum, over the wall's contacts of the last step, of
//! harmonic-mean normal stiffnesses E·R (the cohesive-frictional law's kn).
//! A gain of 1 would close the force error in one step if the particles
//! did not move; smaller gains leave the grains time to rearrange. With no
//! contact the wall moves at `max_speed` towards the particles.

use crate::error::CoreError;
use crate::wall::{Wall, WallShape};
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use serde::{Deserialize, Serialize};

/// The stress control of one plane wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    /// Normal stress to hold, Pa (compression positive, > 0).
    pub target_stress_pa: f64,
    /// The area the stress acts on.
    pub area: ServoArea,
    /// Fraction of the force error closed per step through the contact
    /// stiffness, in (0, 1] ([`Servo::DEFAULT_GAIN`]).
    pub gain: f64,
    /// Largest speed of the wall, m/s (> 0).
    pub max_speed_m_s: f64,
}

/// What area a servo wall's force is divided by.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ServoArea {
    /// A constant area, m².
    Fixed {
        /// The area, m².
        area_m2: f64,
    },
    /// The product of the distances between two pairs of parallel plane
    /// walls (by index), as the face of a box whose other faces move: for
    /// the x faces of a box, the y faces and the z faces.
    BetweenWalls {
        /// The two walls of the first pair.
        first: [usize; 2],
        /// The two walls of the second pair.
        second: [usize; 2],
    },
}

impl Servo {
    /// The default gain: a quarter of the force error per step.
    pub const DEFAULT_GAIN: f64 = 0.25;

    /// A servo with the default gain and a maximum speed that moves the wall
    /// by at most 1e-3 of `radius_m` per step of `dt_s`.
    pub fn new(target_stress_pa: f64, area: ServoArea, radius_m: f64, dt_s: f64) -> Self {
        Servo { target_stress_pa, area, gain: Self::DEFAULT_GAIN, max_speed_m_s: 1e-3 * radius_m / dt_s }
    }
}

/// The point and unit normal of a plane wall.
fn plane(wall: &Wall) -> Option<(Vec3, Vec3)> {
    match wall.shape {
        WallShape::Plane { point, normal, .. } => Some((point, normal)),
        WallShape::Cylinder { .. } => None,
    }
}

impl<L: ContactLaw> World<L> {
    /// Puts plane wall `wall` under stress control (or releases it, with
    /// `None`), checking the servo's values and the walls its area names.
    pub fn set_servo(&mut self, wall: usize, servo: Option<Servo>) -> Result<(), CoreError> {
        let what = |field: &str| format!("wall {wall} servo {field}");
        let Some(target) = self.walls.get(wall) else {
            return Err(CoreError::invalid("servo wall", wall, "no wall with this index"));
        };
        if let Some(servo) = servo {
            if plane(target).is_none() {
                return Err(CoreError::invalid(
                    what("wall"),
                    &target.name,
                    "only a plane wall can be servo-controlled",
                ));
            }
            if !(servo.target_stress_pa.is_finite() && servo.target_stress_pa > 0.0) {
                return Err(CoreError::invalid(what("target_stress_pa"), servo.target_stress_pa, "must be positive"));
            }
            if !(servo.gain > 0.0 && servo.gain <= 1.0) {
                return Err(CoreError::invalid(what("gain"), servo.gain, "must be in (0, 1]"));
            }
            if !(servo.max_speed_m_s.is_finite() && servo.max_speed_m_s > 0.0) {
                return Err(CoreError::invalid(what("max_speed_m_s"), servo.max_speed_m_s, "must be positive"));
            }
            match self.servo_area_m2(&servo.area) {
                Some(a) if a.is_finite() && a > 0.0 => {}
                a => {
                    return Err(CoreError::invalid(
                        what("area"),
                        format!("{a:?}"),
                        "must be a positive area between plane walls",
                    ))
                }
            }
        }
        self.walls[wall].servo = servo;
        Ok(())
    }

    /// The area of `area`, m² (`None` if it names walls that are not planes).
    pub fn servo_area_m2(&self, area: &ServoArea) -> Option<f64> {
        match *area {
            ServoArea::Fixed { area_m2 } => Some(area_m2),
            ServoArea::BetweenWalls { first, second } => {
                let gap = |[a, b]: [usize; 2]| -> Option<f64> {
                    let (pa, na) = plane(self.walls.get(a)?)?;
                    let (pb, _) = plane(self.walls.get(b)?)?;
                    Some((pb - pa).dot(&na).abs())
                };
                Some(gap(first)? * gap(second)?)
            }
        }
    }

    /// The normal stress on plane wall `w`, Pa (compression positive), over
    /// `area_m2`.
    pub fn wall_normal_stress_pa(&self, w: usize, area_m2: f64) -> Option<f64> {
        let (_, normal) = plane(&self.walls[w])?;
        Some(-self.walls[w].force.dot(&normal) / area_m2)
    }

    /// The terms of the servo walls' stiffness: for each live contact of a
    /// servo wall, in the order of the sphere–wall pairs, (sphere, wall,
    /// stiffness in N/m: 2 E_s E_w / (E_s + E_w) × the sphere's radius).
    pub(crate) fn servo_stiffness_terms(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let pairs = self.wall_pairs.pairs.iter().zip(&self.wall_pairs.results);
        pairs.filter(|(_, r)| r.alive).filter_map(|(pair, _)| {
            let [i, w] = pair.map(|v| v as usize);
            self.walls[w].servo?;
            let e_sphere = self.materials[self.spheres.material[i] as usize].young_pa;
            let e_wall = self.materials[self.walls[w].material as usize].young_pa;
            Some((i, w, 2.0 * e_sphere * e_wall / (e_sphere + e_wall) * self.spheres.radius[i]))
        })
    }

    /// Sets the velocity of every servo wall from the forces of this step
    /// and each wall's `stiffness` (N/m, [`World::servo_stiffness_terms`] summed).
    pub(crate) fn drive_servo_walls(&mut self, stiffness: &[f64]) {
        let dt = self.settings.dt_s;
        let force_errors: Vec<Option<f64>> = (0..self.walls.len())
            .map(|w| {
                let servo = self.walls[w].servo.filter(|_| self.walls[w].active)?;
                let area = self.servo_area_m2(&servo.area)?;
                Some((servo.target_stress_pa - self.wall_normal_stress_pa(w, area)?) * area)
            })
            .collect();
        for ((wall, &k), force_error) in self.walls.iter_mut().zip(stiffness).zip(force_errors) {
            let (Some(servo), Some(force_error), Some((_, normal))) = (wall.servo, force_error, plane(wall)) else {
                continue;
            };
            let speed =
                if k > 0.0 { servo.gain * force_error / (k * dt) } else { servo.max_speed_m_s.copysign(force_error) };
            wall.velocity = normal * speed.clamp(-servo.max_speed_m_s, servo.max_speed_m_s);
        }
    }
}
