//! The cases' measurements: world data handed to `dem-analysis`, results
//! written as CSV and PNG next to the run's other outputs.

use crate::error::CliError;
use crate::run_folder;
use dem_analysis::profile::{pile_profile, PileProfile, PileProfileOptions};
use dem_contact::ContactLaw;
use dem_core::World;
use serde::{Deserialize, Serialize};
use std::path::Path;

fn analysis_error(what: &str, e: impl std::fmt::Display) -> CliError {
    CliError::Message(format!("{what}: {e}"))
}

/// Positions (as arrays) and radii of the spheres alive.
fn alive_spheres<L: ContactLaw>(world: &World<L>) -> (Vec<[f64; 3]>, Vec<f64>) {
    let s = world.spheres();
    (0..s.len())
        .filter(|&i| s.alive()[i])
        .map(|i| ([s.position()[i].x, s.position()[i].y, s.position()[i].z], s.radius()[i]))
        .unzip()
}

/// The repose measurement: both flank angles of the pile.
#[derive(Debug, Clone, Serialize)]
pub struct PileFit {
    /// Left flank angle, degrees (NaN if the flank could not be fitted).
    pub left_deg: f64,
    /// Right flank angle, degrees.
    pub right_deg: f64,
    /// Mean of the two, degrees.
    pub mean_deg: f64,
    /// Pile height above the floor, m.
    pub height_m: f64,
    /// Slopes and R² of the two fitted lines.
    pub left_slope: f64,
    /// See `left_slope`.
    pub right_slope: f64,
    /// R² of the left line.
    pub left_r2: f64,
    /// R² of the right line.
    pub right_r2: f64,
    /// Surface points of the left fit.
    pub left_points: usize,
    /// Surface points of the right fit.
    pub right_points: usize,
}

/// Measures the pile (cases.md case 1), writes `profile.csv` and `pile.png`.
pub fn pile<L: ContactLaw>(
    world: &World<L>,
    bin_width_m: f64,
    low: f64,
    high: f64,
    out: &Path,
) -> Result<PileFit, CliError> {
    let (positions, radii) = alive_spheres(world);
    let mut opts = PileProfileOptions::new(bin_width_m);
    opts.floor_z = Some(0.0);
    opts.lower_fraction = low;
    opts.upper_fraction = high;
    let profile = pile_profile(&positions, &radii, &opts).map_err(|e| analysis_error("repose: surface profile", e))?;
    run_folder::will_write(out, &["profile.csv", "pile.png"])?;
    write_profile_csv(&out.join("profile.csv"), &profile)?;
    dem_analysis::plot::plot_pile(
        out.join("pile.png"),
        &positions,
        &radii,
        &profile,
        &dem_analysis::plot::PlotOptions::default(),
    )
    .map_err(|e| analysis_error("repose: pile.png", e))?;
    let (left, right) = (profile.left.as_ref(), profile.right.as_ref());
    let fit = PileFit {
        left_deg: left.map_or(f64::NAN, |f| f.angle_deg),
        right_deg: right.map_or(f64::NAN, |f| f.angle_deg),
        mean_deg: profile.mean_angle_deg.unwrap_or(f64::NAN),
        height_m: profile.height,
        left_slope: left.map_or(f64::NAN, |f| f.line.slope),
        right_slope: right.map_or(f64::NAN, |f| f.line.slope),
        left_r2: left.map_or(f64::NAN, |f| f.line.r_squared),
        right_r2: right.map_or(f64::NAN, |f| f.line.r_squared),
        left_points: left.map_or(0, |f| f.line.n_points),
        right_points: right.map_or(0, |f| f.line.n_points),
    };
    Ok(fit)
}

/// profile.csv: x_m, surface_z_m, then the two fitted lines evaluated at x (empty outside their flank).
fn write_profile_csv(path: &Path, p: &PileProfile) -> Result<(), CliError> {
    let line_at = |f: Option<&dem_analysis::profile::FlankFit>, x: f64, left: bool| match f {
        Some(f) if (x <= p.peak_x) == left => f.line.slope * x + f.line.intercept,
        _ => f64::NAN,
    };
    let rows = p
        .surface
        .iter()
        .map(|s| [s.x, s.z, line_at(p.left.as_ref(), s.x, true), line_at(p.right.as_ref(), s.x, false)]);
    dem_core::output::write_csv(path, &["x_m", "surface_z_m", "left_fit_z_m", "right_fit_z_m"], rows)?;
    Ok(())
}

