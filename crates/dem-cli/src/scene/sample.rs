//! `output.sample`, the sample of the stress and fabric columns of
//! `series.csv`: read from the file, then checked against the scene's walls.

use super::error::SceneError;
use super::raw::RawSample;
use super::schema::{SampleSpec, Scene, WallGeometry, WallSpec};
use super::validate::{fmt3, Check};

/// `output.sample` as written: `min` and `max`, or `walls` (six names).
pub(super) fn resolve_sample(file: &str, s: RawSample) -> Result<SampleSpec, SceneError> {
    const TAKES: &str = "give min and max (a fixed box) or walls (six wall names)";
    let err = |field: &str, value: Option<String>, reason: String| SceneError::invalid(file, field, value, reason);
    match (s.min, s.max, s.walls) {
        (Some(min), Some(max), None) => Ok(SampleSpec::Box { min, max }),
        (None, None, Some(names)) => {
            let count = names.len();
            let walls: [String; 6] = names.try_into().map_err(|names: Vec<String>| {
                err(
                    "output.sample.walls",
                    Some(format!("{names:?}")),
                    format!("must name six walls (x-min, x-max, y-min, y-max, z-min, z-max), not {count}"),
                )
            })?;
            Ok(SampleSpec::BetweenWalls { walls })
        }
        (Some(v), _, Some(_)) => Err(err("output.sample.min", Some(fmt3(&v)), format!("not used with walls: {TAKES}"))),
        (None, Some(v), Some(_)) => {
            Err(err("output.sample.max", Some(fmt3(&v)), format!("not used with walls: {TAKES}")))
        }
        (None, _, None) => Err(err("output.sample.min", None, format!("missing: {TAKES}"))),
        (Some(_), None, None) => Err(err("output.sample.max", None, format!("missing: {TAKES}"))),
    }
}

impl Scene {
    /// `output.sample`: a box with `min < max`, or six walls of this scene
    /// that are planes with the normal of their place (x-min: +x, x-max:
    /// −x, …) and enclose a box.
    pub(super) fn check_sample(&self, c: &Check, sample: &SampleSpec) -> Result<(), SceneError> {
        let names = match sample {
            SampleSpec::Box { min, max } => return c.min_max("output.sample.", min, max),
            SampleSpec::BetweenWalls { walls } => walls,
        };
        let faces: Vec<WallSpec> = self.walls.iter().flat_map(|w| w.expand_box()).collect();
        let mut at = [[0.0; 2]; 3];
        for (slot, name) in names.iter().enumerate() {
            let (axis, side) = (slot / 2, slot % 2);
            let field = format!("output.sample.walls[{slot}]");
            let Some(face) = faces.iter().find(|f| &f.name == name) else {
                let known = faces.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ");
                let reason = format!("no wall of that name (known: {known})");
                return Err(c.err(field, Some(format!("{name:?}")), reason));
            };
            let mut inward = [0.0; 3];
            inward[axis] = if side == 0 { 1.0 } else { -1.0 };
            let place = format!("{}-{}", ["x", "y", "z"][axis], ["min", "max"][side]);
            let is = match face.geometry {
                WallGeometry::Plane { point, normal, .. } if (0..3).all(|k| (normal[k] - inward[k]).abs() <= 1e-9) => {
                    at[axis][side] = point[axis];
                    continue;
                }
                WallGeometry::Plane { normal, .. } => format!("a plane with normal {}", fmt3(&normal)),
                WallGeometry::Cylinder { .. } => "a cylinder".to_string(),
                WallGeometry::Box { .. } => "a box".to_string(),
            };
            let reason = format!(
                "the {place} wall of the sample must be a plane with normal {} (along the axis, into the sample); \
                 this wall ({}) is {is}",
                fmt3(&inward),
                face.source
            );
            return Err(c.err(field, Some(format!("{name:?}")), reason));
        }
        for (axis, [lo, hi]) in at.iter().enumerate() {
            if lo >= hi {
                let label = ["x", "y", "z"][axis];
                let reason = format!(
                    "the {label}-min wall {:?} at {label} = {lo:?} m must be below the {label}-max wall {:?} at \
                     {label} = {hi:?} m",
                    names[2 * axis],
                    names[2 * axis + 1]
                );
                return Err(c.err("output.sample.walls", Some(format!("{names:?}")), reason));
            }
        }
        Ok(())
    }
}
