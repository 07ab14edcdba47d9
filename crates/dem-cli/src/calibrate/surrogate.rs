//! The Bayesian part of a calibration: one Gaussian-process surrogate per
//! target figure (the `friedrich` crate: squared-exponential kernel and
//! constant prior, both fitted by maximum likelihood, with a fitted noise
//! for the seed scatter), over the parameters scaled to the unit box.
//!
//! - **Next points** maximise the expected improvement of the misfit
//!   J = Σₖ ((yₖ − tₖ)/tolₖ)², J being a function of the surrogates'
//!   Gaussian predictions (expected improvement of a composite objective,
//!   estimated with one fixed set of normal draws so that it is a smooth,
//!   repeatable function of the point). A batch of several points is chosen
//!   one at a time, each taking the surrogates' mean at the ones before as
//!   if measured ("kriging believer"), and no point is proposed within
//!   `MIN_SEPARATION` of one evaluated or chosen before it.
//! - **The posterior** of the parameters, uniform prior over the box, has
//!   the likelihood Πₖ N(tₖ; μₖ(θ), tolₖ² + σₖ(θ)² + sₖ²/S): the
//!   tolerance as the target's standard uncertainty, σₖ the surrogate's own
//!   and sₖ²/S the seed scatter of an S-seed mean. It is sampled by
//!   weighting points drawn uniformly in the box.
//!
//! Everything is seeded: the same evaluations give the same next points and
//! the same posterior, bit for bit.

use friedrich::gaussian_process::GaussianProcess;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Draws per target of the expected-improvement estimate.
const IMPROVEMENT_DRAWS: usize = 256;
/// Random candidates over the whole box for each next point.
const GLOBAL_CANDIDATES: usize = 3000;
/// Random candidates near the best evaluations so far.
const LOCAL_CANDIDATES: usize = 1000;
/// Spread of the local candidates, in units of the box side.
const LOCAL_SPREAD: f64 = 0.05;
/// Points drawn to weight into the posterior.
const POSTERIOR_POINTS: usize = 20_000;
/// Candidates closer than this (box units) to an evaluation whose every
/// seed failed are not proposed again.
const FAILED_EXCLUSION: f64 = 0.05;
/// Candidates closer than this (box units) to a point already evaluated or
/// chosen for the batch are not proposed: with the same seeds, a point next
/// to one run adds next to nothing.
const MIN_SEPARATION: f64 = 0.03;

/// One evaluation as the surrogates see it.
#[derive(Clone, Debug)]
pub struct Point {
    /// The parameters scaled to [0, 1] each.
    pub u: Vec<f64>,
    /// Per target, the mean over the seeds that ran (`None`: every seed failed).
    pub means: Option<Vec<f64>>,
}

/// Per target: the value aimed at, its tolerance and the variance that the
/// seed scatter gives a mean over the seeds.
#[derive(Clone, Debug)]
pub struct Aim {
    /// Target value.
    pub value: f64,
    /// Tolerance (> 0).
    pub tolerance: f64,
    /// Pooled variance of one seed's figure over the number of seeds, in the
    /// figure's units squared (0 with one seed).
    pub mean_variance: f64,
}

/// The misfit J of figures `y` against `aims`.
pub fn misfit(y: &[f64], aims: &[Aim]) -> f64 {
    y.iter().zip(aims).map(|(y, a)| ((y - a.value) / a.tolerance).powi(2)).sum()
}

/// `n` points of a Latin hypercube in [0, 1]^`dims`, seeded by `seed`: each
/// axis cut into `n` equal slices, one point in each, the slices of the
/// axes paired at random.
pub fn latin_hypercube(n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut slices: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            slices.swap(i, rng.random_range(0..=i));
        }
        for (point, slice) in points.iter_mut().zip(slices) {
            point[d] = (slice as f64 + rng.random::<f64>()) / n as f64;
        }
    }
    points
}

