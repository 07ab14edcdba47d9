//! The particle CSV file: a header line naming the columns, then one sphere
//! per line. Required columns `id,x,y,z,r`; optional `vx,vy,vz` (m/s),
//! `wx,wy,wz` (rad/s), `material` (name), `fixed` (true/false/1/0) and
//! `clump` (an integer: rows with the same value ≥ 0 are the members of one
//! rigid clump, as `dem pack` writes them; −1 or empty: a single sphere), in
//! any order. Fields are comma separated and trimmed; empty lines and lines
//! starting with `#` are skipped. Any other column is a user column (e.g.
//! `calcite`): its numbers are kept with the spheres for the contact law
//! (an empty cell: not given), and the run lists the kept columns among its
//! warnings, so that a misspelt column name does not pass unseen.

use super::error::SceneError;
use super::schema::{ClumpMember, ClumpSpec, Material, ParticleSpec};
use std::collections::{BTreeMap, HashMap};

const COLUMNS: [&str; 14] =
    ["id", "x", "y", "z", "r", "vx", "vy", "vz", "wx", "wy", "wz", "material", "fixed", "clump"];
const REQUIRED: [&str; 5] = ["id", "x", "y", "z", "r"];

fn expected_columns() -> String {
    COLUMNS.join(", ")
}

/// What a particles CSV holds.
#[derive(Debug)]
pub(crate) struct ParticlesCsv {
    /// The single spheres, each with its user values.
    pub particles: Vec<ParticleSpec>,
    /// The clumps, each member with its row's user values.
    pub clumps: Vec<ClumpSpec>,
    /// Names of the user columns, in the order of each particle's values.
    pub user_columns: Vec<String>,
}