/// The heap measurement (cases.md case 2).
#[derive(Debug, Clone, Serialize)]
pub struct HeapFit {
    /// Heap height H above the floor, m.
    pub height_m: f64,
    /// Base radius R_b, m.
    pub base_radius_m: f64,
    /// False if the profile never fell below one diameter.
    pub base_reached: bool,
    /// Cone slope angle, degrees (NaN if not fitted).
    pub slope_angle_deg: f64,
    /// R² of the cone line.
    pub cone_r2: f64,
    /// Surface points of the cone line.
    pub cone_points: usize,
    /// Exponent n of H(1 − (r/R)^n) (NaN if the fit failed).
    pub exponent: f64,
    /// R of that fit, m.
    pub fit_radius_m: f64,
    /// R² of that fit.
    pub r2: f64,
    /// Why the curve fit failed, if it did.
    pub fit_error: Option<String>,
    /// (x, y) of the axis, m.
    pub axis_xy: [f64; 2],
}

/// The saved profile of one heap run, for plots that overlay several runs.
#[derive(Serialize, serde::Deserialize)]
struct SavedHeapProfile {
    triad_fraction: f64,
    profile: dem_analysis::HeapProfile,
}

/// File name of the saved heap profile in a heap run's output directory.
const HEAP_PROFILE_JSON: &str = "heap_profile.json";

/// Measures the heap, writes `profile.csv`, `heap_profile.json`, `profile.png`
/// (this run) and `profiles.png` (every heap run found beside this one, e.g.
/// loose and triads together).
pub fn heap<L: ContactLaw>(
    world: &World<L>,
    bin_width_m: f64,
    diameter_m: f64,
    triad_fraction: f64,
    out: &Path,
) -> Result<HeapFit, CliError> {
    let (positions, radii) = alive_spheres(world);
    let mut opts = dem_analysis::HeapProfileOptions::new(diameter_m);
    opts.bin_width = bin_width_m;
    opts.floor_z = Some(0.0);
    let profile =
        dem_analysis::heap_profile(&positions, &radii, &opts).map_err(|e| analysis_error("heap: profile", e))?;
    let fit_at = |r: f64| profile.power_law.as_ref().map_or(f64::NAN, |f| f.eval(r));
    let rows = profile.bins.iter().map(|b| [b.r, b.h, b.count as f64, fit_at(b.r)]);
    run_folder::will_write(out, &["profile.csv", "profile.png", "profiles.png"])?;
    dem_core::output::write_csv(&out.join("profile.csv"), &["r_m", "h_m", "grains", "fit_h_m"], rows)?;
    let saved = SavedHeapProfile { triad_fraction, profile };
    run_folder::write_json(out, HEAP_PROFILE_JSON, &saved)?;
    let label = format!("triad fraction {triad_fraction:.2}");
    let plot_opts = dem_analysis::plot::PlotOptions::default();
    dem_analysis::plot::plot_heap_profiles(out.join("profile.png"), &[(&label, &saved.profile)], &plot_opts)
        .map_err(|e| analysis_error("heap: profile.png", e))?;
    plot_sibling_heaps(out, &saved, &plot_opts)?;
    let p = &saved.profile;
    Ok(HeapFit {
        height_m: p.height,
        base_radius_m: p.base_radius,
        base_reached: p.base_reached,
        slope_angle_deg: p.cone.as_ref().map_or(f64::NAN, |c| c.angle_deg),
        cone_r2: p.cone.as_ref().map_or(f64::NAN, |c| c.line.r_squared),
        cone_points: p.cone.as_ref().map_or(0, |c| c.line.n_points),
        exponent: p.power_law.as_ref().map_or(f64::NAN, |f| f.exponent),
        fit_radius_m: p.power_law.as_ref().map_or(f64::NAN, |f| f.radius),
        r2: p.power_law.as_ref().map_or(f64::NAN, |f| f.r_squared),
        fit_error: p.fit_error.clone(),
        axis_xy: p.axis_xy,
    })
}

