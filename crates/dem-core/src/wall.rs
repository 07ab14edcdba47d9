//! Rigid walls: planes (optionally bounded to a rectangle) and the inside of
//! a vertical cylinder. A box is six bounded planes (see [`box_faces`]).
//! Walls translate at a prescribed velocity, can be removed at a given time,
//! and record the force the particles exert on them every step.

pub use crate::servo::{Servo, ServoArea};
use dem_contact::geometry::{sphere_cylinder_inside, sphere_plane, ContactGeometry};
use dem_contact::Vec3;
use serde::{Deserialize, Serialize};

/// A rectangle on a plane: centred at the plane's point, spanned by two
/// in-plane unit axes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rectangle {
    /// First in-plane unit axis.
    pub axis_u: Vec3,
    /// Second in-plane unit axis (normal × axis_u).
    pub axis_v: Vec3,
    /// Half sizes along axis_u and axis_v, m.
    pub half_size_m: [f64; 2],
}

/// The geometry of a wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// A plane through `point` whose unit `normal` points to the particles' side.
    Plane {
        /// A point of the plane (the rectangle's centre when bounded), m.
        point: Vec3,
        /// Unit normal towards the particles.
        normal: Vec3,
        /// Limits of the plane; `None`: infinite.
        bounds: Option<Rectangle>,
    },
    /// The inside of a cylinder whose axis is vertical (along z).
    Cylinder {
        /// A point of the axis (x, y used; z ignored), m.
        axis_point: Vec3,
        /// Radius, m.
        radius_m: f64,
        /// Lower end, m.
        z_min_m: f64,
        /// Upper end, m.
        z_max_m: f64,
    },
}

impl WallShape {
    /// Contact geometry with a sphere (the sphere is body 1), if it can touch:
    /// `None` when its centre is beyond a bounded plane's edge or a
    /// cylinder's ends, or when [`WallShape::surface_contact`] gives none.
    #[inline]
    pub fn contact(&self, x: &Vec3, r: f64) -> Option<ContactGeometry> {
        match self {
            WallShape::Plane { point, bounds: Some(rect), .. } => {
                let d = x - point;
                if d.dot(&rect.axis_u).abs() > rect.half_size_m[0] || d.dot(&rect.axis_v).abs() > rect.half_size_m[1] {
                    return None;
                }
            }
            WallShape::Cylinder { z_min_m, z_max_m, .. } => {
                if x.z < *z_min_m || x.z > *z_max_m {
                    return None;
                }
            }
            WallShape::Plane { bounds: None, .. } => {}
        }
        self.surface_contact(x, r)
    }

    /// Contact geometry with a sphere against the wall's surface extended
    /// beyond its edges (the whole plane, the whole cylinder): what a bond
    /// to the wall holds to. `None` when the centre is behind the plane, on
    /// the cylinder's axis or outside it.
    #[inline]
    pub fn surface_contact(&self, x: &Vec3, r: f64) -> Option<ContactGeometry> {
        match self {
            WallShape::Plane { point, normal, .. } => sphere_plane(x, r, point, normal),
            WallShape::Cylinder { axis_point, radius_m, .. } => {
                sphere_cylinder_inside(x, r, axis_point.x, axis_point.y, *radius_m)
            }
        }
    }

    /// True if a sphere at `x` of radius `r` may touch the wall after either
    /// moves by up to `margin_m / 2` (the broad-phase test for wall candidates).
    pub fn may_touch(&self, x: &Vec3, r: f64, margin_m: f64) -> bool {
        match self {
            WallShape::Plane { point, normal, bounds } => {
                let d = x - point;
                if let Some(rect) = bounds {
                    if d.dot(&rect.axis_u).abs() > rect.half_size_m[0] + margin_m
                        || d.dot(&rect.axis_v).abs() > rect.half_size_m[1] + margin_m
                    {
                        return false;
                    }
                }
                let distance = d.dot(normal);
                distance > -margin_m && distance < r + margin_m
            }
            WallShape::Cylinder { axis_point, radius_m, z_min_m, z_max_m } => {
                if x.z < z_min_m - margin_m || x.z > z_max_m + margin_m {
                    return false;
                }
                let rho = ((x.x - axis_point.x).powi(2) + (x.y - axis_point.y).powi(2)).sqrt();
                rho < radius_m + margin_m && radius_m - rho < r + margin_m
            }
        }
    }

