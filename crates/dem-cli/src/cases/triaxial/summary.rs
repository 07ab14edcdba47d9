//! What the triaxial case reports: one [`TestSummary`] per confining
//! pressure (also its folder's summary.json), and the run's
//! [`TriaxialSummary`] with the Mohr–Coulomb envelopes at peak and at the
//! critical state, and the plots.

use super::shear::{CurveFigures, TriaxialPoint};
use super::{Consolidation, TriaxialConfig, TriaxialRunConfig};
use crate::cases::box_sample::SampleInfo;
use crate::cases::phase::{provenance, PhaseLog, CONFIG_COPY};
use crate::cases::CaseArgs;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use dem_analysis::plot::{plot_mohr_circles, plot_xy, PlotOptions, XySeries, XyStyle};
use dem_analysis::{fit_mohr_coulomb, mobilised_friction_angle_deg, MohrCoulombFit};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// The loading is quasi-static when the inertial number
/// I = ε̇·d·sqrt(ρ/σ3) stays below this (GDR MiDi 2004: below about 1e-3
/// the response no longer depends on the rate).
const QUASI_STATIC_INERTIAL_NUMBER: f64 = 1e-3;

/// A critical state is reached when |dε_v/dε_a| at the end is below this.
const CRITICAL_DILATANCY: f64 = 0.1;

/// One test: the figures of its curve at one confining pressure.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TestSummary {
    /// Confining pressure σ3, Pa.
    pub confining_pa: f64,
    /// Peak deviatoric stress, Pa (the 5-row mean, see `shear::SMOOTHING`).
    pub peak_q_pa: f64,
    /// Axial strain at the peak.
    pub axial_strain_at_peak: f64,
    /// The friction angle the peak mobilises without cohesion, degrees.
    pub peak_friction_angle_deg: f64,
    /// q at the end of the loading (critical state), Pa.
    pub critical_q_pa: f64,
    /// The friction angle that state mobilises, asin((σ1 − σ3)/(σ1 + σ3)) =
    /// asin(3M/(6 + M)) with M = q/p, degrees.
    pub critical_friction_angle_deg: f64,
    /// Volumetric strain there (compression positive).
    pub critical_volumetric_strain: f64,
    /// dε_v/dε_a there (0 at a true critical state).
    pub critical_dilatancy: f64,
    /// All the figures of the curve (σ at peak, p at the end, σ3 error).
    pub curve: Option<CurveFigures>,
    /// The consolidated sample.
    pub consolidation: Option<Consolidation>,
    /// The sample the test started from (the same for every test of a run).
    pub sample: SampleInfo,
    /// Bonds broken during the test (consolidation and loading).
    pub bonds_broken: usize,
    /// Intact bonds at the end.
    pub bonds_left: usize,
    /// Phases.
    pub phases: Vec<PhaseLog>,
    /// Steps (from the sample's start).
    pub steps: u64,
    /// What to know before trusting the figures.
    pub warnings: Vec<String>,
}

