//! Checks on a resolved [`Scene`], usable on scenes built in code.

use super::error::SceneError;
use super::schema::*;
use std::collections::HashMap;

/// A run planned for more steps than this is refused unless `stop.max_steps`
/// asks for it (at 0.2 µs per particle-step, a thousand particles take two
/// days for 1e9 steps).
pub(crate) const MAX_PLANNED_STEPS: f64 = 1e9;

/// `[x, y, z]` as written in messages.
pub(crate) fn fmt3(v: &[f64; 3]) -> String {
    format!("{v:?}")
}

/// Error builder for one file.
pub(super) struct Check<'a> {
    pub(super) file: &'a str,
}

impl Check<'_> {
    pub(super) fn err(&self, field: impl Into<String>, value: Option<String>, reason: impl Into<String>) -> SceneError {
        SceneError::invalid(self.file, field, value, reason)
    }

    /// The (file, field) of `field` of the item defined at `source`: a TOML
    /// path (`particles[3]`) gives `particles[3].field` in the scene file, a
    /// CSV row (`cloud.csv line 7`) gives `field` in that row.
    pub(super) fn at(&self, source: &str, field: &str) -> (String, String) {
        if source.ends_with(']') || source.is_empty() {
            let sep = if source.is_empty() { "" } else { "." };
            (self.file.to_string(), format!("{source}{sep}{field}"))
        } else {
            (source.to_string(), field.to_string())
        }
    }

    pub(super) fn err_at(
        &self,
        source: &str,
        field: &str,
        value: Option<String>,
        reason: impl Into<String>,
    ) -> SceneError {
        let (file, field) = self.at(source, field);
        SceneError::invalid(&file, field, value, reason)
    }

    fn finite(&self, field: &str, v: f64) -> Result<(), SceneError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, Some(format!("{v:?}")), "must be a finite number"))
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<(), SceneError> {
        self.finite(field, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.err(field, Some(format!("{v:?}")), "must be positive"))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<(), SceneError> {
        self.finite(field, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(field, Some(format!("{v:?}")), "must be zero or positive"))
        }
    }

    fn finite3(&self, field: &str, v: &[f64; 3]) -> Result<(), SceneError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.err(field, Some(fmt3(v)), "must be finite numbers"))
        }
    }

    pub(super) fn min_max(&self, prefix: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), SceneError> {
        self.finite3(&format!("{prefix}min"), min)?;
        self.finite3(&format!("{prefix}max"), max)?;
        if (0..3).all(|k| min[k] < max[k]) {
            Ok(())
        } else {
            Err(self.err(
                format!("{prefix}max"),
                Some(fmt3(max)),
                format!("must be greater than {prefix}min = {} in every component", fmt3(min)),
            ))
        }
    }

    fn unit(&self, field: &str, v: &[f64; 3]) -> Result<(), SceneError> {
        self.finite3(field, v)?;
        let n = norm(*v);
        if n == 0.0 {
            return Err(self.err(field, Some(fmt3(v)), "must be a nonzero vector"));
        }
        if (n - 1.0).abs() > 1e-9 {
            return Err(self.err(field, Some(fmt3(v)), format!("must be a unit vector (its length is {n:?})")));
        }
        Ok(())
    }

    fn material_index(&self, source: &str, index: usize, n: usize) -> Result<(), SceneError> {
        if index < n {
            Ok(())
        } else {
            Err(self.err_at(
                source,
                "material",
                Some(format!("index {index}")),
                format!("material index out of range ({n} materials)"),
            ))
        }
    }
}

/// Checks of the materials alone (also used by the loader before it looks names up).
pub(crate) fn check_materials(file: &str, materials: &[Material]) -> Result<(), SceneError> {
    let c = Check { file };
    if materials.is_empty() {
        return Err(c.err("materials", None, "at least one [[materials]] entry is required"));
    }
    let mut first: HashMap<&str, usize> = HashMap::new();
    for (i, m) in materials.iter().enumerate() {
        let at = |k: &str| format!("materials[{i}].{k}");
        if m.name.trim().is_empty() {
            return Err(c.err(at("name"), Some(format!("{:?}", m.name)), "must not be empty"));
        }
        if let Some(j) = first.insert(&m.name, i) {
            return Err(c.err(
                at("name"),
                Some(format!("{:?}", m.name)),
                format!("duplicate material name (also materials[{j}].name)"),
            ));
        }
        if let Err(e) = m.validate() {
            return Err(c.err(at(e.field), Some(e.value), e.expected));
        }
    }
    Ok(())
}

