//! The sample columns of `series.csv`: the measures of [`crate::sample`]
//! (stress, fabric, mechanical coordination, porosity) of the spheres whose
//! centres lie in a [`SampleRegion`], written when
//! [`super::RecorderSettings::sample`] names one.

use crate::error::CoreError;
use crate::sample::SampleMeasures;
use crate::wall::WallShape;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use serde::{Deserialize, Serialize};

/// The axis-aligned box whose spheres make the sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum SampleRegion {
    /// A fixed box [`min`, `max`], m.
    Box {
        /// Lower corner, m.
        min: Vec3,
        /// Upper corner, m (greater than `min` on every axis).
        max: Vec3,
    },
    /// The box bounded by six plane walls with axis normals, by index into
    /// [`World::walls`], in the order x-min, x-max, y-min, y-max, z-min,
    /// z-max; read at every row, so it follows walls that move (servo
    /// walls, a loading platen); a removed wall still bounds it where it
    /// was. Each wall's normal points into the box (+x for the x-min wall,
    /// −x for the x-max wall, …).
    BetweenWalls {
        /// The walls x-min, x-max, y-min, y-max, z-min, z-max.
        walls: [usize; 6],
    },
}

/// Names of the sample columns, in order (see [`super::series`] for units).
pub const COLUMNS: [&str; 17] = [
    "stress_xx_pa",
    "stress_yy_pa",
    "stress_zz_pa",
    "stress_xy_pa",
    "stress_xz_pa",
    "stress_yz_pa",
    "mean_stress_pa",
    "deviatoric_stress_pa",
    "fabric_xx",
    "fabric_yy",
    "fabric_zz",
    "fabric_xy",
    "fabric_xz",
    "fabric_yz",
    "mechanical_coordination",
    "porosity",
    "sample_spheres",
];

/// The components of a symmetric tensor in the order of [`COLUMNS`]:
/// xx, yy, zz, xy, xz, yz.
const COMPONENTS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

const AXES: [&str; 3] = ["x", "y", "z"];

impl SampleRegion {
    /// Checks the region against `world`: a box must be finite with
    /// `min < max` on every axis; the walls must exist and be planes whose
    /// normal is the axis of their place, pointing into the box, and must
    /// now enclose a box of positive size.
    pub fn check<L: ContactLaw>(&self, world: &World<L>) -> Result<(), CoreError> {
        if let SampleRegion::BetweenWalls { walls } = self {
            for (slot, &index) in walls.iter().enumerate() {
                let (axis, side) = (slot / 2, ["min", "max"][slot % 2]);
                let field = format!("sample wall {}-{side}", AXES[axis]);
                let Some(wall) = world.walls.get(index) else {
                    return Err(CoreError::invalid(field, index, "no wall with this index"));
                };
                let inward = Vec3::ith(axis, if slot % 2 == 0 { 1.0 } else { -1.0 });
                let aligned = match wall.shape {
                    WallShape::Plane { normal, .. } => (normal - inward).norm() <= 1e-9,
                    WallShape::Cylinder { .. } => false,
                };
                if !aligned {
                    return Err(CoreError::invalid(
                        field,
                        format!("wall {index} `{}`", wall.name),
                        format!(
                            "must be a plane wall with normal [{}, {}, {}] (along the axis, into the sample)",
                            inward.x, inward.y, inward.z
                        ),
                    ));
                }
            }
        }
        let Some((min, max)) = self.bounds(world) else { return Ok(()) };
        for axis in 0..3 {
            if !(min[axis].is_finite() && max[axis].is_finite() && min[axis] < max[axis]) {
                return Err(CoreError::invalid(
                    format!("sample box {}", AXES[axis]),
                    format!("[{}, {}]", min[axis], max[axis]),
                    "must be finite with min < max",
                ));
            }
        }
        Ok(())
    }

    /// The box now, as (min, max), m; `None` when a wall named is missing or
    /// not a plane (refused by [`SampleRegion::check`]).
    pub fn bounds<L: ContactLaw>(&self, world: &World<L>) -> Option<(Vec3, Vec3)> {
        match *self {
            SampleRegion::Box { min, max } => Some((min, max)),
            SampleRegion::BetweenWalls { walls } => {
                let mut corners = [Vec3::zeros(); 2];
                for (slot, &index) in walls.iter().enumerate() {
                    let WallShape::Plane { point, .. } = world.walls.get(index)?.shape else { return None };
                    corners[slot % 2][slot / 2] = point[slot / 2];
                }
                Some((corners[0], corners[1]))
            }
        }
    }