impl TestSummary {
    /// The summary of a finished test.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        confining_pa: f64,
        curve: Option<CurveFigures>,
        consolidation: Option<Consolidation>,
        bonds_broken: usize,
        bonds_left: usize,
        sample: SampleInfo,
        phases: Vec<PhaseLog>,
        steps: u64,
        run: &TriaxialRunConfig,
    ) -> Self {
        let nan = f64::NAN;
        let c = curve.as_ref();
        let mut test = TestSummary {
            confining_pa,
            peak_q_pa: c.map_or(nan, |c| c.peak_q_pa),
            axial_strain_at_peak: c.map_or(nan, |c| c.axial_strain_at_peak),
            peak_friction_angle_deg: c
                .map_or(nan, |c| mobilised_friction_angle_deg(c.sigma3_at_peak_pa, c.sigma1_at_peak_pa)),
            critical_q_pa: c.map_or(nan, |c| c.critical_q_pa),
            critical_friction_angle_deg: c.map_or(nan, |c| {
                let (sigma3, sigma1) = c.critical_state_pa();
                mobilised_friction_angle_deg(sigma3, sigma1)
            }),
            critical_volumetric_strain: c.map_or(nan, |c| c.critical_volumetric_strain),
            critical_dilatancy: c.map_or(nan, |c| c.critical_dilatancy),
            curve,
            consolidation,
            sample,
            bonds_broken,
            bonds_left,
            phases,
            steps,
            warnings: Vec::new(),
        };
        test.warnings = test.warnings_of(run.max_axial_strain, run.critical_state_window);
        test
    }

    fn warnings_of(&self, max_axial_strain: f64, critical_state_window: f64) -> Vec<String> {
        let at = format!("σ3 = {:.0} kPa", 1e-3 * self.confining_pa);
        let mut warnings: Vec<String> =
            report::time_cap_warnings(&self.phases).into_iter().map(|w| format!("{at}: {w}")).collect();
        let Some(curve) = &self.curve else {
            warnings.push(format!("{at}: the loading gave too few rows for a peak"));
            return warnings;
        };
        if curve.max_confining_error > 0.05 {
            warnings.push(format!(
                "{at}: the side walls strayed {:.1} % from σ3 during the loading (servo too slow for the strain rate)",
                100.0 * curve.max_confining_error
            ));
        }
        if self.axial_strain_at_peak > max_axial_strain - critical_state_window {
            warnings.push(format!(
                "{at}: q peaks at the end of the loading ({:.1} % strain): the true peak may lie beyond run.max_axial_strain",
                100.0 * self.axial_strain_at_peak
            ));
        }
        if curve.critical_dilatancy.abs() > CRITICAL_DILATANCY {
            warnings.push(format!(
                "{at}: still changing volume at the end (dε_v/dε_a = {:.2}): the last values are not yet a critical state",
                curve.critical_dilatancy
            ));
        }
        if self.sample.bonds_initial > 0 && self.bonds_broken == 0 {
            warnings.push(format!("{at}: no bond broke: the peak may be the bonds' elastic limit, not failure"));
        }
        warnings
    }
}

/// `summary.json` of the triaxial case.
#[derive(Debug, Serialize)]
pub struct TriaxialSummary {
    /// The contact law's kind.
    pub law: String,
    /// True when the sample was cemented.
    pub cemented: bool,
    /// Degree of cementation (the grains' mean calcite content), if given.
    pub cementation_degree: Option<f64>,
    /// Friction angle of the peak envelope, degrees (two pressures or more).
    pub friction_angle_deg: Option<f64>,
    /// Cohesion of the peak envelope, Pa.
    pub cohesion_pa: Option<f64>,
    /// The unconfined strength the peak envelope predicts, 2c·cos φ/(1 − sin φ), Pa.
    pub predicted_ucs_pa: Option<f64>,
    /// The peak envelope.
    pub peak_envelope: Option<MohrCoulombFit>,
    /// The critical-state envelope (q and σ3 at the end of each loading).
    pub critical_envelope: Option<MohrCoulombFit>,
    /// One entry per confining pressure.
    pub tests: Vec<TestSummary>,
    /// Spheres.
    pub particles: usize,
    /// Bonds made at cementation (0 for loose sand).
    pub bonds_initial: usize,
    /// Porosity of the packing before consolidation.
    pub packing_porosity: f64,
    /// Mean grain diameter, m.
    pub mean_diameter_m: f64,
    /// Axial strain rate, 1/s.
    pub strain_rate_per_s: f64,
    /// Largest inertial number of the loadings, ε̇·d·sqrt(ρ/σ3) at the lowest σ3.
    pub inertial_number: f64,
    /// Steps of all the tests.
    pub steps: u64,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// Wall time of the packing, s (0 when a resumed run did not pack again).
    pub packing_wall_time_s: f64,
    /// What to know before trusting the figures.
    pub warnings: Vec<String>,
    /// The config used.
    pub config: TriaxialConfig,
    /// Where the result came from.
    pub provenance: Provenance,
}

