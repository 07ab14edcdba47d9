//! The settled bed as a CSV file `x_m,y_m,z_m,radius_m` (one row per sphere),
//! so the same bed can be loaded again or given to the peer codes.

use crate::error::CliError;
use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::output::csv::write_csv;
use dem_core::World;
use std::path::Path;

/// Column names of a bed file.
pub const HEADER: [&str; 4] = ["x_m", "y_m", "z_m", "radius_m"];

/// Writes the spheres of `world` to `path` (atomically).
pub fn write(path: &Path, world: &World<CohesiveFrictional>) -> Result<(), CliError> {
    let s = world.spheres();
    let rows = (0..s.len()).filter(|&i| s.alive()[i]).map(|i| {
        let x = s.position()[i];
        [x.x, x.y, x.z, s.radius()[i]]
    });
    Ok(write_csv(path, &HEADER, rows)?)
}

/// Reads the centres of a bed of `expected` spheres of the bench radius that
/// fit the box [0, size] (m); every problem names the file, line and field.
pub fn read(path: &Path, expected: usize, size_m: [f64; 3]) -> Result<Vec<Vec3>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Message(format!("{}: cannot read the bed file: {e}", path.display())))?;
    parse(&text, expected, size_m).map_err(|m| CliError::Message(format!("{}: {m}", path.display())))
}

fn parse(text: &str, expected: usize, size_m: [f64; 3]) -> Result<Vec<Vec3>, String> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines.next().map(|(_, l)| l.split(',').map(str::trim).collect()).unwrap_or_default();
    if header != HEADER {
        return Err(format!("line 1: header must be `{}`, found `{}`", HEADER.join(","), header.join(",")));
    }
    let mut positions = Vec::with_capacity(expected);
    for (index, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != HEADER.len() {
            return Err(format!("line {}: {} fields, expected {}", index + 1, fields.len(), HEADER.len()));
        }
        let mut values = [0.0; 4];
        for (k, (field, name)) in fields.iter().zip(HEADER).enumerate() {
            values[k] = field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("line {}: {name} = `{field}` is not a finite number", index + 1))?;
        }
        if (values[3] - super::bed::RADIUS_M).abs() > 1e-12 {
            return Err(format!(
                "line {}: radius_m = {} but the bench bed has radius {}",
                index + 1,
                values[3],
                super::bed::RADIUS_M
            ));
        }
        let x = Vec3::new(values[0], values[1], values[2]);
        if (0..3).any(|k| x[k] < 0.0 || x[k] > size_m[k]) {
            return Err(format!("line {}: centre {x:?} is outside the box {size_m:?} m", index + 1));
        }
        positions.push(x);
    }
    if positions.len() != expected {
        return Err(format!(
            "{} spheres, expected {expected} (--particles, over --replicate squared for --copy-bed)",
            positions.len()
        ));
    }
    Ok(positions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_it_accepts_and_names_what_it_rejects() {
        let ok = "x_m,y_m,z_m,radius_m\n0.01,0.01,0.001,0.001\n0.02,0.01,0.001,0.001\n";
        assert_eq!(parse(ok, 2, [0.05, 0.05, 0.1]).unwrap()[1], Vec3::new(0.02, 0.01, 0.001));
        assert!(parse(ok, 3, [0.05, 0.05, 0.1]).unwrap_err().contains("2 spheres, expected 3"));
        let bad = "x_m,y_m,z_m,radius_m\n0.01,abc,0.001,0.001\n";
        assert_eq!(parse(bad, 1, [0.05, 0.05, 0.1]).unwrap_err(), "line 2: y_m = `abc` is not a finite number");
        assert!(parse("x,y,z,r\n", 0, [0.05, 0.05, 0.1]).unwrap_err().starts_with("line 1: header"));
        let outside = "x_m,y_m,z_m,radius_m\n0.09,0.01,0.001,0.001\n";
        assert!(parse(outside, 1, [0.05, 0.05, 0.1]).unwrap_err().contains("outside the box"));
    }
}