impl Scene {
    /// Check every value of the scene; the error names the file, the field
    /// path and the value. Also refuses overlapping particles (other than
    /// members of one clump) when there is no `[cementation]`.
    pub fn validate(&self) -> Result<(), SceneError> {
        let c = Check { file: &self.file };
        let n_mat = self.materials.len();
        check_materials(&self.file, &self.materials)?;

        // Spheres.
        if self.particles.is_empty() && self.clumps.is_empty() {
            return Err(c.err(
                "particles",
                None,
                "the scene has no particles: give [[particles]], [[clumps]] or particles_csv",
            ));
        }
        for p in &self.particles {
            let s = p.source.as_str();
            let check3 = |field: &str, v: &[f64; 3]| {
                if v.iter().all(|x| x.is_finite()) {
                    Ok(())
                } else {
                    Err(c.err_at(s, field, Some(fmt3(v)), "must be finite numbers"))
                }
            };
            check3("position", &p.position)?;
            if !p.radius.is_finite() {
                return Err(c.err_at(s, "radius", Some(format!("{:?}", p.radius)), "must be a finite number"));
            }
            if p.radius <= 0.0 {
                return Err(c.err_at(s, "radius", Some(format!("{:?}", p.radius)), "must be positive"));
            }
            c.material_index(s, p.material_index, n_mat)?;
            check3("velocity", &p.velocity)?;
            check3("angular_velocity", &p.angular_velocity)?;
            if p.fixed && p.angular_velocity != [0.0; 3] {
                return Err(c.err_at(
                    s,
                    "angular_velocity",
                    Some(fmt3(&p.angular_velocity)),
                    "a fixed particle does not rotate: leave it out or set it to [0, 0, 0]",
                ));
            }
        }
        for cl in &self.clumps {
            let s = cl.source.as_str();
            if cl.members.is_empty() {
                return Err(c.err_at(s, "members", Some("[]".into()), "a clump needs at least one member"));
            }
            for (k, m) in cl.members.iter().enumerate() {
                let at = |f: &str| c.at(s, &format!("members[{k}].{f}")).1;
                if !m.radius.is_finite() {
                    return Err(c.err(at("radius"), Some(format!("{:?}", m.radius)), "must be a finite number"));
                }
                if m.radius <= 0.0 {
                    return Err(c.err(at("radius"), Some(format!("{:?}", m.radius)), "must be positive"));
                }
                c.finite3(&at("position"), &m.position)?;
            }
            c.material_index(s, cl.material_index, n_mat)?;
            c.finite3(&c.at(s, "velocity").1, &cl.velocity)?;
            c.finite3(&c.at(s, "angular_velocity").1, &cl.angular_velocity)?;
        }

        // Walls.
        let mut names: HashMap<String, &str> = HashMap::new();
        for w in &self.walls {
            let s = w.source.as_str();
            let at = |f: &str| c.at(s, f).1;
            if w.name.trim().is_empty() {
                return Err(c.err(at("name"), Some(format!("{:?}", w.name)), "must not be empty"));
            }
            for name in w.names() {
                if let Some(other) = names.insert(name.clone(), s) {
                    return Err(c.err(
                        at("name"),
                        Some(format!("{:?}", w.name)),
                        format!("duplicate wall name {name:?} (also {other})"),
                    ));
                }
            }
            c.material_index(s, w.material_index, n_mat)?;
            c.finite3(&at("velocity"), &w.velocity)?;
            if let Some(t) = w.remove_at {
                c.non_negative(&at("remove_at"), t)?;
            }
            if let Some(servo) = &w.servo {
                self.check_servo(&c, w, servo)?;
            }
            match &w.geometry {
                WallGeometry::Plane { point, normal, bounds } => {
                    c.finite3(&at("point"), point)?;
                    c.unit(&at("normal"), normal)?;
                    if let Some(b) = bounds {
                        for (k, h) in b.half_size.iter().enumerate() {
                            if !(h.is_finite() && *h > 0.0) {
                                return Err(c.err(
                                    at("bounds.half_size"),
                                    Some(format!("{:?}", b.half_size)),
                                    format!("component {k} must be a positive number"),
                                ));
                            }
                        }
                        c.unit(&at("bounds.axis_u"), &b.axis_u)?;
                        if dot(b.axis_u, *normal).abs() > 1e-9 {
                            return Err(c.err(
                                at("bounds.axis_u"),
                                Some(fmt3(&b.axis_u)),
                                "must be perpendicular to the normal",
                            ));
                        }
                        let v = cross(*normal, b.axis_u);
                        if (0..3).any(|k| (v[k] - b.axis_v[k]).abs() > 1e-9) {
                            return Err(c.err(
                                at("bounds.axis_v"),
                                Some(fmt3(&b.axis_v)),
                                format!("must be normal × axis_u = {}", fmt3(&v)),
                            ));
                        }
                    }
                }
                WallGeometry::Box { min, max } => c.min_max(&c.at(s, "").1, min, max)?,
                WallGeometry::Cylinder { center, radius, z_min, z_max } => {
                    if !center.iter().all(|x| x.is_finite()) {
                        return Err(c.err(at("center"), Some(format!("{center:?}")), "must be finite numbers"));
                    }
                    c.positive(&at("radius"), *radius)?;
                    c.finite(&at("z_min"), *z_min)?;
                    c.finite(&at("z_max"), *z_max)?;
                    if z_min >= z_max {
                        return Err(c.err(
                            at("z_max"),
                            Some(format!("{z_max:?}")),
                            format!("must be greater than z_min = {z_min:?}"),
                        ));
                    }
                }
            }
        }

        // Simulation.
        let sim = &self.simulation;
        c.finite3("simulation.gravity", &sim.gravity)?;
        c.finite("simulation.damping", sim.damping)?;
        if !(0.0..1.0).contains(&sim.damping) {
            return Err(c.err("simulation.damping", Some(format!("{:?}", sim.damping)), "must be in [0, 1)"));
        }
        if let Some(dt) = sim.dt {
            c.positive("simulation.dt", dt)?;
        }
        c.finite("simulation.dt_safety", sim.dt_safety)?;
        if !(sim.dt_safety > 0.0 && sim.dt_safety <= 1.0) {
            return Err(c.err("simulation.dt_safety", Some(format!("{:?}", sim.dt_safety)), "must be in (0, 1]"));
        }
        if let Some(d) = sim.duration {
            c.positive("simulation.duration", d)?;
        }
        if sim.threads == Some(0) {
            return Err(c.err("simulation.threads", Some("0".into()), "must be at least 1"));
        }
        c.non_negative("simulation.skin", sim.skin)?;
        if let Some(d) = &sim.domain {
            c.min_max("simulation.domain.", &d.min, &d.max)?;
        }

        // Stop.
        let st = &self.stop;
        if sim.duration.is_none() && st.max_time.is_none() && st.max_steps.is_none() {
            return Err(c.err(
                "simulation.duration",
                None,
                "missing: give simulation.duration, stop.max_time or stop.max_steps so the run has an end",
            ));
        }
        if let Some(t) = st.max_time {
            c.positive("stop.max_time", t)?;
        }
        if st.max_steps == Some(0) {
            return Err(c.err("stop.max_steps", Some("0".into()), "must be at least 1"));
        }
        if let Some(v) = st.unbalanced_force {
            c.positive("stop.unbalanced_force", v)?;
        }
        if let Some(v) = st.mean_contact_force {
            c.non_negative("stop.mean_contact_force", v)?;
        }
        if let Some(v) = st.kinetic_energy {
            c.non_negative("stop.kinetic_energy", v)?;
        }
        if st.check_every == 0 {
            return Err(c.err("stop.check_every", Some("0".into()), "must be at least 1"));
        }

        self.check_time_step(&c)?;

        // Cementation.
        if let Some(cem) = &self.cementation {
            c.non_negative("cementation.time", cem.time)?;
            c.finite("cementation.detection_factor", cem.detection_factor)?;
            if cem.detection_factor < 1.0 {
                return Err(c.err(
                    "cementation.detection_factor",
                    Some(format!("{:?}", cem.detection_factor)),
                    "must be at least 1.0",
                ));
            }
            if let Some(degree) = cem.degree {
                if !(0.0..=1.0).contains(&degree) {
                    let reason = "must be a calcite content in [0, 1]";
                    return Err(c.err("cementation.degree", Some(format!("{degree:?}")), reason));
                }
                if self.user_columns.iter().any(|n| n == crate::law_choice::CALCITE_COLUMN) {
                    let reason = "the particles file has a `calcite` column already: give one or the other";
                    return Err(c.err("cementation.degree", Some(format!("{degree:?}")), reason));
                }
            }
            c.non_negative("cementation.degree_spread", cem.degree_spread)?;
        }

        // Output.
        if let Some(v) = self.output.vtk_every {
            c.positive("output.vtk_every", v)?;
        }
        c.positive("output.series_every", self.output.series_every)?;
        if let Some(sample) = &self.output.sample {
            self.check_sample(&c, sample)?;
        }

        self.check_placement()?;
        if self.cementation.is_none() && !self.simulation.accept_initial_overlaps {
            self.check_overlaps()?;
        }
        Ok(())
    }