/// Fits the envelopes, draws the plots and writes the run's summary.json.
pub(super) fn finish(
    out: &Path,
    cfg: TriaxialConfig,
    args: &CaseArgs,
    tests: Vec<(TestSummary, Vec<TriaxialPoint>)>,
    packing_wall_time_s: f64,
    started: Instant,
) -> Result<TriaxialSummary, CliError> {
    run_folder::write_file(out, CONFIG_COPY, crate::cases::config::to_toml(&cfg)?.as_bytes())?;
    let (tests, curves): (Vec<TestSummary>, Vec<Vec<TriaxialPoint>>) = tests.into_iter().unzip();
    let peaks: Vec<(f64, f64)> =
        tests.iter().filter_map(|t| t.curve.map(|c| (c.sigma3_at_peak_pa, c.sigma1_at_peak_pa))).collect();
    let ends: Vec<(f64, f64)> = tests.iter().filter_map(|t| t.curve.map(|c| c.critical_state_pa())).collect();
    let mut warnings: Vec<String> = tests.iter().flat_map(|t| t.warnings.clone()).collect();
    let envelope = |states: &[(f64, f64)], what: &str, warnings: &mut Vec<String>| {
        if tests.len() < 2 {
            return None;
        }
        match fit_mohr_coulomb(states) {
            Ok(fit) => Some(fit),
            Err(e) => {
                warnings.push(format!("no {what} envelope: {e}"));
                None
            }
        }
    };
    let peak_envelope = envelope(&peaks, "peak", &mut warnings);
    let critical_envelope = envelope(&ends, "critical-state", &mut warnings);
    if tests.len() < 2 {
        warnings.push("one confining pressure: no envelope (give two or more with --confining)".into());
    }
    let sample = tests.first().map(|t| t.sample.clone());
    let mean_diameter_m = sample.as_ref().map_or(f64::NAN, |s| s.mean_diameter_m);
    let lowest = cfg.confining_pa.iter().copied().fold(f64::INFINITY, f64::min);
    let inertial_number = cfg.run.strain_rate_per_s * mean_diameter_m * (cfg.material.density_kg_m3 / lowest).sqrt();
    if inertial_number > QUASI_STATIC_INERTIAL_NUMBER {
        warnings.push(format!(
            "inertial number {inertial_number:.1e} above {QUASI_STATIC_INERTIAL_NUMBER:.0e}: the loading may be too fast to be quasi-static"
        ));
    }
    plots(out, &tests, &curves, &peaks, peak_envelope.as_ref())?;
    let summary = TriaxialSummary {
        law: cfg.law.kind.clone(),
        cemented: cfg.cementation.is_some(),
        cementation_degree: cfg.cementation_degree(),
        friction_angle_deg: peak_envelope.map(|f| f.friction_angle_deg),
        cohesion_pa: peak_envelope.map(|f| f.cohesion_pa),
        predicted_ucs_pa: peak_envelope.map(|f| f.predicted_ucs_pa),
        peak_envelope,
        critical_envelope,
        particles: cfg.sample.particles,
        bonds_initial: sample.as_ref().map_or(0, |s| s.bonds_initial),
        packing_porosity: sample.as_ref().map_or(f64::NAN, |s| s.packing.porosity),
        mean_diameter_m,
        strain_rate_per_s: cfg.run.strain_rate_per_s,
        inertial_number,
        steps: tests.iter().map(|t| t.steps).sum(),
        wall_time_s: started.elapsed().as_secs_f64(),
        packing_wall_time_s,
        warnings,
        provenance: provenance(args, cfg.seed),
        tests,
        config: cfg,
    };
    run_folder::write_summary(out, &summary)?;
    Ok(summary)
}

