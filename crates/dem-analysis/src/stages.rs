//! Which of a compression test's position snapshots to draw as crack maps:
//! strains spread from before the peak to the end of the test.

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, Result};

/// Where a snapshot lies relative to the peak of the stress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Before the peak.
    BeforePeak,
    /// The snapshot nearest the peak.
    AtPeak,
    /// After the peak.
    AfterPeak,
}

impl Stage {
    /// Snake-case name ("before_peak", "at_peak", "after_peak").
    pub fn name(self) -> &'static str {
        match self {
            Stage::BeforePeak => "before_peak",
            Stage::AtPeak => "at_peak",
            Stage::AfterPeak => "after_peak",
        }
    }
}

/// Picks up to `count` snapshots of a test from their axial strains
/// `strains` (in snapshot order) and the strain at the peak stress:
/// `count − 1 − count / 2` targets before the peak at equal fractions of the
/// peak strain, the peak, and `count / 2` targets after it at equal steps up
/// to the last snapshot's strain. Each target takes the snapshot nearest to
/// it; a snapshot nearest to two targets is taken once, so fewer than
/// `count` come back when the snapshots are sparse. `count` = 3 gives half
/// the peak strain, the peak and the end.
///
/// Returns (snapshot index, stage), in increasing strain. The stage of the
/// snapshot nearest the peak is [`Stage::AtPeak`]; the others are before or
/// after it by their index. No snapshot: an empty list.
///
/// Errors: a non-finite strain or peak strain.
pub fn pick_stages(strains: &[f64], strain_at_peak: f64, count: usize) -> Result<Vec<(usize, Stage)>> {
    check_finite("strains", strains)?;
    check_finite("strain_at_peak", &[strain_at_peak])?;
    let Some(&end) = strains.last() else { return Ok(Vec::new()) };
    if count == 0 {
        return Ok(Vec::new());
    }
    let after = count / 2;
    let before = count - 1 - after;
    let mut targets: Vec<f64> = (1..=before).map(|k| strain_at_peak * k as f64 / (before + 1) as f64).collect();
    targets.push(strain_at_peak);
    targets.extend((1..=after).map(|k| strain_at_peak + (end - strain_at_peak) * k as f64 / after as f64));
    let nearest =
        |t: f64| (0..strains.len()).min_by(|&a, &b| (strains[a] - t).abs().total_cmp(&(strains[b] - t).abs()));
    let peak = nearest(strain_at_peak).unwrap_or(0);
    let mut picked: Vec<usize> = targets.into_iter().filter_map(nearest).collect();
    picked.sort_by(|&a, &b| strains[a].total_cmp(&strains[b]).then(a.cmp(&b)));
    picked.dedup();
    Ok(picked
        .into_iter()
        .map(|i| {
            let stage = match i.cmp(&peak) {
                std::cmp::Ordering::Less => Stage::BeforePeak,
                std::cmp::Ordering::Equal => Stage::AtPeak,
                std::cmp::Ordering::Greater => Stage::AfterPeak,
            };
            (i, stage)
        })
        .collect())
}

/// Index of the value of `values` nearest to `target` (None if empty).
pub(crate) fn nearest(values: &[f64], target: f64) -> Option<usize> {
    (0..values.len()).min_by(|&a, &b| (values[a] - target).abs().total_cmp(&(values[b] - target).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_stages_from_dense_snapshots() {
        // Snapshots every 0.1 % up to 7 %, peak at 6 %.
        let strains: Vec<f64> = (0..=70).map(|k| k as f64 * 1e-3).collect();
        let picked = pick_stages(&strains, 0.06, 6).unwrap();
        let got: Vec<f64> = picked.iter().map(|&(i, _)| (strains[i] * 1e4).round() / 1e4).collect();
        assert_eq!(got, [0.02, 0.04, 0.06, 0.063, 0.067, 0.07]);
        let stages: Vec<Stage> = picked.iter().map(|p| p.1).collect();
        use Stage::*;
        assert_eq!(stages, [BeforePeak, BeforePeak, AtPeak, AfterPeak, AfterPeak, AfterPeak]);
    }

    #[test]
    fn three_stages_are_half_peak_peak_and_end() {
        let strains = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05];
        let picked: Vec<usize> = pick_stages(&strains, 0.04, 3).unwrap().into_iter().map(|p| p.0).collect();
        assert_eq!(picked, [2, 4, 5]);
    }

    #[test]
    fn sparse_snapshots_give_fewer_stages_each_once() {
        let strains = [0.0, 0.05, 0.06];
        let picked = pick_stages(&strains, 0.05, 6).unwrap();
        assert_eq!(picked, [(0, Stage::BeforePeak), (1, Stage::AtPeak), (2, Stage::AfterPeak)]);
        assert!(pick_stages(&[], 0.05, 6).unwrap().is_empty());
        assert!(pick_stages(&strains, 0.05, 0).unwrap().is_empty());
        assert!(pick_stages(&[0.0, f64::NAN], 0.05, 6).is_err());
        assert!(pick_stages(&strains, f64::INFINITY, 6).is_err());
    }
}