/// The surrogate of one target figure, on standardised outputs.
struct Model {
    gp: GaussianProcess<friedrich::kernel::Gaussian, friedrich::prior::ConstantPrior>,
    mean: f64,
    scale: f64,
}

impl Model {
    fn fit(inputs: &[Vec<f64>], outputs: &[f64]) -> Self {
        let n = outputs.len() as f64;
        let mean = outputs.iter().sum::<f64>() / n;
        let spread = (outputs.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n).sqrt();
        let scale = if spread > 1e-12 * mean.abs().max(1e-300) { spread } else { 1.0 };
        let standard: Vec<f64> = outputs.iter().map(|y| (y - mean) / scale).collect();
        let gp = GaussianProcess::builder(inputs.to_vec(), standard)
            .fit_kernel()
            .fit_prior()
            .set_cholesky_epsilon(Some(1e-8))
            .train();
        Model { gp, mean, scale }
    }

    /// Mean and standard deviation at `points`, in the figure's units.
    fn predict(&self, points: &Vec<Vec<f64>>) -> (Vec<f64>, Vec<f64>) {
        let (mean, variance) = self.gp.predict_mean_variance(points);
        let mean = mean.iter().map(|m| self.mean + self.scale * m).collect();
        let sd = variance.iter().map(|v| self.scale * v.max(0.0).sqrt()).collect();
        (mean, sd)
    }

    /// Takes `value` at `u` as measured, without refitting.
    fn believe(&mut self, u: &[f64], value: f64) {
        self.gp.add_samples(&vec![u.to_vec()], &vec![(value - self.mean) / self.scale]);
    }
}

/// The surrogates of every target, fitted to the evaluations so far.
pub struct Surrogate {
    models: Vec<Model>,
    aims: Vec<Aim>,
    failed: Vec<Vec<f64>>,
    taken: Vec<Vec<f64>>,
    best_misfit: f64,
    best_points: Vec<Vec<f64>>,
}

impl Surrogate {
    /// Fits one model per target to the evaluations of `points` that ran
    /// (`None` with fewer than two of them: nothing to fit).
    pub fn fit(points: &[Point], aims: &[Aim]) -> Option<Self> {
        let ran: Vec<(&Vec<f64>, &Vec<f64>)> =
            points.iter().filter_map(|p| p.means.as_ref().map(|m| (&p.u, m))).collect();
        if ran.len() < 2 {
            return None;
        }
        let inputs: Vec<Vec<f64>> = ran.iter().map(|(u, _)| (*u).clone()).collect();
        let models =
            (0..aims.len()).map(|k| Model::fit(&inputs, &ran.iter().map(|(_, m)| m[k]).collect::<Vec<_>>())).collect();
        let mut by_misfit: Vec<(f64, &Vec<f64>)> = ran.iter().map(|(u, m)| (misfit(m, aims), *u)).collect();
        by_misfit.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(Surrogate {
            models,
            aims: aims.to_vec(),
            failed: points.iter().filter(|p| p.means.is_none()).map(|p| p.u.clone()).collect(),
            taken: points.iter().map(|p| p.u.clone()).collect(),
            best_misfit: by_misfit[0].0,
            best_points: by_misfit.iter().take(3).map(|(_, u)| (*u).clone()).collect(),
        })
    }

    /// Per target, the predicted mean and standard deviation at `points`.
    fn predict(&self, points: &Vec<Vec<f64>>) -> Vec<(Vec<f64>, Vec<f64>)> {
        self.models.iter().map(|m| m.predict(points)).collect()
    }

