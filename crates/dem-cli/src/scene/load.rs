//! Reading a scene file: TOML → raw structs → resolved [`Scene`] → validation,
//! with errors pointing at line, column and key path.

use super::error::SceneError;
use super::particles_csv::parse_particles_csv;
use super::raw::*;
use super::sample::resolve_sample;
use super::schema::*;
use super::validate::{check_materials, fmt3};
use crate::law_choice::CheckLaw;
use crate::toml_place::{line_column, locate_in_table, path_string, span_of_path, Hit};
use std::ops::Range;
use std::path::Path;
use toml::de::DeTable;

/// Read, resolve and validate the scene file at `path`. `particles_csv` is
/// resolved relative to the scene file's directory.
/// Messages name the file as given here. `[law]` must name one of `laws`
/// (the registry, [`crate::laws::Laws`]),
/// and its table must hold that law's parameters.
pub fn load_scene(path: &Path, laws: &impl CheckLaw) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_scene_str(&text, &path.display().to_string(), base_dir, laws)
}

/// Like [`load_scene`] for a scene held in memory: `file` is the name used in
/// messages, `base_dir` the directory `particles_csv` is relative to.
pub fn parse_scene_str(text: &str, file: &str, base_dir: &Path, laws: &impl CheckLaw) -> Result<Scene, SceneError> {
    let doc = DeTable::parse(text).map_err(|e| toml_error(file, text, None, &e))?;
    let raw: RawScene = toml::from_str(text).map_err(|e| toml_error(file, text, Some(doc.get_ref()), &e))?;
    resolve(raw, file, base_dir)
        .and_then(|scene| scene.validate().map(|()| scene))
        .and_then(|scene| {
            match laws.check(&scene.law, &scene.materials, scene.cementation.as_ref().and_then(|c| c.degree)) {
                Ok(()) => Ok(scene),
                Err(e) => Err(SceneError::invalid(file, e.path, e.value, e.reason)),
            }
        })
        .map_err(|e| attach_line(e, file, text, doc.get_ref()))
}

// ---------------------------------------------------------------------------
// TOML errors: span → line, column and key path.

fn source_snippet(text: &str, span: Range<usize>) -> Option<String> {
    let s = text.get(span)?;
    let one_line: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if one_line.chars().count() > 60 {
        Some(one_line.chars().take(57).collect::<String>() + "...")
    } else {
        Some(one_line)
    }
}

fn toml_error(file: &str, text: &str, doc: Option<&DeTable<'_>>, e: &toml::de::Error) -> SceneError {
    let message = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return SceneError::Toml { file: file.to_string(), line: None, column: None, path: None, value: None, message };
    };
    let (line, column) = line_column(text, span.start);
    let mut segs = Vec::new();
    let (hit, value_span) = match doc {
        Some(doc) => locate_in_table(doc, span.start, &mut segs),
        None => (Hit::Container, None),
    };
    let (path, value, message) = if let Some(rest) = message.strip_prefix("unknown field `") {
        // "unknown field `x`, expected one of `a`, `b`" → name the table.
        let (name, expected) = rest.split_once('`').unwrap_or((rest, ""));
        let expected = expected.trim_start_matches(',').trim();
        if hit == Hit::Key {
            segs.pop();
        }
        let place = if segs.is_empty() { "at the top level".to_string() } else { format!("in {}", path_string(&segs)) };
        let tail = if expected.is_empty() { String::new() } else { format!(" ({expected})") };
        let renamed = crate::renamed_keys::hint(name);
        (None, None, format!("unknown field `{name}` {place}{tail}{renamed}"))
    } else {
        let path = (!segs.is_empty()).then(|| path_string(&segs));
        let value = match (hit, value_span) {
            (Hit::Value, Some(s)) => source_snippet(text, s),
            _ => None,
        };
        (path, value, message)
    };
    SceneError::Toml { file: file.to_string(), line: Some(line), column: Some(column), path, value, message }
}

fn attach_line(e: SceneError, scene_file: &str, text: &str, doc: &DeTable<'_>) -> SceneError {
    match e {
        SceneError::Invalid { file, line: None, field, value, reason } if file == scene_file => {
            let best = span_of_path(doc, &field);
            let line = best.map(|s| line_column(text, s.start).0);
            SceneError::Invalid { file, line, field, value, reason }
        }
        other => other,
    }
}

// ---------------------------------------------------------------------------
// Raw → resolved.

struct Resolver<'a> {
    file: &'a str,
    materials: &'a [Material],
}

impl Resolver<'_> {
    fn err(&self, field: impl Into<String>, value: Option<String>, reason: impl Into<String>) -> SceneError {
        SceneError::invalid(self.file, field, value, reason)
    }

    fn known(&self) -> String {
        self.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")
    }

    /// The index of the material named at `field` (`None`: the only material).
    fn material(&self, field: String, name: Option<&String>) -> Result<usize, SceneError> {
        match name {
            Some(n) => self.materials.iter().position(|m| &m.name == n).ok_or_else(|| {
                self.err(field, Some(format!("{n:?}")), format!("no material of that name (known: {})", self.known()))
            }),
            None if self.materials.len() == 1 => Ok(0),
            None => Err(self.err(
                field,
                None,
                format!("missing: required when there is more than one material (known: {})", self.known()),
            )),
        }
    }
}

