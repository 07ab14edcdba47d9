//! Where the particles start, against the walls and each other: the inputs
//! that are valid number by number but give a run that is silently wrong.
//!
//! Refused: a centre behind an infinite plane (a wall is one-sided: the
//! particle falls through it), outside a box, or outside a cylinder within
//! its height; two particles of different bodies with the same centre (the
//! pair has no normal, so it never makes a contact, not even a bond).
//! Warned about, with a count, since it can be meant: centres behind a
//! bounded plane, within its rectangle.

use super::error::SceneError;
use super::schema::{Scene, WallGeometry, WallSpec};
use super::validate::{fmt3, Check};
use std::collections::HashMap;

/// One sphere of the scene as placed: where it was defined, its centre and
/// radius, and the body it belongs to (members of one clump share one).
struct Placed<'a> {
    source: &'a str,
    member: Option<usize>,
    center: [f64; 3],
    body: usize,
}

impl Placed<'_> {
    fn label(&self) -> String {
        match self.member {
            Some(k) => format!("{}.members[{k}]", self.source),
            None => self.source.to_string(),
        }
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// How a centre sits against one wall.
enum Side {
    /// Where the wall can hold it.
    Fine,
    /// Where the wall cannot: the reason, for the error.
    Refused(String),
    /// Behind a bounded plane, within its rectangle.
    BehindBoundedPlane,
}

fn side(wall: &WallSpec, x: [f64; 3]) -> Side {
    match &wall.geometry {
        WallGeometry::Plane { point, normal, bounds } => {
            let d = sub(x, *point);
            if dot(d, *normal) >= 0.0 {
                return Side::Fine;
            }
            match bounds {
                None => Side::Refused(format!(
                    "lies behind wall `{}`, a one-sided plane through {} facing {}: the particle would fall through it",
                    wall.name,
                    fmt3(point),
                    fmt3(normal)
                )),
                Some(b) if dot(d, b.axis_u).abs() <= b.half_size[0] && dot(d, b.axis_v).abs() <= b.half_size[1] => {
                    Side::BehindBoundedPlane
                }
                Some(_) => Side::Fine,
            }
        }
        WallGeometry::Box { min, max } => {
            if (0..3).all(|k| x[k] >= min[k] && x[k] <= max[k]) {
                Side::Fine
            } else {
                Side::Refused(format!(
                    "lies outside wall `{}`, the box from {} to {} that holds the particles inside it",
                    wall.name,
                    fmt3(min),
                    fmt3(max)
                ))
            }
        }
        WallGeometry::Cylinder { center, radius, z_min, z_max } => {
            let rho = ((x[0] - center[0]).powi(2) + (x[1] - center[1]).powi(2)).sqrt();
            if rho <= *radius || x[2] < *z_min || x[2] > *z_max {
                Side::Fine
            } else {
                Side::Refused(format!(
                    "lies outside wall `{}`, the cylinder of radius {radius:?} m about ({:?}, {:?}) that holds the \
                     particles inside it (its centre is {rho:?} m from the axis)",
                    wall.name, center[0], center[1]
                ))
            }
        }
    }
}

impl Scene {
    fn placed(&self) -> Vec<Placed<'_>> {
        let mut placed: Vec<Placed> = self
            .particles
            .iter()
            .enumerate()
            .map(|(i, p)| Placed { source: &p.source, member: None, center: p.position, body: i })
            .collect();
        for (c, clump) in self.clumps.iter().enumerate() {
            for (k, m) in clump.members.iter().enumerate() {
                let body = self.particles.len() + c;
                placed.push(Placed { source: &clump.source, member: Some(k), center: m.position, body });
            }
        }
        placed
    }

    /// Refuses the placements of the module documentation.
    pub(super) fn check_placement(&self) -> Result<(), SceneError> {
        let c = Check { file: &self.file };
        let placed = self.placed();
        for p in &placed {
            for wall in &self.walls {
                if let Side::Refused(reason) = side(wall, p.center) {
                    let (file, field) = c.at(p.source, "position");
                    let field = match p.member {
                        Some(k) => c.at(p.source, &format!("members[{k}].position")).1,
                        None => field,
                    };
                    return Err(SceneError::invalid(&file, field, Some(fmt3(&p.center)), reason));
                }
            }
        }
        // +0.0 makes −0.0 and 0.0 one key.
        let key = |x: [f64; 3]| x.map(|v| (v + 0.0).to_bits());
        let mut first: HashMap<[u64; 3], &Placed> = HashMap::new();
        for p in &placed {
            if let Some(q) = first.get(&key(p.center)) {
                if q.body != p.body {
                    let (file, field) = c.at(p.source, "position");
                    return Err(SceneError::invalid(
                        &file,
                        field,
                        Some(fmt3(&p.center)),
                        format!(
                            "{} has the same centre: two spheres with one centre have no contact normal, so they \
                             never touch (not even to bond); move one of them",
                            q.label()
                        ),
                    ));
                }
            } else {
                first.insert(key(p.center), p);
            }
        }
        Ok(())
    }

    /// What is allowed but probably not meant, one line each with a count
    /// (empty for most scenes).
    pub fn warnings(&self) -> Vec<String> {
        let placed = self.placed();
        let mut warnings = Vec::new();
        for wall in &self.walls {
            let behind = placed.iter().filter(|p| matches!(side(wall, p.center), Side::BehindBoundedPlane)).count();
            if behind > 0 {
                warnings.push(format!(
                    "{}: {behind} particle(s) start behind wall `{}` ({}), a one-sided bounded plane: it does not \
                     hold them",
                    self.file, wall.name, wall.source
                ));
            }
        }
        if !self.user_columns.is_empty() {
            let names = self.user_columns.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ");
            warnings.push(format!(
                "{}: the particles file's columns {names} are not particle fields: kept as user columns for the \
                 contact law (check the spelling if one was meant as a field)",
                self.file
            ));
        }
        warnings
    }
}