/// `profiles.png`: this heap with every other heap run in sibling directories.
fn plot_sibling_heaps(
    out: &Path,
    this: &SavedHeapProfile,
    opts: &dem_analysis::plot::PlotOptions,
) -> Result<(), CliError> {
    let mut all = vec![(this.triad_fraction, this.profile.clone())];
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Ok(entries) = std::fs::read_dir(parent) {
        let mut dirs: Vec<_> =
            entries.flatten().map(|e| e.path()).filter(|p| p.is_dir() && p.as_path() != out).collect();
        dirs.sort();
        for dir in dirs {
            let Ok(text) = std::fs::read_to_string(dir.join(HEAP_PROFILE_JSON)) else { continue };
            if let Ok(other) = serde_json::from_str::<SavedHeapProfile>(&text) {
                if (other.triad_fraction - this.triad_fraction).abs() > 1e-9 {
                    all.push((other.triad_fraction, other.profile));
                }
            }
        }
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let labels: Vec<String> = all.iter().map(|(f, _)| format!("triad fraction {f:.2}")).collect();
    let curves: Vec<(&str, &dem_analysis::HeapProfile)> =
        labels.iter().map(String::as_str).zip(all.iter().map(|(_, p)| p)).collect();
    dem_analysis::plot::plot_heap_profiles(out.join("profiles.png"), &curves, opts)
        .map_err(|e| analysis_error("heap: profiles.png", e))
}

/// Everything the compression case hands to the analysis.
pub struct UcsInputs<'a> {
    /// The stress–strain samples.
    pub samples: &'a [super::ucs::Sample],
    /// The centres of the crack maps' grains at regular strains.
    pub snapshots: &'a [super::ucs::Snapshot],
    /// The grains and bonds the crack maps draw.
    pub network: &'a CrackNetwork,
    /// Radii of every grain, m.
    pub radii: &'a [f64],
    /// Every bond break (the analysis reads those between grains).
    pub breaks: &'a [dem_core::BreakEvent],
    /// Radius of the sample (its axis is the z axis), m.
    pub sample_radius_m: f64,
    /// Positions at the end, m.
    pub final_positions: &'a [dem_contact::Vec3],
}

/// What the crack maps (paper Fig. 10) draw of a sample: the grains near
/// its lateral surface at cementation and the bonds made then between two
/// of them. The loading keeps the centres of these grains alone, a few
/// per cent of a large sample's, at each of its snapshots.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct CrackNetwork {
    /// Width of the surface band, m: the largest grain diameter.
    pub band_m: f64,
    /// The grains, by index in the sample, ascending.
    pub grains: Vec<u32>,
    /// Their centres at cementation, m.
    pub initial_positions: Vec<dem_contact::Vec3>,
    /// Their radii, m.
    pub radii: Vec<f64>,
    /// The bonds between two of them, each as two indices into `grains`.
    pub pairs: Vec<[u32; 2]>,
}

impl CrackNetwork {
    /// The network of a sample of radius `sample_radius_m` (m; its axis
    /// the z axis) whose grains have centres `positions` (m) and `radii`
    /// (m) at cementation, and bonds `bonded_pairs` (sample indices).
    pub fn of(
        positions: &[dem_contact::Vec3],
        radii: &[f64],
        bonded_pairs: &[[u32; 2]],
        sample_radius_m: f64,
    ) -> Result<Self, CliError> {
        let cylinder = dem_analysis::Cylinder::vertical(0.0, 0.0, 0.0, sample_radius_m);
        let band_m = dem_analysis::surface_band(radii, None).map_err(|e| analysis_error("ucs: crack maps", e))?;
        let near = dem_analysis::near_surface(&arrays(positions), radii, &cylinder, band_m)
            .map_err(|e| analysis_error("ucs: crack maps", e))?;
        let grains: Vec<u32> = (0..radii.len()).filter(|&i| near[i]).map(|i| i as u32).collect();
        let index_of = |i: u32| grains.binary_search(&i).ok().map(|k| k as u32);
        let pairs = bonded_pairs.iter().filter_map(|p| Some([index_of(p[0])?, index_of(p[1])?])).collect();
        Ok(CrackNetwork {
            band_m,
            initial_positions: grains.iter().map(|&i| positions[i as usize]).collect(),
            radii: grains.iter().map(|&i| radii[i as usize]).collect(),
            grains,
            pairs,
        })
    }