    /// A servo on a plane wall with one area: a constant one, or two pairs
    /// of other plane walls of this scene.
    fn check_servo(&self, c: &Check, w: &WallSpec, servo: &ServoSpec) -> Result<(), SceneError> {
        let at = |f: &str| c.at(&w.source, &format!("servo.{f}")).1;
        if !matches!(w.geometry, WallGeometry::Plane { .. }) {
            return Err(c.err(c.at(&w.source, "servo").1, None, "only a plane wall can be stress-controlled"));
        }
        c.positive(&at("target_stress_pa"), servo.target_stress_pa)?;
        if !(servo.gain.is_finite() && servo.gain > 0.0 && servo.gain <= 1.0) {
            return Err(c.err(at("gain"), Some(format!("{:?}", servo.gain)), "must be in (0, 1]"));
        }
        if let Some(v) = servo.max_speed_m_s {
            c.positive(&at("max_speed_m_s"), v)?;
        }
        match (servo.area_m2, &servo.area_between) {
            (Some(a), None) => c.positive(&at("area_m2"), a),
            (None, Some(pairs)) => {
                for name in pairs.iter().flatten() {
                    let plane = self.walls.iter().flat_map(|s| s.expand_box()).find(|f| &f.name == name);
                    match plane {
                        Some(f) if matches!(f.geometry, WallGeometry::Plane { .. }) && f.name != w.name => {}
                        _ => {
                            let reason = "must name another plane wall of this scene (a box face is `<box>.xmin` …)";
                            return Err(c.err(at("area_between"), Some(format!("{name:?}")), reason));
                        }
                    }
                }
                Ok(())
            }
            _ => Err(c.err(at("area_m2"), None, "give exactly one of area_m2 and area_between")),
        }
    }

