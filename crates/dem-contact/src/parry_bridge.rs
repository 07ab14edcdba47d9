//! The only module that knows parry3d's math types (glam-based `DVec3`,
//! `Aabb`). The physics works with [`crate::math::Vec3`] (nalgebra); every
//! conversion between the two goes through here. Compiled only with the
//! cargo feature `parry`.

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};

/// Axis-aligned box centred on `center` (m) with half side `half_extent` (m)
/// on every axis.
#[inline]
pub(crate) fn cube_aabb(center: [f64; 3], half_extent: f64) -> Aabb {
    let c = Vector::new(center[0], center[1], center[2]);
    Aabb::from_half_extents(c, Vector::splat(half_extent))
}

/// BVH (binned SAH build) whose leaf `id` is the cube centred on `center`
/// (m) with half side `half_extent` (m), for each `(id, center, half_extent)`.
pub(crate) fn cube_bvh(cubes: impl Iterator<Item = (u32, [f64; 3], f64)>) -> Bvh {
    Bvh::from_iter(BvhBuildStrategy::Binned, cubes.map(|(id, c, h)| (id as usize, cube_aabb(c, h))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// parry's vector (m) to nalgebra vector (m).
    fn from_parry(v: Vector) -> Vec3 {
        Vec3::new(v.x, v.y, v.z)
    }

    #[test]
    fn cube_aabb_has_requested_extent() {
        let b = cube_aabb([1.0, 2.0, 3.0], 0.5);
        assert_eq!(from_parry(b.mins), Vec3::new(0.5, 1.5, 2.5));
        assert_eq!(from_parry(b.maxs), Vec3::new(1.5, 2.5, 3.5));
    }
}
