//! The loading of one triaxial test: axial strain-controlled compression
//! with the lateral walls servo-held at σ3, sampled into `triaxial.csv`,
//! and what one curve gives: its peak and its critical state.
//!
//! Strains are compression positive, from the consolidated sample: axial
//! ε_a = 1 − H/H0, volumetric ε_v = 1 − V/V0 (negative when it dilates).
//! σ1 is the mean of the two platens' stresses, σ3 that of the four lateral
//! walls, q = σ1 − σ3 and p = (σ1 + 2σ3)/3. The Love–Weber columns are the
//! same stresses measured from the contacts inside the walls
//! ([`dem_core::sample::SampleMeasures`]), a check of the walls' figures.

use crate::cases::cell::Cell;
use crate::error::CliError;
use crate::run_loop::Live;
use dem_contact::law::NamedLaw;
use dem_contact::ContactLaw;
use dem_core::sample::SampleMeasures;
use dem_core::World;
use serde::{Deserialize, Serialize};

/// One row of triaxial.csv.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TriaxialPoint {
    /// Axial strain.
    pub axial_strain: f64,
    /// Volumetric strain (compression positive).
    pub volumetric_strain: f64,
    /// Axial stress σ1 on the platens, Pa.
    pub sigma1_pa: f64,
    /// Mean lateral stress σ3 on the side walls, Pa.
    pub sigma3_pa: f64,
    /// Deviatoric stress q = σ1 − σ3, Pa.
    pub q_pa: f64,
    /// Mean stress p = (σ1 + 2σ3)/3, Pa.
    pub p_pa: f64,
    /// Love–Weber mean stress of the grains inside the walls, Pa.
    pub love_p_pa: f64,
    /// Love–Weber σ_zz − (σ_xx + σ_yy)/2, Pa.
    pub love_q_pa: f64,
    /// Porosity inside the walls.
    pub porosity: f64,
    /// Mechanical coordination number (rattlers excluded).
    pub mechanical_coordination: f64,
    /// Fabric anisotropy F_zz − (F_xx + F_yy)/2 of the contact normals.
    pub fabric_anisotropy: f64,
    /// Bonds broken since the loading began.
    pub bonds_broken: usize,
}

/// The loading in progress (saved in checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Shearing {
    cell: Cell,
    /// Height and volume of the consolidated sample, m and m³.
    height0_m: f64,
    volume0_m3: f64,
    /// Bond breaks recorded before the loading.
    breaks_before: usize,
    every_strain: f64,
    max_strain: f64,
    next_sample: f64,
    /// The rows so far.
    pub points: Vec<TriaxialPoint>,
}

impl Shearing {
    /// Starts the loading of the consolidated sample in `cell`.
    pub fn start<L: ContactLaw>(
        world: &World<L>,
        cell: Cell,
        breaks_before: usize,
        every_strain: f64,
        max_strain: f64,
    ) -> Self {
        let size = cell.size(world);
        Shearing {
            cell,
            height0_m: size.z,
            volume0_m3: size.x * size.y * size.z,
            breaks_before,
            every_strain,
            max_strain,
            next_sample: 0.0,
            points: Vec::new(),
        }
    }

    /// Axial strain now.
    pub fn axial_strain<L: ContactLaw>(&self, world: &World<L>) -> f64 {
        1.0 - self.cell.size(world).z / self.height0_m
    }

    /// Takes the state after a step (`breaks`: bond breaks recorded so far);
    /// true when the loading has reached its largest strain.
    pub fn observe<L: NamedLaw>(&mut self, live: &mut Live<'_, L>, breaks: usize) -> Result<bool, CliError> {
        let axial_strain = self.axial_strain(live.clock_and_walls());
        if axial_strain >= self.next_sample {
            self.next_sample = axial_strain + self.every_strain;
            let (min, max) = self.cell.corners(live.clock_and_walls());
            let measures = live.sample_measures(min, max)?;
            self.points.push(self.point(live.clock_and_walls(), measures, axial_strain, breaks));
        }
        Ok(axial_strain >= self.max_strain)
    }