    /// The centres of the network's grains among `positions`, the centres
    /// of every grain of the sample (m).
    pub fn centres_of(&self, positions: &[dem_contact::Vec3]) -> Vec<dem_contact::Vec3> {
        self.grains.iter().map(|&i| positions[i as usize]).collect()
    }
}

/// One crack map written.
#[derive(Debug, Clone, Serialize)]
pub struct CrackMapInfo {
    /// Which stage: before_peak, at_peak, after_peak.
    pub stage: &'static str,
    /// Axial strain of the snapshot.
    pub strain: f64,
    /// PNG file, relative to the output directory.
    pub file: String,
    /// Pairs drawn.
    pub pairs: usize,
    /// Pairs beyond the separation threshold.
    pub separated: usize,
    /// `separated / pairs`.
    pub separated_fraction: f64,
    /// The separation threshold (initial mean centre distance), m.
    pub threshold_m: f64,
    /// The colour scale (blue, red), m: the same for every map of the run.
    pub color_scale_m: [f64; 2],
}

impl CrackMapInfo {
    fn new(stage: dem_analysis::Stage, strain: f64, file: &str, map: &dem_analysis::CrackMap) -> Self {
        CrackMapInfo {
            stage: stage.name(),
            strain,
            file: file.to_string(),
            pairs: map.segments.len(),
            separated: map.n_separated,
            separated_fraction: map.separated_fraction(),
            threshold_m: map.threshold,
            color_scale_m: [map.color_min, map.color_max],
        }
    }
}

/// What the compression case measured.
#[derive(Debug, Clone, Serialize)]
pub struct UcsAnalysis {
    /// Peak stress, Pa.
    pub peak_stress_pa: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Initial tangent modulus, Pa (NaN if not found).
    pub initial_modulus_pa: f64,
    /// The stress–strain analysis in full.
    pub stress_strain: Option<dem_analysis::StressStrainSummary>,
    /// Failure mode label (axial_split, shear_band, horizontal_crack, diffuse, undetermined).
    pub failure_mode: String,
    /// The numbers behind the label.
    pub failure: Option<dem_analysis::FailureModeReport>,
    /// The crack maps (paper Fig. 10), before, at and after the peak.
    pub crack_maps: Vec<CrackMapInfo>,
    /// The maps of the row figure, from before the peak to the end.
    pub crack_map_row: Vec<CrackMapInfo>,
    /// The mean contact force around and after the peak (None without a peak).
    pub mean_contact_force: Option<dem_analysis::ForceTrend>,
}

fn arrays(v: &[dem_contact::Vec3]) -> Vec<[f64; 3]> {
    v.iter().map(|p| [p.x, p.y, p.z]).collect()
}