    fn translate(&mut self, d: &Vec3) {
        match self {
            WallShape::Plane { point, .. } => *point += d,
            WallShape::Cylinder { axis_point, z_min_m, z_max_m, .. } => {
                *axis_point += d;
                *z_min_m += d.z;
                *z_max_m += d.z;
            }
        }
    }
}

/// One wall.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Wall {
    /// Name used in output files.
    pub name: String,
    /// Geometry (current position).
    pub shape: WallShape,
    /// Index into the world's materials.
    pub material: u32,
    /// Prescribed velocity, m/s.
    pub velocity: Vec3,
    /// Simulated time at which the wall is removed, s.
    pub remove_at_s: Option<f64>,
    /// False once removed.
    pub active: bool,
    /// Force the particles exerted on the wall in the last step, N.
    pub force: Vec3,
    /// How far it moved since the last broad-phase rebuild, m.
    pub(crate) moved_since_rebuild_m: f64,
    /// Stress control of a plane wall: its normal velocity is set every step
    /// to hold a target stress (the prescribed velocity is then ignored).
    #[serde(default)]
    pub servo: Option<Servo>,
}

impl Wall {
    /// A wall at rest, never removed.
    pub fn new(name: &str, shape: WallShape, material: u32) -> Self {
        Wall {
            name: name.to_string(),
            shape,
            material,
            velocity: Vec3::zeros(),
            remove_at_s: None,
            active: true,
            force: Vec3::zeros(),
            moved_since_rebuild_m: 0.0,
            servo: None,
        }
    }

    /// Moves the wall by its velocity over `dt_s`.
    pub(crate) fn advance(&mut self, dt_s: f64) {
        if self.velocity != Vec3::zeros() {
            let d = self.velocity * dt_s;
            self.shape.translate(&d);
            self.moved_since_rebuild_m += d.norm();
        }
    }
}

/// The six inward-facing bounded planes of the axis-aligned box [min, max],
/// named `<name>.xmin`, `.xmax`, `.ymin`, `.ymax`, `.zmin`, `.zmax`.
pub fn box_faces(name: &str, min: &Vec3, max: &Vec3, material: u32) -> Vec<Wall> {
    let center = (min + max) * 0.5;
    let half = (max - min) * 0.5;
    let mut walls = Vec::with_capacity(6);
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let axis_u = Vec3::ith(u, 1.0);
        let axis_v = Vec3::ith(v, 1.0);
        for (side, sign) in [("min", 1.0), ("max", -1.0)] {
            let mut point = center;
            point[axis] = if sign > 0.0 { min[axis] } else { max[axis] };
            let shape = WallShape::Plane {
                point,
                normal: Vec3::ith(axis, sign),
                bounds: Some(Rectangle { axis_u, axis_v, half_size_m: [half[u], half[v]] }),
            };
            let label = ["x", "y", "z"][axis];
            walls.push(Wall::new(&format!("{name}.{label}{side}"), shape, material));
        }
    }
    walls
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_faces_point_inwards() {
        let walls = box_faces("b", &Vec3::zeros(), &Vec3::new(1.0, 2.0, 3.0), 0);
        assert_eq!(walls.len(), 6);
        let inside = Vec3::new(0.5, 1.0, 1.5);
        for w in &walls {
            if let WallShape::Plane { point, normal, .. } = w.shape {
                assert!((inside - point).dot(&normal) > 0.0, "{}", w.name);
            }
        }
        // A sphere near the x = 0 face touches it, not the far one.
        let near = Vec3::new(0.05, 1.0, 1.5);
        assert!(walls[0].shape.contact(&near, 0.1).unwrap().overlap_m > 0.0);
        assert!(walls[1].shape.contact(&near, 0.1).unwrap().overlap_m < 0.0);
    }

    #[test]
    fn bounded_plane_ignores_spheres_beyond_its_edge() {
        let w = box_faces("b", &Vec3::zeros(), &Vec3::new(1.0, 1.0, 1.0), 0);
        let floor = &w[4];
        assert!(floor.shape.contact(&Vec3::new(0.5, 0.5, 0.05), 0.1).is_some());
        assert!(floor.shape.contact(&Vec3::new(1.5, 0.5, 0.05), 0.1).is_none());
    }
}