/// Parse the CSV `text` of file `file` (the name used in messages and in
/// each particle's `source`, e.g. `cloud.csv line 7`) into single particles
/// and clumps (by the `clump` column, in increasing clump number), whose
/// material names are resolved against `materials`. A clump takes the
/// material and velocity of its first row.
pub(crate) fn parse_particles_csv(text: &str, file: &str, materials: &[Material]) -> Result<ParticlesCsv, SceneError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines =
        text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));

    let Some((header_line, header)) = lines.next() else {
        return Err(SceneError::csv(
            file,
            None,
            None,
            None,
            format!("no header line (expected columns {})", expected_columns()),
        ));
    };
    // Column index in the file of each known column name.
    let mut index: HashMap<&'static str, usize> = HashMap::new();
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_ascii_lowercase()).collect();
    let mut user_columns: Vec<(String, usize)> = Vec::new();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            let reason = format!("empty column name in the header (column {})", i + 1);
            return Err(SceneError::csv(file, Some(header_line), None, None, reason));
        }
        let Some(known) = COLUMNS.iter().find(|c| **c == name.as_str()) else {
            if user_columns.iter().any(|(n, _)| n == name) {
                let reason = format!("column `{name}` appears twice in the header");
                return Err(SceneError::csv(file, Some(header_line), None, None, reason));
            }
            user_columns.push((name.clone(), i));
            continue;
        };
        if index.insert(known, i).is_some() {
            return Err(SceneError::csv(
                file,
                Some(header_line),
                None,
                None,
                format!("column `{name}` appears twice in the header"),
            ));
        }
    }
    for req in REQUIRED {
        if !index.contains_key(req) {
            return Err(SceneError::csv(
                file,
                Some(header_line),
                None,
                None,
                format!("missing required column `{req}` in the header (required: id, x, y, z, r)"),
            ));
        }
    }

    let known_materials = || materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ");
    let mut first_line_of_id: HashMap<u64, usize> = HashMap::new();
    let mut out = Vec::new();
    let mut clumps: BTreeMap<i64, ClumpSpec> = BTreeMap::new();
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(SceneError::csv(
                file,
                Some(line),
                None,
                None,
                format!("{} fields, but the header has {} columns", cells.len(), names.len()),
            ));
        }
        let cell = |col: &str| index.get(col).map(|&i| cells[i]);
        let number = |col: &str| -> Result<f64, SceneError> {
            let Some(text) = cell(col) else {
                return Ok(0.0);
            };
            let v: f64 =
                text.parse().map_err(|_| SceneError::csv(file, Some(line), Some(col), Some(text), "not a number"))?;
            if !v.is_finite() {
                return Err(SceneError::csv(file, Some(line), Some(col), Some(text), "must be a finite number"));
            }
            Ok(v)
        };

        let id_text = cell("id").unwrap_or_default();
        let id: u64 = id_text
            .parse()
            .map_err(|_| SceneError::csv(file, Some(line), Some("id"), Some(id_text), "not a non-negative integer"))?;
        if let Some(first) = first_line_of_id.insert(id, line) {
            return Err(SceneError::csv(
                file,
                Some(line),
                Some("id"),
                Some(id_text),
                format!("duplicate id (first used on line {first})"),
            ));
        }
        let position = [number("x")?, number("y")?, number("z")?];
        let radius = number("r")?;
        if radius <= 0.0 {
            return Err(SceneError::csv(file, Some(line), Some("r"), cell("r"), "must be positive"));
        }
        let velocity = [number("vx")?, number("vy")?, number("vz")?];
        let angular_velocity = [number("wx")?, number("wy")?, number("wz")?];
        let fixed = match cell("fixed") {
            None | Some("") => false,
            Some(t) => match t.to_ascii_lowercase().as_str() {
                "true" | "1" | "yes" => true,
                "false" | "0" | "no" => false,
                _ => {
                    return Err(SceneError::csv(
                        file,
                        Some(line),
                        Some("fixed"),
                        Some(t),
                        "not a boolean (true/false/1/0)",
                    ))
                }
            },
        };
        if fixed && angular_velocity != [0.0; 3] {
            return Err(SceneError::csv(
                file,
                Some(line),
                Some("wx"),
                cell("wx"),
                "a fixed particle does not rotate: its angular velocity must be 0",
            ));
        }
        let material_index = match cell("material") {
            Some(name) if !name.is_empty() => materials.iter().position(|m| m.name == name).ok_or_else(|| {
                SceneError::csv(
                    file,
                    Some(line),
                    Some("material"),
                    Some(&format!("{name:?}")),
                    format!("no material of that name (known: {})", known_materials()),
                )
            })?,
            _ if materials.len() == 1 => 0,
            _ => {
                return Err(SceneError::csv(
                    file,
                    Some(line),
                    None,
                    None,
                    format!(
                        "no material given, and there is more than one material (known: {}): add a `material` column",
                        known_materials()
                    ),
                ))
            }
        };
        let mut user_values = Vec::with_capacity(user_columns.len());
        for (name, i) in &user_columns {
            let text = cells[*i];
            let v = if text.is_empty() {
                f64::NAN
            } else {
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => v,
                    _ => {
                        let reason = "not a finite number (a user column: leave the cell empty for no value)";
                        return Err(SceneError::csv(file, Some(line), Some(name), Some(text), reason));
                    }
                }
            };
            user_values.push(v);
        }
        let clump_text = cell("clump").unwrap_or_default();
        let clump: i64 = if clump_text.is_empty() {
            -1
        } else {
            clump_text
                .parse()
                .map_err(|_| SceneError::csv(file, Some(line), Some("clump"), Some(clump_text), "not an integer"))?
        };
        if clump < -1 {
            return Err(SceneError::csv(
                file,
                Some(line),
                Some("clump"),
                Some(clump_text),
                "must be a clump number ≥ 0, or −1 (or empty) for a single sphere",
            ));
        }
        if clump >= 0 {
            let entry = clumps.entry(clump).or_insert_with(|| ClumpSpec {
                source: format!("{file} clump {clump} (line {line})"),
                material_index,
                members: Vec::new(),
                velocity,
                angular_velocity,
            });
            entry.members.push(ClumpMember { position, radius, user_values });
            continue;
        }
        out.push(ParticleSpec {
            source: format!("{file} line {line}"),
            id: Some(id),
            position,
            radius,
            material_index,
            velocity,
            angular_velocity,
            fixed,
            user_values,
        });
    }
    let user_columns = user_columns.into_iter().map(|(name, _)| name).collect();
    Ok(ParticlesCsv { particles: out, clumps: clumps.into_values().collect(), user_columns })
}