/// Analyses a compression test: the curve (stress_strain.png), crack maps at
/// three strains (crack_map_*.png) and a row of them (crack_maps_by_strain.png),
/// the mean contact force (mean_contact_force.png), the failure mode and the
/// failed sample (failed_sample.png).
pub fn ucs(inputs: &UcsInputs, out: &Path) -> Result<UcsAnalysis, CliError> {
    let strain: Vec<f64> = inputs.samples.iter().map(|s| s.strain).collect();
    let stress: Vec<f64> = inputs.samples.iter().map(|s| s.stress_pa).collect();
    let plot_opts = dem_analysis::plot::PlotOptions::default();
    let curve = if strain.len() >= 2 {
        Some(
            dem_analysis::analyse_stress_strain(&strain, &stress, &Default::default())
                .map_err(|e| analysis_error("ucs: stress-strain", e))?,
        )
    } else {
        None
    };
    let curves = [dem_analysis::plot::StressStrainCurve {
        label: "DEM",
        strain: &strain,
        stress: &stress,
        summary: curve.as_ref(),
    }];
    if strain.len() >= 2 {
        run_folder::will_write(out, &["stress_strain.png"])?;
        dem_analysis::plot::plot_stress_strain(out.join("stress_strain.png"), &curves, &plot_opts)
            .map_err(|e| analysis_error("ucs: stress_strain.png", e))?;
    }
    let (peak, strain_at_peak) = curve.as_ref().map_or((f64::NAN, f64::NAN), |c| (c.peak_stress, c.strain_at_peak));
    let modulus = curve.as_ref().and_then(|c| c.modulus.as_ref()).map_or(f64::NAN, |m| m.tangent_modulus);

    let (crack_maps, crack_map_row) = crack_maps(inputs, strain_at_peak, out)?;
    let force: Vec<f64> = inputs.samples.iter().map(|s| s.mean_contact_force_n).collect();
    let mean_contact_force = mean_force(&strain, &force, strain_at_peak, out)?;

    // Failure mode from the breaks between grains (a bond to a platen is not a crack in the sample).
    let grain_breaks = || inputs.breaks.iter().filter(|e| e.sphere_ids().is_some());
    let break_points: Vec<[f64; 3]> = grain_breaks().map(|e| [e.position.x, e.position.y, e.position.z]).collect();
    let break_normals: Vec<[f64; 3]> = grain_breaks().map(|e| [e.normal.x, e.normal.y, e.normal.z]).collect();
    let failure = dem_analysis::classify_failure(&break_points, Some(&break_normals), &Default::default())
        .map_err(|e| analysis_error("ucs: failure mode", e))?;
    let failure_mode = failure_label(failure.mode).to_string();

    // The failed sample, grains coloured by their number of broken bonds.
    let final_positions = arrays(inputs.final_positions);
    let broken: Vec<[usize; 2]> = broken_pairs(inputs);
    let counts = dem_analysis::plot::broken_bond_counts(final_positions.len(), &broken)
        .map_err(|e| analysis_error("ucs: broken bonds", e))?;
    let view = dem_analysis::plot::SampleView {
        value_scale: 1.0,
        value_label: "broken bonds per grain".into(),
        ..Default::default()
    };
    run_folder::will_write(out, &["failed_sample.png"])?;
    dem_analysis::plot::plot_failed_sample(
        out.join("failed_sample.png"),
        &final_positions,
        inputs.radii,
        &counts,
        &view,
        &plot_opts,
    )
    .map_err(|e| analysis_error("ucs: failed_sample.png", e))?;

    Ok(UcsAnalysis {
        peak_stress_pa: peak,
        strain_at_peak,
        initial_modulus_pa: modulus,
        stress_strain: curve,
        failure_mode,
        failure: Some(failure),
        crack_maps,
        crack_map_row,
        mean_contact_force,
    })
}

/// Maps in the row figure.
const ROW_MAPS: usize = 6;
/// The row figure.
const ROW_FILE: &str = "crack_maps_by_strain.png";

/// What the crack maps draw for grains of `radii` (m): the centre-to-centre
/// distance for one size, as the paper's Fig. 10; the surface gap for a
/// graded sample, where the centre distance is mostly the two grains' sizes
/// (every pair with a large grain would be red, "separated", from the
/// start). For one size the two give the same colours, shifted by 2r.
fn map_measure(radii: &[f64]) -> dem_analysis::DistanceMeasure {
    let (small, large) = radii.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    if large > 1.01 * small {
        dem_analysis::DistanceMeasure::Gap
    } else {
        dem_analysis::DistanceMeasure::CentreDistance
    }
}

