//! The vector type of all the physics (nalgebra, f64).

/// A 3-vector of f64 in SI units (positions in m, velocities in m/s, ...).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Component of `v` that is perpendicular to the unit vector `n`.
#[inline]
pub fn tangential_part(v: &Vec3, n: &Vec3) -> Vec3 {
    v - n * v.dot(n)
}
