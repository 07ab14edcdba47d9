//! The vector type of all the physics (nalgebra, f64).

/// A 3-vector of f64 in SI units (positions in m, velocities in m/s, ...).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Component of `v` that is perpendicular to the unit vector `n`.
#[inline]
pub fn tangential_part(v: &Vec3, n: &Vec3) -> Vec3 {
    v - n * v.dot(n)
}

/// `v` scaled down to length `max_len` if it is longer (returns `v` otherwise).
#[inline]
pub fn cap_length(v: Vec3, max_len: f64) -> Vec3 {
    let len2 = v.norm_squared();
    if len2 > max_len * max_len && len2 > 0.0 {
        v * (max_len.max(0.0) / len2.sqrt())
    } else {
        v
    }
}