/// The crack maps (paper Fig. 10) on the run's one colour scale: one file
/// each before, at and after the peak, and a row of [`ROW_MAPS`] from
/// before the peak to the end. None without a peak.
fn crack_maps(
    inputs: &UcsInputs,
    strain_at_peak: f64,
    out: &Path,
) -> Result<(Vec<CrackMapInfo>, Vec<CrackMapInfo>), CliError> {
    if !strain_at_peak.is_finite() {
        return Ok((Vec::new(), Vec::new()));
    }
    let network = inputs.network;
    let pairs: Vec<[usize; 2]> = network.pairs.iter().map(|p| [p[0] as usize, p[1] as usize]).collect();
    let initial = arrays(&network.initial_positions);
    let cylinder = dem_analysis::Cylinder::vertical(0.0, 0.0, 0.0, inputs.sample_radius_m);
    let options = dem_analysis::CrackMapOptions {
        measure: map_measure(inputs.radii),
        surface_band: Some(network.band_m),
        ..Default::default()
    };
    let map_at = |index: usize| {
        let positions = arrays(&inputs.snapshots[index].positions);
        dem_analysis::crack_map(&pairs, &initial, &positions, &network.radii, &cylinder, &options)
            .map_err(|e| analysis_error("ucs: crack map", e))
    };
    let strains: Vec<f64> = inputs.snapshots.iter().map(|s| s.strain).collect();
    let stages = |count| {
        dem_analysis::pick_stages(&strains, strain_at_peak, count).map_err(|e| analysis_error("ucs: crack maps", e))
    };
    let caption = |strain: f64, stage: dem_analysis::Stage| {
        format!("strain {:.2}% ({})", 100.0 * strain, stage.name().replace('_', " "))
    };
    let mut three = Vec::new();
    for (index, stage) in stages(3)? {
        let (map, strain) = (map_at(index)?, strains[index]);
        let file = format!("crack_map_{}.png", stage.name());
        let what = match options.measure {
            dem_analysis::DistanceMeasure::CentreDistance => "Inter-grain distance",
            dem_analysis::DistanceMeasure::Gap => "Inter-grain gap",
        };
        let title = format!("{what} on the unrolled surface, {}", caption(strain, stage));
        let opts = dem_analysis::plot::PlotOptions { title: Some(title), ..Default::default() };
        run_folder::will_write(out, &[&file])?;
        dem_analysis::plot::plot_crack_map(out.join(&file), &map, &opts)
            .map_err(|e| analysis_error("ucs: crack map png", e))?;
        three.push(CrackMapInfo::new(stage, strain, &file, &map));
    }
    let mut row = Vec::new();
    let mut maps = Vec::new();
    for (index, stage) in stages(ROW_MAPS)? {
        let map = map_at(index)?;
        row.push(CrackMapInfo::new(stage, strains[index], ROW_FILE, &map));
        let text = format!("{}, {:.1}% separated", caption(strains[index], stage), 100.0 * map.separated_fraction());
        maps.push((text, map));
    }
    if !maps.is_empty() {
        let panels: Vec<_> =
            maps.iter().map(|(caption, map)| dem_analysis::plot::CrackPanel { caption, map }).collect();
        let opts = dem_analysis::plot::PlotOptions { width: 470 * panels.len() as u32 + 170, ..Default::default() };
        run_folder::will_write(out, &[ROW_FILE])?;
        dem_analysis::plot::plot_crack_maps(out.join(ROW_FILE), &panels, &opts)
            .map_err(|e| analysis_error("ucs: crack map row png", e))?;
    }
    Ok((three, row))
}

/// The mean contact force against strain (mean_contact_force.png) and its
/// trend; None without a peak.
fn mean_force(
    strain: &[f64],
    force: &[f64],
    strain_at_peak: f64,
    out: &Path,
) -> Result<Option<dem_analysis::ForceTrend>, CliError> {
    if !strain_at_peak.is_finite() {
        return Ok(None);
    }
    let trend =
        dem_analysis::force_trend(strain, force, strain_at_peak).map_err(|e| analysis_error("ucs: mean force", e))?;
    run_folder::will_write(out, &["mean_contact_force.png"])?;
    let (path, opts) = (out.join("mean_contact_force.png"), Default::default());
    dem_analysis::plot::plot_mean_force(path, strain, force, strain_at_peak, &trend, &opts)
        .map_err(|e| analysis_error("ucs: mean_contact_force.png", e))?;
    Ok(Some(trend))
}