/// The label of a test in legends: "σ3 = 50 kPa".
fn label(confining_pa: f64) -> String {
    format!("σ3 = {} kPa", 1e-3 * confining_pa)
}

/// q–ε_a and ε_v–ε_a of every test, and the Mohr circles at peak with their envelope.
fn plots(
    out: &Path,
    tests: &[TestSummary],
    curves: &[Vec<TriaxialPoint>],
    peaks: &[(f64, f64)],
    envelope: Option<&MohrCoulombFit>,
) -> Result<(), CliError> {
    const FILES: [&str; 3] = ["q_axial_strain.png", "volumetric_strain.png", "mohr_circles.png"];
    run_folder::will_write(out, &FILES)?;
    let labels: Vec<String> = tests.iter().map(|t| label(t.confining_pa)).collect();
    let curve = |y: fn(&TriaxialPoint) -> f64| -> Vec<Vec<(f64, f64)>> {
        curves.iter().map(|c| c.iter().map(|p| (100.0 * p.axial_strain, y(p))).collect()).collect()
    };
    let draw = |file: &str, points: &[Vec<(f64, f64)>], y_label: &str, title: &str| {
        let series: Vec<XySeries> =
            labels.iter().zip(points).map(|(label, points)| XySeries { label, points, style: XyStyle::Line }).collect();
        let opts = PlotOptions { title: Some(title.into()), ..PlotOptions::default() };
        plot_xy(out.join(file), &series, "axial strain ε_a (%)", y_label, &opts)
            .map_err(|e| CliError::Message(e.to_string()))
    };
    draw(FILES[0], &curve(|p| 1e-3 * p.q_pa), "deviatoric stress q (kPa)", "Deviatoric stress against axial strain")?;
    draw(
        FILES[1],
        &curve(|p| 100.0 * p.volumetric_strain),
        "volumetric strain ε_v (%, compression positive)",
        "Volumetric strain against axial strain",
    )?;
    let peak_labels: Vec<String> = tests.iter().filter(|t| t.curve.is_some()).map(|t| label(t.confining_pa)).collect();
    plot_mohr_circles(out.join(FILES[2]), peaks, &peak_labels, envelope, &PlotOptions::default())
        .map_err(|e| CliError::Message(e.to_string()))
}

impl Report for TriaxialSummary {
    fn headline(&self) -> Vec<String> {
        let mut lines = Vec::new();
        match (&self.peak_envelope, self.tests.first()) {
            (Some(fit), _) => lines.push(format!(
                "friction angle {:.1}°, cohesion {:.1} kPa (peak envelope of {} tests, R² {:.3}); critical state {}",
                fit.friction_angle_deg,
                1e-3 * fit.cohesion_pa,
                fit.tests,
                fit.r_squared,
                self.critical_envelope.map_or("not fitted".into(), |c| format!("{:.1}°", c.friction_angle_deg))
            )),
            (None, Some(t)) => lines.push(format!(
                "mobilised friction angle {:.1}° at peak (one test, no cohesion assumed)",
                t.peak_friction_angle_deg
            )),
            (None, None) => {}
        }
        for t in &self.tests {
            lines.push(format!(
                "{}: peak q {:.1} kPa at {:.2} % strain, end q {:.1} kPa, ε_v {:.2} %",
                label(t.confining_pa),
                1e-3 * t.peak_q_pa,
                100.0 * t.axial_strain_at_peak,
                1e-3 * t.critical_q_pa,
                100.0 * t.critical_volumetric_strain
            ));
        }
        lines.push(format!(
            "{} grains{} packed at porosity {:.4}; {} steps, {:.1} s of wall time",
            self.particles,
            if self.cemented { format!(", {} bonds,", self.bonds_initial) } else { String::new() },
            self.packing_porosity,
            report::grouped(self.steps),
            self.wall_time_s
        ));
        lines
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