fn resolve(raw: RawScene, file: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    if raw.materials.is_empty() {
        return Err(SceneError::invalid(file, "materials", None, "at least one [[materials]] entry is required"));
    }
    let materials = raw.materials;
    check_materials(file, &materials)?;
    let r = Resolver { file, materials: &materials };

    // Particles: listed, then CSV (whose clumps come after the listed clumps).
    let mut particles = Vec::with_capacity(raw.particles.len());
    let mut csv_clumps = Vec::new();
    for (i, p) in raw.particles.into_iter().enumerate() {
        particles.push(ParticleSpec {
            source: format!("particles[{i}]"),
            id: None,
            position: p.position,
            radius: p.radius,
            material_index: r.material(format!("particles[{i}].material"), p.material.as_ref())?,
            velocity: p.velocity.unwrap_or([0.0; 3]),
            angular_velocity: p.angular_velocity.unwrap_or([0.0; 3]),
            fixed: p.fixed.unwrap_or(false),
            user_values: Vec::new(),
        });
    }
    let mut user_columns = Vec::new();
    let particles_csv = raw.particles_csv.as_ref().map(|p| base_dir.join(p));
    if let Some(csv_path) = &particles_csv {
        let csv_name = csv_path.display().to_string();
        let text =
            std::fs::read_to_string(csv_path).map_err(|source| SceneError::Io { path: csv_path.clone(), source })?;
        let csv = parse_particles_csv(&text, &csv_name, &materials)?;
        particles.extend(csv.particles);
        csv_clumps = csv.clumps;
        user_columns = csv.user_columns;
    }

    // Clumps.
    let mut clumps = Vec::with_capacity(raw.clumps.len());
    for (i, c) in raw.clumps.into_iter().enumerate() {
        let at = |k: &str| format!("clumps[{i}].{k}");
        let material_index = r.material(at("material"), c.material.as_ref())?;
        let mut members: Vec<ClumpMember> = c
            .members
            .iter()
            .map(|m| ClumpMember { position: m.position, radius: m.radius, user_values: Vec::new() })
            .collect();
        if c.position_is_centroid.unwrap_or(false) {
            let Some(target) = c.position else {
                return Err(r.err(at("position"), None, "missing: required when position_is_centroid = true"));
            };
            if !target.iter().all(|x| x.is_finite()) {
                return Err(r.err(at("position"), Some(fmt3(&target)), "must be finite numbers"));
            }
            // Non-finite or non-positive members are left for validation to report.
            let usable = members
                .iter()
                .all(|m| m.radius.is_finite() && m.radius > 0.0 && m.position.iter().all(|x| x.is_finite()));
            if usable && !members.is_empty() {
                // Volume-weighted centroid of the member spheres (overlaps ignored).
                let w: f64 = members.iter().map(|m| m.radius.powi(3)).sum();
                let centroid =
                    [0, 1, 2].map(|k| members.iter().map(|m| m.radius.powi(3) * m.position[k]).sum::<f64>() / w);
                for m in &mut members {
                    m.position = [0, 1, 2].map(|k| target[k] + m.position[k] - centroid[k]);
                }
            }
        } else if let Some(p) = c.position {
            return Err(r.err(
                at("position"),
                Some(fmt3(&p)),
                "only used with position_is_centroid = true (otherwise member positions are world coordinates)",
            ));
        }
        clumps.push(ClumpSpec {
            source: format!("clumps[{i}]"),
            material_index,
            members,
            velocity: c.velocity.unwrap_or([0.0; 3]),
            angular_velocity: c.angular_velocity.unwrap_or([0.0; 3]),
        });
    }
    clumps.extend(csv_clumps);

    // Walls.
    let mut walls = Vec::with_capacity(raw.walls.len());
    for (i, w) in raw.walls.into_iter().enumerate() {
        walls.push(resolve_wall(&r, i, w)?);
    }

    // Simulation.
    let s = raw.simulation.unwrap_or_default();
    let simulation = Simulation {
        gravity: s.gravity.unwrap_or([0.0, 0.0, -9.81]),
        damping: s.damping.unwrap_or(0.0),
        dt: s.dt,
        dt_safety: s.dt_safety.unwrap_or(0.5),
        duration: s.duration,
        threads: s.threads,
        seed: s.seed.unwrap_or(1),
        skin: 0.0, // set below
        domain: s.domain.map(|d| Domain { min: d.min, max: d.max }),
        relative_velocity: s.relative_velocity.unwrap_or_default(),
        accept_initial_overlaps: s.accept_initial_overlaps.unwrap_or(false),
    };
    let st = raw.stop.unwrap_or_default();
    let stop = Stop {
        max_time: st.max_time,
        max_steps: st.max_steps,
        unbalanced_force: st.unbalanced_force,
        mean_contact_force: st.mean_contact_force,
        kinetic_energy: st.kinetic_energy,
        check_every: st.check_every.unwrap_or(100),
    };
    let cementation = raw.cementation;
    let law = raw.law.unwrap_or_default();
    let o = raw.output.unwrap_or_default();
    let output = Output {
        vtk_every: o.vtk_every,
        series_every: 0.0, // set below
        final_state: o.final_state.unwrap_or(true),
        contacts_in_vtk: o.contacts_in_vtk.unwrap_or(true),
        sample: o.sample.map(|s| resolve_sample(file, s)).transpose()?,
    };

    let mut scene = Scene {
        file: file.to_string(),
        particles_csv,
        simulation,
        stop,
        cementation,
        law,
        output,
        materials,
        particles,
        user_columns,
        clumps,
        walls,
    };
    scene.simulation.skin = s.skin.unwrap_or_else(|| scene.default_skin());
    scene.output.series_every = match o.series_every {
        Some(v) => v,
        None => scene.default_series_every().unwrap_or(0.0),
    };
    Ok(scene)
}

