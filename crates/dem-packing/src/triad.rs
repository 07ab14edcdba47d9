//! Triads: three equal spheres whose centres sit on an equilateral triangle
//! of side one diameter (touching), joined as one rigid clump (the paper's
//! semi-aggregated grains), and the split of a sample into triads and
//! single spheres by a triad fraction.

use crate::error::{PackError, Result};
use dem_contact::Vec3;
use nalgebra::{Quaternion, UnitQuaternion};
use rand::seq::SliceRandom;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One grain to place: a single sphere or a triad of three equal spheres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Radius of the sphere (of each member of a triad), m.
    pub radius_m: f64,
    /// A triad (three spheres) rather than one sphere.
    pub triad: bool,
}

impl Body {
    /// Number of spheres.
    pub fn sphere_count(&self) -> usize {
        if self.triad {
            3
        } else {
            1
        }
    }

    /// Radius of the smallest sphere about the centroid that holds the body, m.
    pub fn bounding_radius_m(&self) -> f64 {
        if self.triad {
            self.radius_m * (1.0 + 2.0 / 3f64.sqrt())
        } else {
            self.radius_m
        }
    }

    /// Member centres relative to the centroid, turned by `orientation`.
    pub fn member_offsets(&self, orientation: &UnitQuaternion<f64>) -> Vec<Vec3> {
        if self.triad {
            triad_offsets(2.0 * self.radius_m, orientation).to_vec()
        } else {
            vec![Vec3::zeros()]
        }
    }
}

/// Centres of a triad of spheres of diameter `d` about its centroid: an
/// equilateral triangle of side d in the body's xy plane, turned by `orientation`.
pub fn triad_offsets(d: f64, orientation: &UnitQuaternion<f64>) -> [Vec3; 3] {
    let rc = d / 3f64.sqrt();
    [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0]
        .map(|a| orientation.transform_vector(&Vec3::new(rc * a.cos(), rc * a.sin(), 0.0)))
}

/// A rotation drawn uniformly (Shoemake's method).
pub fn random_orientation(rng: &mut impl RngExt) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) =
        (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = Quaternion::new(
        a * (2.0 * PI * u2).sin(),
        a * (2.0 * PI * u2).cos(),
        b * (2.0 * PI * u3).sin(),
        b * (2.0 * PI * u3).cos(),
    );
    UnitQuaternion::from_quaternion(q)
}

/// Splits a sample of sphere diameters into bodies: round(f·N/3) triads and
/// the rest single spheres. The diameters are sorted and cut into
/// consecutive triples; the triples that become triads are drawn at random
/// and each is given the diameter with the triple's mean volume, so the
/// mass distribution is kept. Returns bodies in random order.
pub fn split_into_bodies(diameters_m: &[f64], triad_fraction: f64, rng: &mut impl RngExt) -> Result<Vec<Body>> {
    if !(0.0..=1.0).contains(&triad_fraction) {
        return Err(PackError::invalid("triad fraction", triad_fraction, "must be in [0, 1]"));
    }
    let n = diameters_m.len();
    let triads = ((triad_fraction * n as f64 / 3.0).round() as usize).min(n / 3);
    let mut sorted = diameters_m.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut triples: Vec<usize> = (0..n / 3).collect();
    triples.shuffle(rng);
    let mut is_triad = vec![false; n / 3];
    for &t in &triples[..triads] {
        is_triad[t] = true;
    }
    let mut bodies = Vec::with_capacity(n);
    for (t, chunk) in sorted.chunks(3).enumerate() {
        if t < is_triad.len() && is_triad[t] {
            let mean_cube = chunk.iter().map(|d| d.powi(3)).sum::<f64>() / 3.0;
            bodies.push(Body { radius_m: 0.5 * mean_cube.cbrt(), triad: true });
        } else {
            bodies.extend(chunk.iter().map(|d| Body { radius_m: 0.5 * d, triad: false }));
        }
    }
    bodies.shuffle(rng);
    Ok(bodies)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn triad_members_touch() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let q = random_orientation(&mut rng);
        let o = triad_offsets(2e-3, &q);
        for (a, b) in [(0, 1), (1, 2), (0, 2)] {
            assert!(((o[a] - o[b]).norm() - 2e-3).abs() < 1e-15);
        }
        assert!((o[0] + o[1] + o[2]).norm() < 1e-15);
    }

    #[test]
    fn triad_fraction_is_kept() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let d = vec![1e-3; 1000];
        let bodies = split_into_bodies(&d, 0.6, &mut rng).unwrap();
        let in_triads: usize = bodies.iter().filter(|b| b.triad).map(|_| 3).sum();
        assert_eq!(bodies.iter().map(Body::sphere_count).sum::<usize>(), 1000);
        assert!((in_triads as f64 / 1000.0 - 0.6).abs() <= 1.5 / 1000.0, "{in_triads}");
        assert!(split_into_bodies(&d, 1.5, &mut rng).unwrap_err().to_string().contains("triad fraction = 1.5"));
    }
}