    /// The point of the walls of `world` and the measures of the grains between them.
    fn point<L: ContactLaw>(
        &self,
        world: &World<L>,
        measures: Option<SampleMeasures>,
        axial_strain: f64,
        breaks: usize,
    ) -> TriaxialPoint {
        let (sigma1, sigma3) = self.cell.axial_and_lateral_stress_pa(world);
        let size = self.cell.size(world);
        let (love_p, love_q, porosity, z_m, anisotropy) = match measures {
            Some(s) => (
                s.mean_stress_pa(),
                s.stress_pa[(2, 2)] - 0.5 * (s.stress_pa[(0, 0)] + s.stress_pa[(1, 1)]),
                s.porosity,
                s.mechanical_coordination,
                s.fabric[(2, 2)] - 0.5 * (s.fabric[(0, 0)] + s.fabric[(1, 1)]),
            ),
            None => (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN),
        };
        TriaxialPoint {
            axial_strain,
            volumetric_strain: 1.0 - size.x * size.y * size.z / self.volume0_m3,
            sigma1_pa: sigma1,
            sigma3_pa: sigma3,
            q_pa: sigma1 - sigma3,
            p_pa: (sigma1 + 2.0 * sigma3) / 3.0,
            love_p_pa: love_p,
            love_q_pa: love_q,
            porosity,
            mechanical_coordination: z_m,
            fabric_anisotropy: anisotropy,
            bonds_broken: breaks.saturating_sub(self.breaks_before),
        }
    }

    /// What the progress line shows.
    pub fn figure(&self) -> String {
        match self.points.last() {
            Some(p) => format!(
                "ε_a {:.2}%, q {:.1} kPa, ε_v {:.2}%",
                100.0 * p.axial_strain,
                1e-3 * p.q_pa,
                100.0 * p.volumetric_strain
            ),
            None => "loading".into(),
        }
    }
}

/// Samples averaged to find the peak (the raw wall stresses are noisy).
pub const SMOOTHING: usize = 5;

/// The peak and the critical state of one curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveFigures {
    /// Largest q of the curve averaged over [`SMOOTHING`] rows, Pa.
    pub peak_q_pa: f64,
    /// Axial strain at that peak.
    pub axial_strain_at_peak: f64,
    /// σ3 and σ1 there (averaged alike), Pa.
    pub sigma3_at_peak_pa: f64,
    /// σ1 at the peak, Pa.
    pub sigma1_at_peak_pa: f64,
    /// Mean q over the last `critical_state_window` of axial strain, Pa.
    pub critical_q_pa: f64,
    /// Mean p there, Pa.
    pub critical_p_pa: f64,
    /// Mean volumetric strain there.
    pub critical_volumetric_strain: f64,
    /// dε_v/dε_a there (least squares; 0 at a true critical state, negative while dilating).
    pub critical_dilatancy: f64,
    /// Largest departure of the mean lateral stress from σ3 during the loading, fraction of σ3.
    pub max_confining_error: f64,
}

impl CurveFigures {
    /// The end-of-loading state as principal stresses (σ3, σ1) = (p − q/3, p + 2q/3), Pa.
    pub fn critical_state_pa(&self) -> (f64, f64) {
        let (p, q) = (self.critical_p_pa, self.critical_q_pa);
        (p - q / 3.0, p + 2.0 * q / 3.0)
    }

    /// The figures of `points` at confining pressure `confining_pa`; `None`
    /// with fewer rows than the smoothing needs.
    pub fn of(points: &[TriaxialPoint], confining_pa: f64, window: f64) -> Option<Self> {
        if points.len() < SMOOTHING {
            return None;
        }
        let mean =
            |rows: &[TriaxialPoint], f: fn(&TriaxialPoint) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
        let peak = points.windows(SMOOTHING).max_by(|a, b| mean(a, |p| p.q_pa).total_cmp(&mean(b, |p| p.q_pa)))?;
        let last = points.last()?.axial_strain;
        let tail: Vec<TriaxialPoint> = points.iter().copied().filter(|p| p.axial_strain >= last - window).collect();
        let strains: Vec<f64> = tail.iter().map(|p| p.axial_strain).collect();
        let volumes: Vec<f64> = tail.iter().map(|p| p.volumetric_strain).collect();
        let dilatancy = dem_analysis::fit_line(&strains, &volumes).map_or(f64::NAN, |l| l.slope);
        let max_confining_error = points.iter().map(|p| (p.sigma3_pa / confining_pa - 1.0).abs()).fold(0.0, f64::max);
        Some(CurveFigures {
            peak_q_pa: mean(peak, |p| p.q_pa),
            axial_strain_at_peak: mean(peak, |p| p.axial_strain),
            sigma3_at_peak_pa: mean(peak, |p| p.sigma3_pa),
            sigma1_at_peak_pa: mean(peak, |p| p.sigma1_pa),
            critical_q_pa: mean(&tail, |p| p.q_pa),
            critical_p_pa: mean(&tail, |p| p.p_pa),
            critical_volumetric_strain: mean(&tail, |p| p.volumetric_strain),
            critical_dilatancy: dilatancy,
            max_confining_error,
        })
    }
}

/// The name of a test's curve.
pub const CURVE_FILE: &str = "triaxial.csv";