    /// The values of [`COLUMNS`] now, from the contact forces of the last
    /// step; NaN when the box has no volume (walls that crossed).
    pub fn values<L: ContactLaw>(&self, world: &World<L>) -> [f64; 17] {
        columns_of(self.bounds(world).and_then(|(min, max)| world.sample_measures(min, max)))
    }
}

/// The values of [`COLUMNS`] of a sample's measures; NaN without (a box of
/// no volume).
pub fn columns_of(measures: Option<SampleMeasures>) -> [f64; 17] {
    let Some(m) = measures else {
        return [f64::NAN; 17];
    };
    let symmetric = |t: &nalgebra::Matrix3<f64>, (a, b): (usize, usize)| 0.5 * (t[(a, b)] + t[(b, a)]);
    let mut v = [0.0; 17];
    for (k, &ab) in COMPONENTS.iter().enumerate() {
        v[k] = symmetric(&m.stress_pa, ab);
        v[8 + k] = symmetric(&m.fabric, ab);
    }
    v[6] = m.mean_stress_pa();
    v[7] = m.deviatoric_stress_pa();
    v[14] = m.mechanical_coordination;
    v[15] = m.porosity;
    v[16] = m.spheres as f64;
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wall::{box_faces, Wall};
    use crate::Settings;
    use dem_contact::law::CohesiveFrictional;
    use dem_contact::Material;

    /// A world with the six faces of the unit box (walls 0–5) and a
    /// cylinder (wall 6).
    fn boxed() -> World<CohesiveFrictional> {
        let mut world = World::new(CohesiveFrictional::default(), Settings::default());
        let m = world.add_material(Material::frictional("glass", 2500.0, 1e7, 0.3, 0.5)).unwrap();
        for wall in box_faces("cell", &Vec3::zeros(), &Vec3::repeat(1.0), m) {
            world.add_wall(wall).unwrap();
        }
        let drum = WallShape::Cylinder { axis_point: Vec3::zeros(), radius_m: 1.0, z_min_m: 0.0, z_max_m: 1.0 };
        world.add_wall(Wall::new("drum", drum, m)).unwrap();
        world
    }

    fn refusal(region: SampleRegion) -> String {
        region.check(&boxed()).unwrap_err().to_string()
    }

    #[test]
    fn the_box_between_walls_is_read_from_the_walls() {
        let world = boxed();
        let region = SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 5] };
        region.check(&world).unwrap();
        assert_eq!(region.bounds(&world), Some((Vec3::zeros(), Vec3::repeat(1.0))));
        // No sphere: no stress, no fabric, all porosity.
        let values = region.values(&world);
        assert_eq!(values[..14], [0.0; 14]);
        assert_eq!(values[14..], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn the_sample_columns_follow_the_wall_columns_only_when_asked() {
        use crate::record::series::{header, row};
        let world = boxed();
        let region = SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 5] };
        let plain = header(&world, None);
        assert_eq!((plain.len(), plain.last().map(String::as_str)), (7 + 3 * 7, Some("drum_fz_n")));
        let with = header(&world, Some(&region));
        assert_eq!(with[..plain.len()], plain[..]);
        assert_eq!(with[plain.len()..], COLUMNS);
        assert_eq!(row(&world, &world.figures(), 0, None).len(), plain.len());
        assert_eq!(row(&world, &world.figures(), 0, Some(&region.values(&world))).len(), with.len());
    }

    #[test]
    fn walls_that_are_not_axis_planes_facing_the_sample_are_refused() {
        let e = refusal(SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 6] });
        assert!(e.contains("sample wall z-max = wall 6 `drum`: must be a plane wall with normal [0, 0, -1]"), "{e}");
        let e = refusal(SampleRegion::BetweenWalls { walls: [1, 0, 2, 3, 4, 5] });
        assert!(e.contains("sample wall x-min = wall 1 `cell.xmax`"), "{e}");
        let e = refusal(SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 9] });
        assert!(e.contains("sample wall z-max = 9: no wall with this index"), "{e}");
        let e = refusal(SampleRegion::Box { min: Vec3::zeros(), max: Vec3::new(1.0, 0.0, 1.0) });
        assert!(e.contains("sample box y = [0, 0]: must be finite with min < max"), "{e}");
    }

    #[test]
    fn walls_that_crossed_give_nan() {
        let mut world = boxed();
        let region = SampleRegion::BetweenWalls { walls: [0, 1, 2, 3, 4, 5] };
        let WallShape::Plane { normal, bounds, .. } = world.walls[1].shape else { unreachable!() };
        world.place_wall(1, WallShape::Plane { point: Vec3::new(-1.0, 0.5, 0.5), normal, bounds });
        assert!(region.check(&world).unwrap_err().to_string().contains("sample box x = [0, -1]"));
        assert!(region.values(&world).iter().all(|v| v.is_nan()));
    }
}