    /// The expected improvement of the misfit over the best so far at each
    /// of `points`, with the fixed standard normal draws `draws[k][j]`.
    fn expected_improvement(&self, points: &Vec<Vec<f64>>, draws: &[Vec<f64>]) -> Vec<f64> {
        let predictions = self.predict(points);
        (0..points.len())
            .map(|i| {
                let near = |others: &[Vec<f64>], radius: f64| others.iter().any(|o| distance(o, &points[i]) < radius);
                if near(&self.failed, FAILED_EXCLUSION) || near(&self.taken, MIN_SEPARATION) {
                    return 0.0;
                }
                let total: f64 = (0..IMPROVEMENT_DRAWS)
                    .map(|j| {
                        let j_misfit: f64 = self
                            .aims
                            .iter()
                            .enumerate()
                            .map(|(k, a)| {
                                let y = predictions[k].0[i] + predictions[k].1[i] * draws[k][j];
                                ((y - a.value) / a.tolerance).powi(2)
                            })
                            .sum();
                        (self.best_misfit - j_misfit).max(0.0)
                    })
                    .sum();
                total / IMPROVEMENT_DRAWS as f64
            })
            .collect()
    }

    /// The next `count` points to evaluate, in [0, 1]^dims, seeded by `seed`.
    pub fn next_points(mut self, count: usize, seed: u64) -> Vec<Vec<f64>> {
        let dims = self.best_points[0].len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let draws: Vec<Vec<f64>> = (0..self.aims.len())
            .map(|_| (0..IMPROVEMENT_DRAWS).map(|_| rng.sample(StandardNormal)).collect())
            .collect();
        let mut chosen = Vec::new();
        for _ in 0..count {
            let mut candidates: Vec<Vec<f64>> =
                (0..GLOBAL_CANDIDATES).map(|_| (0..dims).map(|_| rng.random::<f64>()).collect()).collect();
            for l in 0..LOCAL_CANDIDATES {
                let centre = &self.best_points[l % self.best_points.len()];
                let near = centre
                    .iter()
                    .map(|c| {
                        let step: f64 = rng.sample(StandardNormal);
                        (c + LOCAL_SPREAD * step).clamp(0.0, 1.0)
                    })
                    .collect();
                candidates.push(near);
            }
            let improvement = self.expected_improvement(&candidates, &draws);
            let (best, _) =
                improvement
                    .iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |acc, (i, &ei)| if ei > acc.1 { (i, ei) } else { acc });
            let point = candidates.swap_remove(best);
            let predicted = self.predict(&vec![point.clone()]);
            for (model, (mean, _)) in self.models.iter_mut().zip(predicted) {
                model.believe(&point, mean[0]);
            }
            self.taken.push(point.clone());
            chosen.push(point);
        }
        chosen
    }

    /// The posterior over the box: `POSTERIOR_POINTS` uniform points (seeded
    /// by `seed`) and their normalised weights.
    pub fn posterior(&self, dims: usize, seed: u64) -> Posterior {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let points: Vec<Vec<f64>> =
            (0..POSTERIOR_POINTS).map(|_| (0..dims).map(|_| rng.random::<f64>()).collect()).collect();
        let predictions = self.predict(&points);
        let log_weights: Vec<f64> = (0..points.len())
            .map(|i| {
                self.aims
                    .iter()
                    .enumerate()
                    .map(|(k, a)| {
                        let (mean, sd) = (predictions[k].0[i], predictions[k].1[i]);
                        let variance = a.tolerance.powi(2) + sd.powi(2) + a.mean_variance;
                        -0.5 * ((a.value - mean).powi(2) / variance + variance.ln())
                    })
                    .sum()
            })
            .collect();
        let top = log_weights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let weights: Vec<f64> = log_weights.iter().map(|l| (l - top).exp()).collect();
        let total: f64 = weights.iter().sum();
        Posterior { points, weights: weights.iter().map(|w| w / total).collect() }
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

/// Weighted points in the unit box.
pub struct Posterior {
    /// The points, in [0, 1]^dims.
    pub points: Vec<Vec<f64>>,
    /// Their weights, summing to 1.
    pub weights: Vec<f64>,
}

impl Posterior {
    /// The weighted mean of coordinate `d`.
    pub fn mean(&self, d: usize) -> f64 {
        self.points.iter().zip(&self.weights).map(|(p, w)| w * p[d]).sum()
    }

    /// The weighted `q`-quantile of coordinate `d`.
    pub fn quantile(&self, d: usize, q: f64) -> f64 {
        let mut order: Vec<(f64, f64)> = self.points.iter().zip(&self.weights).map(|(p, &w)| (p[d], w)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut sum = 0.0;
        for (x, w) in &order {
            sum += w;
            if sum >= q {
                return *x;
            }
        }
        order.last().map_or(f64::NAN, |p| p.0)
    }

    /// The effective number of points, (Σw)²/Σw²: small when few carry the weight.
    pub fn effective_size(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn aim(value: f64, tolerance: f64) -> Aim {
        Aim { value, tolerance, mean_variance: 0.0 }
    }

    #[test]
    fn a_latin_hypercube_has_one_point_in_each_slice_of_each_axis() {
        let points = latin_hypercube(7, 3, 5);
        for d in 0..3 {
            let mut slices: Vec<usize> = points.iter().map(|p| (p[d] * 7.0).floor() as usize).collect();
            slices.sort();
            assert_eq!(slices, (0..7).collect::<Vec<_>>());
        }
        assert_eq!(points, latin_hypercube(7, 3, 5), "seeded");
    }

    /// On y = 30 + 20·u (a known line), the proposals move to the root of
    /// y = 37, u = 0.35, and the posterior sits there with a width set by
    /// the tolerance: ±1 in y is ±0.05 in u (1.645σ each side: 0.268..0.432).
    #[test]
    fn on_a_known_line_the_next_point_and_the_posterior_find_the_root() {
        let line = |u: f64| 30.0 + 20.0 * u;
        let aims = [aim(37.0, 1.0)];
        let mut points: Vec<Point> =
            [0.05, 0.5, 0.95, 0.75].iter().map(|&u| Point { u: vec![u], means: Some(vec![line(u)]) }).collect();
        for round in 0..4 {
            let next = Surrogate::fit(&points, &aims).unwrap().next_points(1, round);
            points.push(Point { u: next[0].clone(), means: Some(vec![line(next[0][0])]) });
        }
        let proposed: Vec<f64> = points[4..].iter().map(|p| p.u[0]).collect();
        let closest = proposed.iter().map(|u| (u - 0.35).abs()).fold(f64::INFINITY, f64::min);
        assert!(closest < 0.01, "the proposals reach the root: {proposed:?}");
        let posterior = Surrogate::fit(&points, &aims).unwrap().posterior(1, 9);
        let (mean, lo, hi) = (posterior.mean(0), posterior.quantile(0, 0.05), posterior.quantile(0, 0.95));
        assert!((mean - 0.35).abs() < 0.01, "posterior mean {mean}");
        assert!((lo - 0.268).abs() < 0.015 && (hi - 0.432).abs() < 0.015, "90 % interval {lo}..{hi}");
        assert!(posterior.effective_size() > 1000.0);
    }

    #[test]
    fn the_misfit_sums_the_squared_misses_in_tolerances() {
        assert_eq!(misfit(&[39.0, 1.0], &[aim(37.0, 1.0), aim(2.0, 0.5)]), 4.0 + 4.0);
    }

    #[test]
    fn no_point_is_proposed_next_to_one_whose_seeds_all_failed() {
        let aims = [aim(37.0, 1.0)];
        let mut points: Vec<Point> =
            [0.0, 0.2, 0.6, 1.0].iter().map(|&u| Point { u: vec![u], means: Some(vec![30.0 + 20.0 * u]) }).collect();
        points.push(Point { u: vec![0.35], means: None });
        let next = Surrogate::fit(&points, &aims).unwrap().next_points(2, 3);
        for p in &next {
            assert!((p[0] - 0.35).abs() >= FAILED_EXCLUSION, "{p:?}");
        }
        assert!((next[0][0] - next[1][0]).abs() >= MIN_SEPARATION, "a batch's second point is another one: {next:?}");
        for p in &next {
            assert!(points.iter().all(|e| (e.u[0] - p[0]).abs() >= MIN_SEPARATION), "{p:?} next to an evaluation");
        }
    }
}