/// Snake-case name of a failure mode.
pub fn failure_label(mode: dem_analysis::FailureMode) -> &'static str {
    use dem_analysis::FailureMode::*;
    match mode {
        AxialSplit => "axial_split",
        ShearBand => "shear_band",
        HorizontalCrack => "horizontal_crack",
        Diffuse => "diffuse",
        Undetermined => "undetermined",
    }
}

/// The pairs (sphere indices) whose bonds between them broke, matched by
/// the spheres' ids (ids equal indices in the cases, which build worlds from
/// packings).
fn broken_pairs(inputs: &UcsInputs) -> Vec<[usize; 2]> {
    let n = inputs.radii.len() as u64;
    inputs
        .breaks
        .iter()
        .filter_map(|e| e.sphere_ids())
        .filter(|ids| ids[0] < n && ids[1] < n)
        .map(|ids| [ids[0] as usize, ids[1] as usize])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_network_alone_gives_the_map_of_the_whole_sample() {
        use dem_contact::Vec3;
        // A column of radius 5 mm: grains on rings of radii 1–4.5 mm, each
        // bonded to its neighbours on its ring and on the next ring out.
        let (mut positions, mut radii, mut pairs) = (Vec::new(), Vec::new(), Vec::new());
        for ring in 0..8u32 {
            let rho = 1e-3 + 0.5e-3 * ring as f64;
            for k in 0..24u32 {
                let theta = std::f64::consts::TAU * k as f64 / 24.0;
                positions.push(Vec3::new(rho * theta.cos(), rho * theta.sin(), 1e-3 * (k % 3) as f64));
                radii.push(0.3e-3 + 0.02e-3 * (k % 4) as f64);
                let i = ring * 24 + k;
                pairs.push([i, ring * 24 + (k + 1) % 24]);
                if ring < 7 {
                    pairs.push([i, i + 24]);
                }
            }
        }
        let moved: Vec<Vec3> = positions.iter().map(|p| p * 1.01 + Vec3::new(0.0, 0.0, 1e-5)).collect();
        let network = CrackNetwork::of(&positions, &radii, &pairs, 5e-3).unwrap();
        assert!(network.grains.len() < radii.len() / 2 && !network.pairs.is_empty());
        let cylinder = dem_analysis::Cylinder::vertical(0.0, 0.0, 0.0, 5e-3);
        let options = dem_analysis::CrackMapOptions::default();
        let all_pairs: Vec<[usize; 2]> = pairs.iter().map(|p| [p[0] as usize, p[1] as usize]).collect();
        let whole =
            dem_analysis::crack_map(&all_pairs, &arrays(&positions), &arrays(&moved), &radii, &cylinder, &options)
                .unwrap();
        let pairs: Vec<[usize; 2]> = network.pairs.iter().map(|p| [p[0] as usize, p[1] as usize]).collect();
        let options = dem_analysis::CrackMapOptions { surface_band: Some(network.band_m), ..options };
        let initial = arrays(&network.initial_positions);
        let current = arrays(&network.centres_of(&moved));
        let part = dem_analysis::crack_map(&pairs, &initial, &current, &network.radii, &cylinder, &options).unwrap();
        assert_eq!(part.segments.len(), whole.segments.len());
        for (a, b) in part.segments.iter().zip(&whole.segments) {
            assert_eq!(
                (a.a, a.b, a.value, a.initial_value, a.separated),
                (b.a, b.b, b.value, b.initial_value, b.separated)
            );
        }
        assert_eq!(
            (part.threshold, part.color_min, part.color_max),
            (whole.threshold, whole.color_min, whole.color_max)
        );
    }

    #[test]
    fn graded_samples_are_mapped_by_their_gaps_one_size_by_centre_distance() {
        use dem_analysis::DistanceMeasure::{CentreDistance, Gap};
        assert_eq!(map_measure(&[1e-3; 4]), CentreDistance);
        assert_eq!(map_measure(&[1e-3, 1.005e-3]), CentreDistance, "within 1 %: one size");
        assert_eq!(map_measure(&[1e-3, 6e-3, 2e-3]), Gap);
    }
}