    /// Refuses an explicit `dt` above the P-wave estimate (the stiffest
    /// material on the smallest sphere: larger steps blow up), and a run
    /// that would need more than [`MAX_PLANNED_STEPS`] steps without saying
    /// so with `stop.max_steps` (a tiny radius makes a tiny step).
    fn check_time_step(&self, c: &Check) -> Result<(), SceneError> {
        let Some(estimate) = self.p_wave_time_step() else { return Ok(()) };
        if let Some(dt) = self.simulation.dt {
            if dt > estimate {
                return Err(c.err(
                    "simulation.dt",
                    Some(format!("{dt:?}")),
                    format!(
                        "is above the critical estimate R·sqrt(ρ/E) = {estimate:.4e} s of the smallest, stiffest \
                         sphere; the run would blow up. Use at most {estimate:.4e} s, or leave dt out to get \
                         dt_safety × the estimate"
                    ),
                ));
            }
        }
        let (Some(dt), Some(end)) = (self.time_step(), self.end_time()) else { return Ok(()) };
        let steps = end / dt;
        if self.stop.max_steps.is_none() && steps > MAX_PLANNED_STEPS {
            return Err(c.err(
                "simulation.duration",
                Some(format!("{end:?}")),
                format!(
                    "needs {steps:.3e} steps of dt = {dt:.3e} s (more than {MAX_PLANNED_STEPS:.0e}); check the \
                     smallest radius and the stiffest material, or give stop.max_steps to run that long on purpose"
                ),
            ));
        }
        Ok(())
    }

