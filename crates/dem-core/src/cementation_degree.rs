//! The degree of cementation as one continuous parameter: each grain's
//! calcite content (calcite volume per grain volume, dimensionless), drawn
//! around a mean with a spread and written into a user column, where a law
//! that sizes its bonds by the calcite (e.g.
//! [`dem_contact::law::CalciteBond`]) reads it when the bonds are made.
//! 0 is loose sand; a few per cent is a partly cemented, aggregated sand;
//! 10 % and more a cemented one that stands on its own.

use crate::error::CoreError;
use crate::world::World;
use dem_contact::ContactLaw;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The calcite content of the grains: its mean and its spread.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CementationDegree {
    /// Mean calcite content over the grains, in [0, 1].
    pub mean: f64,
    /// Coefficient of variation (standard deviation / mean) of the grains'
    /// contents, ≥ 0; 0: every grain has the mean. The contents are
    /// lognormal (never negative), capped at 1.
    pub spread: f64,
}

impl CementationDegree {
    /// Refuses a mean outside [0, 1] or a negative or non-finite spread.
    pub fn validate(&self) -> Result<(), CoreError> {
        if !(0.0..=1.0).contains(&self.mean) {
            return Err(CoreError::invalid("cementation degree", self.mean, "must be a calcite content in [0, 1]"));
        }
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            return Err(CoreError::invalid("cementation degree spread", self.spread, "must be a number ≥ 0"));
        }
        Ok(())
    }

    /// `count` contents drawn with `seed`: lognormal with mean `mean` and
    /// coefficient of variation `spread` (σ² = ln(1 + spread²),
    /// μ = ln(mean) − σ²/2), capped at 1; all `mean` without spread.
    pub fn draw(&self, count: usize, seed: u64) -> Vec<f64> {
        if self.spread == 0.0 || self.mean == 0.0 {
            return vec![self.mean; count];
        }
        let sigma2 = (1.0 + self.spread * self.spread).ln();
        let (mu, sigma) = (self.mean.ln() - 0.5 * sigma2, sigma2.sqrt());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..count).map(|_| (mu + sigma * standard_normal(&mut rng)).exp().min(1.0)).collect()
    }
}

/// A standard normal deviate (Box–Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // in (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl<L: ContactLaw> World<L> {
    /// Gives every sphere a calcite content drawn from `degree` with `seed`
    /// (in sphere order), in the user column `column` (made if absent), and
    /// returns the column's index. Call it before [`World::cement`].
    pub fn set_cementation_degree(
        &mut self,
        column: &str,
        degree: CementationDegree,
        seed: u64,
    ) -> Result<usize, CoreError> {
        degree.validate()?;
        let k = match self.spheres.columns.index_of(column) {
            Some(k) => k,
            None => self.add_user_column(column)?,
        };
        for (i, value) in degree.draw(self.spheres.len(), seed).into_iter().enumerate() {
            self.set_user_value(i, k, value)?;
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contents_have_the_mean_and_spread_asked_for() {
        let degree = CementationDegree { mean: 0.05, spread: 0.5 };
        let values = degree.draw(200_000, 7);
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        // Standard errors: 0.025/sqrt(2e5) = 6e-5 on the mean, about 1 % on the sd.
        assert!((mean - 0.05).abs() < 3e-4, "mean {mean}");
        assert!((sd / mean - 0.5).abs() < 0.02, "cv {}", sd / mean);
        assert!(values.iter().all(|&v| v > 0.0 && v <= 1.0));
        assert_eq!(CementationDegree { mean: 0.05, spread: 0.0 }.draw(3, 1), vec![0.05; 3]);
        assert_eq!(degree.draw(10, 3), degree.draw(10, 3));
    }

    #[test]
    fn bad_degrees_are_refused() {
        assert!(CementationDegree { mean: 1.2, spread: 0.0 }.validate().is_err());
        assert!(CementationDegree { mean: -0.1, spread: 0.0 }.validate().is_err());
        assert!(CementationDegree { mean: 0.1, spread: -1.0 }.validate().is_err());
        assert!(CementationDegree { mean: 0.1, spread: f64::NAN }.validate().is_err());
        assert!(CementationDegree { mean: 1.0, spread: 2.0 }.validate().is_ok());
    }
}