/// The columns of triaxial.csv, in the order of [`TriaxialPoint`]'s fields.
const HEADER: [&str; 12] = [
    "axial_strain",
    "volumetric_strain",
    "sigma1_pa",
    "sigma3_pa",
    "q_pa",
    "p_pa",
    "love_p_pa",
    "love_q_pa",
    "porosity",
    "mechanical_coordination",
    "fabric_anisotropy",
    "bonds_broken",
];

/// Writes triaxial.csv.
pub fn write_csv(path: &std::path::Path, points: &[TriaxialPoint]) -> Result<(), CliError> {
    let rows = points.iter().map(|p| {
        [
            p.axial_strain,
            p.volumetric_strain,
            p.sigma1_pa,
            p.sigma3_pa,
            p.q_pa,
            p.p_pa,
            p.love_p_pa,
            p.love_q_pa,
            p.porosity,
            p.mechanical_coordination,
            p.fabric_anisotropy,
            p.bonds_broken as f64,
        ]
    });
    dem_core::output::write_csv(path, &HEADER, rows)?;
    Ok(())
}

/// Reads back `text`, the triaxial.csv at `path` of an earlier invocation.
pub fn read_csv(path: &std::path::Path, text: &str) -> Result<Vec<TriaxialPoint>, CliError> {
    let bad = |line: usize, why: &str| CliError::Message(format!("{} line {line}: {why}", path.display()));
    let mut lines = text.lines();
    if lines.next().map(|h| h.split(',').eq(HEADER.iter().copied())) != Some(true) {
        return Err(bad(1, "not the header of a triaxial curve"));
    }
    lines
        .enumerate()
        .map(|(k, line)| {
            let values: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>().map_err(|_| bad(k + 2, "not a number"))?;
            let [axial_strain, volumetric_strain, sigma1_pa, sigma3_pa, q_pa, p_pa, love_p_pa, love_q_pa, porosity, mechanical_coordination, fabric_anisotropy, bonds_broken] =
                values[..]
            else {
                return Err(bad(k + 2, "not 12 values"));
            };
            Ok(TriaxialPoint {
                axial_strain,
                volumetric_strain,
                sigma1_pa,
                sigma3_pa,
                q_pa,
                p_pa,
                love_p_pa,
                love_q_pa,
                porosity,
                mechanical_coordination,
                fabric_anisotropy,
                bonds_broken: bonds_broken as usize,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(axial_strain: f64, q_pa: f64, volumetric_strain: f64) -> TriaxialPoint {
        TriaxialPoint {
            axial_strain,
            volumetric_strain,
            sigma1_pa: 1e5 + q_pa,
            sigma3_pa: 1e5,
            q_pa,
            p_pa: 1e5 + q_pa / 3.0,
            love_p_pa: 0.0,
            love_q_pa: 0.0,
            porosity: 0.4,
            mechanical_coordination: 4.0,
            fabric_anisotropy: 0.0,
            bonds_broken: 0,
        }
    }

    #[test]
    fn peak_and_critical_state_of_a_hand_curve() {
        // q rises to 300 kPa at 2 % strain, falls to 200 kPa by 6 % and
        // stays; ε_v dilates at slope −0.5 to 6 %, then is constant.
        let points: Vec<TriaxialPoint> = (0..=100)
            .map(|k| {
                let e = 0.001 * k as f64;
                let q = if e <= 0.02 { 15e6 * e } else { (300e3 - 2.5e6 * (e - 0.02)).max(200e3) };
                point(e, q, -0.5 * e.min(0.06))
            })
            .collect();
        let f = CurveFigures::of(&points, 1e5, 0.03).unwrap();
        // The 5-row mean peaks around the top: within one row's change of 300 kPa.
        assert!((f.peak_q_pa - 300e3).abs() < 15e3, "{f:?}");
        assert!((f.axial_strain_at_peak - 0.02).abs() <= 0.002, "{f:?}");
        assert!((f.critical_q_pa - 200e3).abs() < 1e-6, "{f:?}");
        assert!(f.critical_dilatancy.abs() < 1e-12, "{f:?}");
        assert!((f.critical_volumetric_strain + 0.03).abs() < 1e-12);
        assert_eq!(f.max_confining_error, 0.0);
        assert!(CurveFigures::of(&points[..3], 1e5, 0.03).is_none());
    }

    #[test]
    fn the_curve_reads_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("dem-triaxial-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CURVE_FILE);
        let points: Vec<TriaxialPoint> =
            (0..7).map(|k| point(1e-3 * k as f64 / 3.0, 1.0 / 7.0 * k as f64, -1e-9)).collect();
        write_csv(&path, &points).unwrap();
        let back = read_csv(&path, &std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(back, points);
        assert!(read_csv(&path, "a,b\n").is_err());
    }
}