    /// Refuse overlapping spheres (centre distance < (r1 + r2)(1 − 1e-9)),
    /// members of one clump excepted: the error names the first pair and
    /// gives the number of pairs and the largest overlap relative to the
    /// smaller radius. Cell grid of size 2·r_max: O(N) for reasonable size
    /// distributions.
    fn check_overlaps(&self) -> Result<(), SceneError> {
        struct Sphere {
            x: [f64; 3],
            r: f64,
            group: usize,
        }
        let np = self.particles.len();
        let mut spheres: Vec<Sphere> =
            self.particles.iter().enumerate().map(|(i, p)| Sphere { x: p.position, r: p.radius, group: i }).collect();
        let mut member_of: Vec<(usize, usize)> = Vec::new();
        for (ci, cl) in self.clumps.iter().enumerate() {
            for (k, m) in cl.members.iter().enumerate() {
                spheres.push(Sphere { x: m.position, r: m.radius, group: np + ci });
                member_of.push((ci, k));
            }
        }
        let label = |i: usize| -> String {
            if i < np {
                self.particles[i].source.clone()
            } else {
                let (ci, k) = member_of[i - np];
                format!("{}.members[{k}]", self.clumps[ci].source)
            }
        };
        if spheres.len() < 2 {
            return Ok(());
        }
        let r_max = spheres.iter().map(|s| s.r).fold(0.0, f64::max);
        let lo = [0, 1, 2].map(|k| spheres.iter().map(|s| s.x[k]).fold(f64::INFINITY, f64::min));
        let h = 2.0 * r_max;
        let cell = |x: &[f64; 3]| -> [i64; 3] { [0, 1, 2].map(|k| ((x[k] - lo[k]) / h).floor() as i64) };
        let mut order: Vec<([i64; 3], u32)> = spheres.iter().enumerate().map(|(i, s)| (cell(&s.x), i as u32)).collect();
        order.sort_unstable();
        let range_of = |key: [i64; 3]| -> &[([i64; 3], u32)] {
            let a = order.partition_point(|(k, _)| *k < key);
            let b = a + order[a..].partition_point(|(k, _)| *k <= key);
            &order[a..b]
        };

        let tol = 1.0 - 1e-9;
        // The first overlapping pair (lowest first index, then lowest second),
        // the number of pairs and the largest overlap / smaller radius.
        let mut first: Option<(usize, usize, f64)> = None;
        let (mut count, mut max_rel) = (0usize, 0.0f64);
        for (i, si) in spheres.iter().enumerate() {
            let ci = cell(&si.x);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &(_, j) in range_of([ci[0] + dx, ci[1] + dy, ci[2] + dz]) {
                            let j = j as usize;
                            if j <= i || spheres[j].group == si.group {
                                continue;
                            }
                            let sj = &spheres[j];
                            let d2: f64 = (0..3).map(|k| (sj.x[k] - si.x[k]).powi(2)).sum();
                            let sum = (si.r + sj.r) * tol;
                            if d2 < sum * sum {
                                let distance = d2.sqrt();
                                count += 1;
                                max_rel = max_rel.max((si.r + sj.r - distance) / si.r.min(sj.r));
                                if first.is_none_or(|(a, b, _)| a == i && j < b) {
                                    first = Some((i, j, distance));
                                }
                            }
                        }
                    }
                }
            }
        }
        if let Some((i, j, distance)) = first {
            let radii_sum = spheres[i].r + spheres[j].r;
            return Err(SceneError::Overlap {
                file: self.file.clone(),
                first: label(i),
                second: label(j),
                distance,
                radii_sum,
                overlap: radii_sum - distance,
                count,
                max_rel,
            });
        }
        Ok(())
    }
}
