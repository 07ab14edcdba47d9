//! Heap metrics of case 2 from a CSV of spheres (columns `x`, `y`, `z`, `r`
//! in m, in any order; other columns are ignored), e.g. a YADE run's final
//! positions or `dem heap`'s `final_state.csv`. Uses the same measurement as
//! `dem heap` ([`dem_analysis::heap_profile`], floor at z = 0, bins of one
//! diameter) and prints it as JSON:
//!
//! `cargo run --release -p dem-analysis --example heap_metrics -- FILE.csv [DIAMETER_M] [OUT_PROFILE.json]`
//!
//! DIAMETER_M defaults to 0.002. With OUT_PROFILE.json the whole profile
//! (bins, fits) is written there too.
//!
//! `... --example heap_metrics -- --plot OUT.png LABEL=FILE.csv ...` draws the
//! profiles of several such files (d = 2 mm) in one figure.

use dem_analysis::plot::{plot_heap_profiles, PlotOptions};
use dem_analysis::{heap_profile, HeapProfile, HeapProfileOptions};

/// The x, y, z, r columns of a CSV file.
fn read_spheres(path: &str) -> Result<(Vec<[f64; 3]>, Vec<f64>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or(format!("{path}: empty"))?.split(',').map(str::trim).collect();
    let column = |name: &str| header.iter().position(|h| *h == name).ok_or(format!("{path}: no column {name}"));
    let cols = [column("x")?, column("y")?, column("z")?, column("r")?];
    let (mut positions, mut radii) = (Vec::new(), Vec::new());
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let value = |k: usize| {
            cells.get(k).and_then(|c| c.trim().parse::<f64>().ok()).ok_or(format!("{path} line {}: bad number", n + 2))
        };
        positions.push([value(cols[0])?, value(cols[1])?, value(cols[2])?]);
        radii.push(value(cols[3])?);
    }
    Ok((positions, radii))
}

/// The case-2 profile of the spheres in `path` (floor at z = 0, bins of one diameter).
fn profile_of(path: &str, d: f64) -> Result<(usize, HeapProfile), String> {
    let (positions, radii) = read_spheres(path)?;
    let mut opts = HeapProfileOptions::new(d);
    opts.floor_z = Some(0.0);
    let p = heap_profile(&positions, &radii, &opts).map_err(|e| format!("{path}: {e}"))?;
    Ok((positions.len(), p))
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--plot") {
        let out = args.get(1).ok_or("usage: --plot OUT.png LABEL=FILE.csv ...")?;
        let mut curves = Vec::new();
        for spec in &args[2..] {
            let (label, file) = spec.split_once('=').ok_or(format!("{spec}: expected LABEL=FILE.csv"))?;
            curves.push((label.to_string(), profile_of(file, 0.002)?.1));
        }
        let refs: Vec<(&str, &HeapProfile)> = curves.iter().map(|(l, p)| (l.as_str(), p)).collect();
        return plot_heap_profiles(out, &refs, &PlotOptions::default()).map_err(|e| e.to_string());
    }
    let path = args.first().ok_or("usage: FILE.csv [DIAMETER_M] [OUT_PROFILE.json]")?;
    let d: f64 = match args.get(1) {
        Some(s) => s.parse().map_err(|_| format!("bad diameter {s}"))?,
        None => 0.002,
    };
    let (spheres, p) = profile_of(path, d)?;
    let summary = serde_json::json!({
        "spheres": spheres,
        "height_m": p.height,
        "base_radius_m": p.base_radius,
        "base_reached": p.base_reached,
        "slope_angle_deg": p.cone.as_ref().map(|c| c.angle_deg),
        "cone_points": p.cone.as_ref().map(|c| c.points.len()),
        "cone_r2": p.cone.as_ref().map(|c| c.line.r_squared),
        "exponent": p.power_law.as_ref().map(|f| f.exponent),
        "fit_radius_m": p.power_law.as_ref().map(|f| f.radius),
        "fit_height_m": p.power_law.as_ref().map(|f| f.height),
        "r2": p.power_law.as_ref().map(|f| f.r_squared),
        "fit_error": p.fit_error,
        "axis_xy": p.axis_xy,
        "peak_r_m": p.peak_r,
    });
    println!("{}", serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?);
    if let Some(out) = args.get(2) {
        let text = serde_json::to_string_pretty(&p).map_err(|e| e.to_string())?;
        std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))?;
    }
    Ok(())
}