fn resolve_wall(r: &Resolver<'_>, i: usize, w: RawWall) -> Result<WallSpec, SceneError> {
    let at = |k: &str| format!("walls[{i}].{k}");
    let kind_name = match w.kind {
        RawWallKind::Plane => "plane",
        RawWallKind::Box => "box",
        RawWallKind::Cylinder => "cylinder",
    };
    let takes = match w.kind {
        RawWallKind::Plane => "point, normal and bounds",
        RawWallKind::Box => "min and max",
        RawWallKind::Cylinder => "center, radius, z_min and z_max",
    };
    let given: [(&str, Option<String>); 9] = [
        ("point", w.point.map(|v| fmt3(&v))),
        ("normal", w.normal.map(|v| fmt3(&v))),
        ("bounds", w.bounds.as_ref().map(|_| "{ ... }".to_string())),
        ("min", w.min.map(|v| fmt3(&v))),
        ("max", w.max.map(|v| fmt3(&v))),
        ("center", w.center.map(|v| format!("{v:?}"))),
        ("radius", w.radius.map(|v| format!("{v:?}"))),
        ("z_min", w.z_min.map(|v| format!("{v:?}"))),
        ("z_max", w.z_max.map(|v| format!("{v:?}"))),
    ];
    let own: &[&str] = match w.kind {
        RawWallKind::Plane => &["point", "normal", "bounds"],
        RawWallKind::Box => &["min", "max"],
        RawWallKind::Cylinder => &["center", "radius", "z_min", "z_max"],
    };
    for (key, value) in &given {
        if value.is_some() && !own.contains(key) {
            return Err(r.err(
                at(key),
                value.clone(),
                format!("not used by kind = \"{kind_name}\" (a {kind_name} wall takes {takes})"),
            ));
        }
    }
    let missing = |key: &str| r.err(at(key), None, format!("missing: required for kind = \"{kind_name}\""));
    let geometry = match w.kind {
        RawWallKind::Plane => {
            let point = w.point.ok_or_else(|| missing("point"))?;
            let normal = w.normal.ok_or_else(|| missing("normal"))?;
            if !normal.iter().all(|x| x.is_finite()) {
                return Err(r.err(at("normal"), Some(fmt3(&normal)), "must be finite numbers"));
            }
            if norm(normal) == 0.0 || !norm(normal).is_finite() {
                return Err(r.err(at("normal"), Some(fmt3(&normal)), "must be a nonzero vector"));
            }
            let normal = normalized(normal);
            let bounds = match w.bounds {
                None => None,
                Some(b) => {
                    if let Some(u) = b.axis_u {
                        if !u.iter().all(|x| x.is_finite()) {
                            return Err(r.err(at("bounds.axis_u"), Some(fmt3(&u)), "must be finite numbers"));
                        }
                    }
                    Some(PlaneBounds::new(normal, b.half_size, b.axis_u).ok_or_else(|| {
                        r.err(
                            at("bounds.axis_u"),
                            b.axis_u.map(|u| fmt3(&u)),
                            "must be a nonzero vector not parallel to the normal",
                        )
                    })?)
                }
            };
            WallGeometry::Plane { point, normal, bounds }
        }
        RawWallKind::Box => {
            WallGeometry::Box { min: w.min.ok_or_else(|| missing("min"))?, max: w.max.ok_or_else(|| missing("max"))? }
        }
        RawWallKind::Cylinder => WallGeometry::Cylinder {
            center: w.center.ok_or_else(|| missing("center"))?,
            radius: w.radius.ok_or_else(|| missing("radius"))?,
            z_min: w.z_min.ok_or_else(|| missing("z_min"))?,
            z_max: w.z_max.ok_or_else(|| missing("z_max"))?,
        },
    };
    Ok(WallSpec {
        name: w.name.unwrap_or_else(|| format!("wall{i}")),
        source: format!("walls[{i}]"),
        material_index: r.material(at("material"), w.material.as_ref())?,
        velocity: w.velocity.unwrap_or([0.0; 3]),
        remove_at: w.remove_at,
        servo: w.servo,
        geometry,
    })
}
