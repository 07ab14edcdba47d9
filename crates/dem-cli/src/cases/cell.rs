//! The cell of the lab tests (triaxial, oedometer): six smooth plane walls around a box of grains, each
//! either servo-held at a stress or moved at a set velocity.
//!
//! Faces, by index into [`Cell::walls`]: 0 x-min, 1 x-max, 2 y-min, 3
//! y-max, 4 z-min (the bottom platen), 5 z-max (the top platen). The planes
//! are unbounded, so that no grain slips past a wall's edge when the sample
//! bulges or the platens close in.

use dem_contact::{ContactLaw, Vec3};
use dem_core::record::SampleRegion;
use dem_core::sample::SampleMeasures;
use dem_core::{Servo, ServoArea, Wall, WallShape, World};
use serde::{Deserialize, Serialize};

/// The lateral faces.
pub const LATERAL: [usize; 4] = [0, 1, 2, 3];
/// The bottom platen.
pub const BOTTOM: usize = 4;
/// The top platen.
pub const TOP: usize = 5;

/// The six walls of a triaxial cell (indices into [`World::walls`]).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Cell {
    /// Wall index of each face, in the order of the module documentation.
    pub walls: [usize; 6],
}

impl Cell {
    /// Adds the cell around the box [0, `size`] (m), its walls of `material`.
    pub fn add<L: ContactLaw>(
        world: &mut World<L>,
        size_m: [f64; 3],
        material: u32,
    ) -> Result<Self, dem_core::CoreError> {
        const NAMES: [&str; 6] = ["xmin", "xmax", "ymin", "ymax", "bottom_platen", "top_platen"];
        let mut walls = [0; 6];
        for (face, wall) in walls.iter_mut().enumerate() {
            let (axis, sign) = (face / 2, inward_sign(face));
            let mut point = Vec3::from(size_m) * 0.5;
            point[axis] = if sign > 0.0 { 0.0 } else { size_m[axis] };
            let shape = WallShape::Plane { point, normal: Vec3::ith(axis, sign), bounds: None };
            *wall = world.add_wall(Wall::new(&format!("cell.{}", NAMES[face]), shape, material))?;
        }
        Ok(Cell { walls })
    }

    /// The sample region between the walls (what series.csv measures).
    pub fn region(&self) -> SampleRegion {
        SampleRegion::BetweenWalls { walls: self.walls }
    }

    /// The lower and upper corners of the box the walls enclose, m.
    pub fn corners<L: ContactLaw>(&self, world: &World<L>) -> (Vec3, Vec3) {
        // The cell's walls are planes (Cell::add) that are never reshaped.
        let unknown = Vec3::repeat(f64::NAN);
        self.region().bounds(world).unwrap_or((unknown, unknown))
    }

    /// Edge lengths of the box, m.
    pub fn size<L: ContactLaw>(&self, world: &World<L>) -> Vec3 {
        let (min, max) = self.corners(world);
        max - min
    }

    /// The area face `face` carries: the product of the two other edges.
    fn area(&self, face: usize) -> ServoArea {
        let axis = face / 2;
        let pair = |a: usize| [self.walls[2 * a], self.walls[2 * a + 1]];
        ServoArea::BetweenWalls { first: pair((axis + 1) % 3), second: pair((axis + 2) % 3) }
    }

    /// Normal stress on each face over its current area, Pa (compression positive).
    pub fn stresses<L: ContactLaw>(&self, world: &World<L>) -> [f64; 6] {
        let size = self.size(world);
        std::array::from_fn(|face| {
            let axis = face / 2;
            let area = size[(axis + 1) % 3] * size[(axis + 2) % 3];
            world.wall_normal_stress_pa(self.walls[face], area).unwrap_or(f64::NAN)
        })
    }

    /// The axial stress (the mean of the two platens') and the lateral
    /// stress (the mean of the four side walls'), Pa.
    pub fn axial_and_lateral_stress_pa<L: ContactLaw>(&self, world: &World<L>) -> (f64, f64) {
        let stresses = self.stresses(world);
        let lateral = LATERAL.iter().map(|&f| stresses[f]).sum::<f64>() / 4.0;
        (0.5 * (stresses[BOTTOM] + stresses[TOP]), lateral)
    }

    /// The measures of the grains whose centres lie between the walls
    /// (`None` when the walls have crossed).
    pub fn measures<L: ContactLaw>(&self, world: &World<L>) -> Option<SampleMeasures> {
        let (min, max) = self.corners(world);
        world.sample_measures(min, max)
    }

    /// Servo-holds `faces` at `target_pa` with `gain`, at most `max_speed_m_s`.
    pub fn hold<L: ContactLaw>(
        &self,
        world: &mut World<L>,
        faces: &[usize],
        target_pa: f64,
        gain: f64,
        max_speed_m_s: f64,
    ) -> Result<(), dem_core::CoreError> {
        for &face in faces {
            let servo = Servo { target_stress_pa: target_pa, area: self.area(face), gain, max_speed_m_s };
            world.set_servo(self.walls[face], Some(servo))?;
        }
        Ok(())
    }

    /// Releases face `face` from servo control and moves it at `speed_m_s`
    /// along its inward normal (0: fixed).
    pub fn drive<L: ContactLaw>(
        &self,
        world: &mut World<L>,
        face: usize,
        speed_m_s: f64,
    ) -> Result<(), dem_core::CoreError> {
        let wall = self.walls[face];
        world.set_servo(wall, None)?;
        world.set_wall_velocity(wall, Vec3::ith(face / 2, inward_sign(face) * speed_m_s));
        Ok(())
    }
}

/// +1 for a min face (its inward normal points along its axis), −1 for a max face.
fn inward_sign(face: usize) -> f64 {
    if face.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    }
}
