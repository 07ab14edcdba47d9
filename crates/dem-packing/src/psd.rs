//! Grain size distributions and sampling by mass.
//!
//! A distribution is defined by its *mass* distribution where that is how
//! it is given (discrete mass fractions, log-uniform by mass, a sieve curve
//! of percent passing by mass), and by its number distribution otherwise
//! (one size, uniform by number in a range, discrete number fractions). The
//! number density used for sampling follows from the mass density:
//! f_N(d) ∝ f_M(d) / d³.
//!
//! Samples are stratified, then shuffled. For the uniform distribution grain
//! i gets the number quantile (i + uᵢ)/N, uᵢ uniform in [0, 1). Discrete
//! distributions get their class counts by largest remainders. Mass curves
//! (log-uniform, sieve) are cut into bins (the sieve intervals, split into
//! pieces at most √2 wide in d); each bin gets its number of grains by
//! largest remainders, stratified sizes within it, and then its sizes are
//! pulled towards one end of the bin until the bin holds exactly its share
//! of the sample's mass. The sample's percent passing at every sieve size
//! is then the requested one (to rounding), where a purely random sample
//! of a few thousand grains misses it by several points near d_max, where
//! a few large grains carry much of the mass. Only when N is so small that
//! a bin gets no grain does the mass of that bin go elsewhere.
//!
//! A sieve curve is interpolated linearly in log d between sieve sizes (the
//! usual semi-log gradation plot), i.e. the mass between two sieves is
//! log-uniform; the log-uniform distribution is the one-interval case.

use crate::error::{PackError, Result};
use rand::seq::SliceRandom;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Whether discrete fractions are by mass or by number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Basis {
    /// Fractions of the total mass.
    Mass,
    /// Fractions of the number of grains.
    Number,
}

/// A grain size distribution (diameters in m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Psd {
    /// One size.
    Mono {
        /// Diameter, m.
        diameter_m: f64,
    },
    /// Diameters uniform by number in [d_min, d_max].
    Uniform {
        /// Smallest diameter, m.
        d_min_m: f64,
        /// Largest diameter, m.
        d_max_m: f64,
    },
    /// A few sizes with fractions by mass or by number.
    Discrete {
        /// The sizes, m.
        diameters_m: Vec<f64>,
        /// Their fractions (normalised to sum 1).
        fractions: Vec<f64>,
        /// By mass or by number.
        basis: Basis,
    },
    /// Mass uniform in log d between d_min and d_max (the `porter` preset).
    LogUniform {
        /// Smallest diameter, m.
        d_min_m: f64,
        /// Largest diameter, m.
        d_max_m: f64,
    },
    /// A sieve curve: percent passing by mass at increasing sieve sizes.
    Sieve {
        /// Sieve sizes, m, strictly increasing.
        diameters_m: Vec<f64>,
        /// Fraction passing by mass (0–1) at each size, non-decreasing, last = 1.
        passing: Vec<f64>,
    },
}

/// The paper's stated grain diameter (0.1 mm), the nominal size of `mono`.
pub const PAPER_DIAMETER_M: f64 = 1e-4;

impl Psd {
    /// The `porter` preset: mass uniform in log d between 0.07 and 0.45 mm.
    pub fn porter() -> Self {
        Psd::LogUniform { d_min_m: 0.07e-3, d_max_m: 0.45e-3 }
    }

    /// Parses a command-line description (diameters in m):
    /// `mono` (0.1 mm, the paper's size), `mono:D`, `uniform:DMIN:DMAX`
    /// (by number), `loguniform:DMIN:DMAX` (by mass), `porter`,
    /// `mass:D1=F1,D2=F2,...`, `number:D1=F1,...` and `sieve:FILE.csv`
    /// (see [`Psd::read_sieve`]).
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |reason: &str| PackError::invalid("psd", spec, reason);
        let num = |s: &str| -> Result<f64> {
            s.trim().parse::<f64>().map_err(|_| PackError::invalid("psd", spec, format!("`{s}` is not a number")))
        };
        let (kind, rest) = match spec.split_once(':') {
            Some((k, r)) => (k.trim(), Some(r)),
            None => (spec.trim(), None),
        };
        let psd = match (kind, rest) {
            ("mono", None) => Psd::Mono { diameter_m: PAPER_DIAMETER_M },
            ("mono", Some(d)) => Psd::Mono { diameter_m: num(d)? },
            ("porter", None) => Psd::porter(),
            ("uniform" | "loguniform", Some(r)) => {
                let (a, b) = r.split_once(':').ok_or_else(|| bad("expected KIND:DMIN:DMAX"))?;
                let (d_min_m, d_max_m) = (num(a)?, num(b)?);
                if kind == "uniform" {
                    Psd::Uniform { d_min_m, d_max_m }
                } else {
                    Psd::LogUniform { d_min_m, d_max_m }
                }
            }
            ("mass" | "number", Some(r)) => {
                let mut diameters_m = Vec::new();
                let mut fractions = Vec::new();
                for item in r.split(',') {
                    let (d, f) = item.split_once('=').ok_or_else(|| bad("expected D1=F1,D2=F2,..."))?;
                    diameters_m.push(num(d)?);
                    fractions.push(num(f)?);
                }
                let basis = if kind == "mass" { Basis::Mass } else { Basis::Number };
                Psd::Discrete { diameters_m, fractions, basis }
            }
            ("sieve", Some(file)) => Psd::read_sieve(Path::new(file.trim()))?,
            _ => {
                return Err(bad("expected mono, mono:D, uniform:DMIN:DMAX, loguniform:DMIN:DMAX, porter, \
                     mass:D1=F1,..., number:D1=F1,... or sieve:FILE.csv"))
            }
        };
        psd.normalized()
    }

    /// Reads a sieve curve: one `diameter,percent_passing` row per sieve.
    /// Lines starting with `#` are comments. An optional header gives the
    /// unit of the diameters: a first column named `..._mm` or `...(mm)` is
    /// in mm, `..._um` or `...(um)` in µm, otherwise m. Rows may come in any
    /// order. If the smallest sieve passes more than 0 %, a sieve at half
    /// its size passing 0 % is added (the fines are spread log-uniformly
    /// below the smallest sieve). The largest must pass 100 %.
    pub fn read_sieve(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| PackError::Io {
            path: path.display().to_string(),
            message: format!("cannot read sieve curve: {e}"),
        })?;
        Self::parse_sieve(&text, &path.display().to_string())
    }

    /// [`Psd::read_sieve`] on the text of the file (`name` for messages).
    pub fn parse_sieve(text: &str, name: &str) -> Result<Self> {
        let mut unit = 1.0;
        let mut rows = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
            if fields.len() < 2 {
                return Err(PackError::invalid(
                    format!("sieve curve {name} line {}", k + 1),
                    line,
                    "expected diameter,percent_passing",
                ));
            }
            match (fields[0].parse::<f64>(), fields[1].parse::<f64>()) {
                (Ok(d), Ok(p)) => rows.push((d, p)),
                _ if rows.is_empty() => {
                    let h = fields[0].to_lowercase();
                    unit = if h.ends_with("_mm") || h.contains("(mm)") || h.contains("[mm]") {
                        1e-3
                    } else if h.ends_with("_um") || h.contains("(um)") || h.contains("µm") {
                        1e-6
                    } else {
                        1.0
                    };
                }
                _ => {
                    return Err(PackError::invalid(
                        format!("sieve curve {name} line {}", k + 1),
                        line,
                        "expected two numbers: diameter,percent_passing",
                    ))
                }
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let diameters_m = rows.iter().map(|r| r.0 * unit).collect();
        let passing = rows.iter().map(|r| r.1 / 100.0).collect();
        Psd::Sieve { diameters_m, passing }.normalized().map_err(|e| match e {
            PackError::Invalid { value, reason, .. } => {
                PackError::Invalid { parameter: format!("sieve curve {name}"), value, reason }
            }
            e => e,
        })
    }

    /// Validates and brings to canonical form (fractions summing to 1, sieve starting at 0 %).
    pub fn normalized(self) -> Result<Self> {
        let positive = |name: &str, d: f64| {
            if d.is_finite() && d > 0.0 {
                Ok(())
            } else {
                Err(PackError::invalid(format!("psd {name}"), d, "must be a positive diameter (m)"))
            }
        };
        match self {
            Psd::Mono { diameter_m } => {
                positive("diameter", diameter_m)?;
                Ok(Psd::Mono { diameter_m })
            }
            Psd::Uniform { d_min_m, d_max_m } | Psd::LogUniform { d_min_m, d_max_m } => {
                positive("d_min", d_min_m)?;
                positive("d_max", d_max_m)?;
                if d_max_m < d_min_m {
                    return Err(PackError::invalid(
                        "psd d_max",
                        d_max_m,
                        format!("must be at least d_min = {d_min_m}"),
                    ));
                }
                Ok(match self {
                    Psd::Uniform { .. } => Psd::Uniform { d_min_m, d_max_m },
                    _ if d_max_m == d_min_m => Psd::Mono { diameter_m: d_min_m },
                    _ => Psd::LogUniform { d_min_m, d_max_m },
                })
            }
            Psd::Discrete { diameters_m, fractions, basis } => {
                if diameters_m.is_empty() || diameters_m.len() != fractions.len() {
                    return Err(PackError::invalid(
                        "psd",
                        format!("{} sizes", diameters_m.len()),
                        "needs one fraction per size",
                    ));
                }
                for &d in &diameters_m {
                    positive("diameter", d)?;
                }
                if let Some(&f) = fractions.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
                    return Err(PackError::invalid("psd fraction", f, "must be a non-negative number"));
                }
                let total: f64 = fractions.iter().sum();
                if total.is_nan() || total <= 0.0 {
                    return Err(PackError::invalid("psd fractions", total, "must not all be zero"));
                }
                Ok(Psd::Discrete { diameters_m, fractions: fractions.iter().map(|f| f / total).collect(), basis })
            }
            Psd::Sieve { mut diameters_m, mut passing } => {
                if diameters_m.len() < 2 || diameters_m.len() != passing.len() {
                    return Err(PackError::invalid(
                        "sieve",
                        format!("{} rows", diameters_m.len()),
                        "needs at least two sieves",
                    ));
                }
                for &d in &diameters_m {
                    positive("sieve size", d)?;
                }
                for w in diameters_m.windows(2) {
                    if w[1] <= w[0] {
                        return Err(PackError::invalid("sieve size", w[1], "sieve sizes must all differ"));
                    }
                }
                for (w, d) in passing.windows(2).zip(&diameters_m[1..]) {
                    if w[1] < w[0] {
                        return Err(PackError::invalid(
                            format!("percent passing at {d} m"),
                            100.0 * w[1],
                            "must not decrease with the sieve size",
                        ));
                    }
                }
                if let Some(&p) = passing.iter().find(|p| !(p.is_finite() && (0.0..=1.0 + 1e-9).contains(*p))) {
                    return Err(PackError::invalid("percent passing", 100.0 * p, "must be in [0, 100]"));
                }
                let last = *passing.last().expect("two rows");
                if (last - 1.0).abs() > 1e-6 {
                    return Err(PackError::invalid(
                        "percent passing at the largest sieve",
                        100.0 * last,
                        "must be 100",
                    ));
                }
                *passing.last_mut().expect("two rows") = 1.0;
                if passing[0] > 0.0 {
                    diameters_m.insert(0, 0.5 * diameters_m[0]);
                    passing.insert(0, 0.0);
                }
                // Leading sieves passing 0 % beyond the first hold no grain.
                while passing.len() > 2 && passing[1] == 0.0 {
                    diameters_m.remove(0);
                    passing.remove(0);
                }
                Ok(Psd::Sieve { diameters_m, passing })
            }
        }
    }

    /// Short description, e.g. `loguniform:7e-5:4.5e-4`.
    pub fn label(&self) -> String {
        match self {
            Psd::Mono { diameter_m } => format!("mono:{diameter_m:e}"),
            Psd::Uniform { d_min_m, d_max_m } => format!("uniform:{d_min_m:e}:{d_max_m:e}"),
            Psd::LogUniform { d_min_m, d_max_m } => format!("loguniform:{d_min_m:e}:{d_max_m:e}"),
            Psd::Discrete { diameters_m, fractions, basis } => {
                let kind = if *basis == Basis::Mass { "mass" } else { "number" };
                let items: Vec<String> = diameters_m.iter().zip(fractions).map(|(d, f)| format!("{d:e}={f}")).collect();
                format!("{kind}:{}", items.join(","))
            }
            Psd::Sieve { diameters_m, .. } => format!("sieve ({} sizes)", diameters_m.len()),
        }
    }

    /// Smallest and largest diameter, m.
    pub fn range_m(&self) -> (f64, f64) {
        match self {
            Psd::Mono { diameter_m } => (*diameter_m, *diameter_m),
            Psd::Uniform { d_min_m, d_max_m } | Psd::LogUniform { d_min_m, d_max_m } => (*d_min_m, *d_max_m),
            Psd::Discrete { diameters_m, fractions, .. } => {
                let used = diameters_m.iter().zip(fractions).filter(|(_, f)| **f > 0.0).map(|(d, _)| *d);
                used.clone().fold((f64::INFINITY, 0.0), |(a, b), d| (a.min(d), b.max(d)))
            }
            Psd::Sieve { diameters_m, .. } => (diameters_m[0], *diameters_m.last().expect("two sieves")),
        }
    }

    /// The requested fraction of the mass in grains of diameter ≤ `d` (0–1).
    pub fn mass_passing(&self, d: f64) -> f64 {
        match self {
            Psd::Mono { diameter_m } => f64::from(d >= *diameter_m),
            Psd::Uniform { d_min_m: a, d_max_m: b } => {
                if a == b {
                    f64::from(d >= *a)
                } else {
                    let dc = d.clamp(*a, *b);
                    (dc.powi(4) - a.powi(4)) / (b.powi(4) - a.powi(4))
                }
            }
            Psd::Discrete { .. } => {
                let (ds, mass) = self.discrete_mass_fractions();
                ds.iter().zip(&mass).filter(|(di, _)| **di <= d).map(|(_, m)| m).sum()
            }
            Psd::LogUniform { .. } | Psd::Sieve { .. } => {
                let (x, p) = self.log_linear();
                let lx = d.ln();
                if lx <= x[0] {
                    return 0.0;
                }
                for k in 0..x.len() - 1 {
                    if lx <= x[k + 1] {
                        return p[k] + (p[k + 1] - p[k]) * (lx - x[k]) / (x[k + 1] - x[k]);
                    }
                }
                1.0
            }
        }
    }

    /// Mean of d³ over the number distribution, m³ (grain volume = π/6 · this).
    pub fn mean_cube_m3(&self) -> f64 {
        match self {
            Psd::Mono { diameter_m } => diameter_m.powi(3),
            Psd::Uniform { d_min_m: a, d_max_m: b } => {
                if a == b {
                    a.powi(3)
                } else {
                    (b.powi(4) - a.powi(4)) / (4.0 * (b - a))
                }
            }
            Psd::Discrete { .. } => {
                let (ds, n) = self.discrete_number_fractions();
                ds.iter().zip(&n).map(|(d, f)| f * d.powi(3)).sum()
            }
            Psd::LogUniform { .. } | Psd::Sieve { .. } => {
                // Unit mass (in d³ units) over the total number weight.
                let (_, weights, d_ref) = self.number_weights();
                d_ref.powi(3) / weights.iter().sum::<f64>()
            }
        }
    }

    /// Sizes and mass fractions of a discrete distribution.
    fn discrete_mass_fractions(&self) -> (Vec<f64>, Vec<f64>) {
        let Psd::Discrete { diameters_m, fractions, basis } = self else { unreachable!("discrete only") };
        let mass: Vec<f64> = match basis {
            Basis::Mass => fractions.clone(),
            Basis::Number => {
                let m: Vec<f64> = diameters_m.iter().zip(fractions).map(|(d, f)| f * d.powi(3)).collect();
                let t: f64 = m.iter().sum();
                m.iter().map(|x| x / t).collect()
            }
        };
        (diameters_m.clone(), mass)
    }

    /// Sizes and number fractions of a discrete distribution.
    fn discrete_number_fractions(&self) -> (Vec<f64>, Vec<f64>) {
        let Psd::Discrete { diameters_m, fractions, basis } = self else { unreachable!("discrete only") };
        let n: Vec<f64> = match basis {
            Basis::Number => fractions.clone(),
            Basis::Mass => {
                let n: Vec<f64> = diameters_m.iter().zip(fractions).map(|(d, f)| f / d.powi(3)).collect();
                let t: f64 = n.iter().sum();
                n.iter().map(|x| x / t).collect()
            }
        };
        (diameters_m.clone(), n)
    }

    /// Knots (ln d, mass passing) of a log-linear mass curve.
    fn log_linear(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            Psd::LogUniform { d_min_m, d_max_m } => (vec![d_min_m.ln(), d_max_m.ln()], vec![0.0, 1.0]),
            Psd::Sieve { diameters_m, passing } => (diameters_m.iter().map(|d| d.ln()).collect(), passing.clone()),
            _ => unreachable!("log-linear curves only"),
        }
    }

    /// Number weight of each interval of a log-linear mass curve, with sizes
    /// relative to d_ref = d_max: interval k holds mass ΔP_k spread uniformly
    /// in ξ = ln(d/d_ref) over [ξ_k, ξ_k+1], so its number weight is
    /// c_k ∫ e^{−3ξ} dξ with c_k = ΔP_k / (ξ_k+1 − ξ_k).
    fn number_weights(&self) -> (Vec<f64>, Vec<f64>, f64) {
        let (x, p) = self.log_linear();
        let x_ref = *x.last().expect("two knots");
        let xi: Vec<f64> = x.iter().map(|v| v - x_ref).collect();
        let weights = (0..xi.len() - 1)
            .map(|k| {
                let c = (p[k + 1] - p[k]) / (xi[k + 1] - xi[k]);
                c * ((-3.0 * xi[k]).exp() - (-3.0 * xi[k + 1]).exp()) / 3.0
            })
            .collect();
        (xi, weights, x_ref.exp())
    }

    /// The diameter at number quantile `u` ∈ [0, 1] (continuous distributions).
    pub fn number_quantile(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Psd::Mono { diameter_m } => *diameter_m,
            Psd::Uniform { d_min_m, d_max_m } => d_min_m + u * (d_max_m - d_min_m),
            Psd::Discrete { .. } => {
                let (ds, n) = self.discrete_number_fractions();
                let mut order: Vec<usize> = (0..ds.len()).collect();
                order.sort_by(|&a, &b| ds[a].total_cmp(&ds[b]));
                let mut cum = 0.0;
                for &k in &order {
                    cum += n[k];
                    if u <= cum {
                        return ds[k];
                    }
                }
                ds[*order.last().expect("one size")]
            }
            Psd::LogUniform { .. } | Psd::Sieve { .. } => {
                let (_, p) = self.log_linear();
                let (xi, weights, d_ref) = self.number_weights();
                let total: f64 = weights.iter().sum();
                let mut target = u * total;
                let last = weights.iter().rposition(|w| *w > 0.0).unwrap_or(0);
                for k in 0..weights.len() {
                    if weights[k] <= 0.0 {
                        continue;
                    }
                    if target <= weights[k] || k == last {
                        // Solve c_k (e^{−3ξ_k} − e^{−3ξ})/3 = target for ξ.
                        let c = (p[k + 1] - p[k]) / (xi[k + 1] - xi[k]);
                        let e = ((-3.0 * xi[k]).exp() - 3.0 * target.min(weights[k]) / c).max((-3.0 * xi[k + 1]).exp());
                        return d_ref * (-e.ln() / 3.0).exp();
                    }
                    target -= weights[k];
                }
                d_ref
            }
        }
    }

    /// `n` diameters sampled from the distribution (see the module
    /// documentation), in random order, m.
    pub fn sample(&self, n: usize, rng: &mut impl RngExt) -> Vec<f64> {
        let mut d: Vec<f64> = match self {
            Psd::Mono { diameter_m } => vec![*diameter_m; n],
            Psd::Discrete { .. } => {
                let (ds, frac) = self.discrete_number_fractions();
                let counts = largest_remainder(&frac, n);
                ds.iter().zip(&counts).flat_map(|(d, &c)| std::iter::repeat_n(*d, c)).collect()
            }
            Psd::LogUniform { .. } | Psd::Sieve { .. } => self.sample_by_mass_bins(n, rng),
            Psd::Uniform { .. } => {
                (0..n).map(|i| self.number_quantile((i as f64 + rng.random_range(0.0..1.0)) / n as f64)).collect()
            }
        };
        d.shuffle(rng);
        d
    }
}

impl Psd {
    /// Bins of a log-linear mass curve (the sieve intervals, cut into pieces
    /// at most √2 wide): (ξ_lo, ξ_hi, mass fraction), ξ = ln(d/d_ref).
    fn mass_bins(&self) -> (Vec<(f64, f64, f64)>, f64) {
        let (x, p) = self.log_linear();
        let x_ref = *x.last().expect("two knots");
        let mut bins = Vec::new();
        for k in 0..x.len() - 1 {
            let (a, b) = (x[k] - x_ref, x[k + 1] - x_ref);
            let pieces = ((b - a) / (0.5 * std::f64::consts::LN_2) - 1e-9).ceil().max(1.0) as usize;
            for j in 0..pieces {
                let lo = a + (b - a) * j as f64 / pieces as f64;
                let hi = a + (b - a) * (j + 1) as f64 / pieces as f64;
                bins.push((lo, hi, (p[k + 1] - p[k]) / pieces as f64));
            }
        }
        (bins, x_ref.exp())
    }

    /// Sampling of a log-linear mass curve (see the module documentation).
    ///
    /// 1. Grains per bin by largest remainders of the number weights.
    /// 2. Mass feasibility: bin k with c_k grains can hold any mass in
    ///    [c_k·d_lo³, c_k·d_hi³], so a total mass M fits every bin's share
    ///    ΔP_k·M only if max_k c_k·d_lo³/ΔP_k ≤ min_k c_k·d_hi³/ΔP_k. While it
    ///    does not, one grain moves from the bin that has too many for its
    ///    mass to the one that has too few (this changes the number
    ///    distribution only where N is too small to represent the mass curve).
    /// 3. Stratified sizes within each bin, then each bin's sizes are pulled
    ///    towards one end (ξ → ξ_lo + Δξ·t^γ, t the position in the bin, γ by
    ///    bisection) until the bin holds exactly ΔP_k·M.
    fn sample_by_mass_bins(&self, n: usize, rng: &mut impl RngExt) -> Vec<f64> {
        let (bins, d_ref) = self.mass_bins();
        let weights: Vec<f64> = bins
            .iter()
            .map(
                |&(lo, hi, dp)| {
                    if dp > 0.0 {
                        dp / (hi - lo) * ((-3.0 * lo).exp() - (-3.0 * hi).exp()) / 3.0
                    } else {
                        0.0
                    }
                },
            )
            .collect();
        let total: f64 = weights.iter().sum();
        let mut counts = largest_remainder(&weights.iter().map(|w| w / total).collect::<Vec<_>>(), n);
        let used: Vec<usize> = (0..bins.len()).filter(|&k| bins[k].2 > 0.0).collect();
        let bounds = |counts: &[usize]| {
            let lower = |k: usize| counts[k] as f64 * (3.0 * bins[k].0).exp() / bins[k].2;
            let upper = |k: usize| counts[k] as f64 * (3.0 * bins[k].1).exp() / bins[k].2;
            let (mut lo, mut hi) = ((f64::NEG_INFINITY, 0), (f64::INFINITY, 0));
            for &k in &used {
                if lower(k) > lo.0 {
                    lo = (lower(k), k);
                }
                if upper(k) < hi.0 {
                    hi = (upper(k), k);
                }
            }
            (lo, hi)
        };
        let ratio = |counts: &[usize]| {
            let ((max_lower, _), (min_upper, _)) = bounds(counts);
            if min_upper > 0.0 {
                max_lower / min_upper
            } else {
                f64::INFINITY
            }
        };
        let mut best = (ratio(&counts), counts.clone());
        for _ in 0..n + bins.len() {
            let ((max_lower, _), (min_upper, to)) = bounds(&counts);
            if max_lower <= min_upper {
                break;
            }
            // The bin with too few grains for its share gets one from the bin
            // with the most room to spare.
            let room = |k: usize| (counts[k] as f64 - 1.0) * (3.0 * bins[k].1).exp() / bins[k].2;
            let Some(from) = used
                .iter()
                .copied()
                .filter(|&k| k != to && counts[k] >= 2)
                .max_by(|&a, &b| room(a).total_cmp(&room(b)))
            else {
                break;
            };
            counts[from] -= 1;
            counts[to] += 1;
            let q = ratio(&counts);
            if q < best.0 {
                best = (q, counts.clone());
            }
        }
        // Infeasible (N too small for the curve): the counts closest to feasible.
        let counts = best.1;
        // Stratified positions t ∈ [0, 1] within each bin (by number).
        let mut per_bin: Vec<Vec<f64>> = Vec::with_capacity(bins.len());
        for (&(lo, hi, _), &c) in bins.iter().zip(&counts) {
            let (e_lo, e_hi) = ((-3.0 * lo).exp(), (-3.0 * hi).exp());
            per_bin.push(
                (0..c)
                    .map(|j| {
                        let v = (j as f64 + rng.random_range(0.0..1.0)) / c as f64;
                        let xi = -(e_lo - v * (e_lo - e_hi)).ln() / 3.0;
                        ((xi - lo) / (hi - lo)).clamp(0.0, 1.0)
                    })
                    .collect(),
            );
        }
        let mass_of = |k: usize, gamma: f64, t: &[f64]| -> f64 {
            let (lo, hi, _) = bins[k];
            t.iter().map(|ti| (3.0 * (lo + (hi - lo) * ti.powf(gamma))).exp()).sum()
        };
        let natural: f64 = (0..bins.len()).map(|k| mass_of(k, 1.0, &per_bin[k])).sum();
        let ((max_lower, _), (min_upper, _)) = bounds(&counts);
        let total_mass =
            if max_lower <= min_upper { natural.clamp(max_lower, min_upper) } else { (max_lower * min_upper).sqrt() };
        let mut d = Vec::with_capacity(n);
        for (k, t) in per_bin.iter().enumerate() {
            let (lo, hi, dp) = bins[k];
            if t.is_empty() {
                continue;
            }
            let target = dp * total_mass;
            // The bin's mass decreases as γ grows; bisect on ln γ.
            let (mut a, mut b) = (-30.0f64, 30.0f64);
            for _ in 0..64 {
                let m = 0.5 * (a + b);
                if mass_of(k, m.exp(), t) > target {
                    a = m;
                } else {
                    b = m;
                }
            }
            let gamma = (0.5 * (a + b)).exp();
            d.extend(t.iter().map(|ti| d_ref * (lo + (hi - lo) * ti.powf(gamma)).exp()));
        }
        d
    }
}

impl Psd {
    /// Sizes at which the mass curve is checked: the sieve sizes, or nine
    /// sizes evenly spaced in log d (in d for `uniform`) over the range.
    pub fn check_sizes_m(&self) -> Vec<f64> {
        match self {
            Psd::Sieve { diameters_m, .. } => diameters_m.clone(),
            Psd::Discrete { diameters_m, .. } => diameters_m.clone(),
            Psd::Mono { diameter_m } => vec![*diameter_m],
            Psd::Uniform { d_min_m, d_max_m } => {
                (0..=8).map(|k| d_min_m + (d_max_m - d_min_m) * k as f64 / 8.0).collect()
            }
            Psd::LogUniform { d_min_m, d_max_m } => {
                (0..=8).map(|k| d_min_m * (d_max_m / d_min_m).powf(k as f64 / 8.0)).collect()
            }
        }
    }

    /// Largest difference, in percentage points, between the sample's and
    /// the requested percent passing by mass at [`Psd::check_sizes_m`].
    pub fn max_passing_error_points(&self, diameters_m: &[f64]) -> f64 {
        self.check_sizes_m()
            .iter()
            .map(|&d| {
                100.0
                    * (sample_mass_passing(diameters_m, d * (1.0 + 1e-12)) - self.mass_passing(d * (1.0 + 1e-12))).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// Integer counts summing to `n`, proportional to `fractions` (largest remainders).
pub fn largest_remainder(fractions: &[f64], n: usize) -> Vec<usize> {
    let exact: Vec<f64> = fractions.iter().map(|f| f * n as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let mut left = n.saturating_sub(counts.iter().sum());
    let mut order: Vec<usize> = (0..fractions.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())).then(a.cmp(&b)));
    for &k in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[k] += 1;
        left -= 1;
    }
    counts
}

/// Fraction of the mass of a sample of diameters in grains of diameter ≤ `d`.
pub fn sample_mass_passing(diameters: &[f64], d: f64) -> f64 {
    let total: f64 = diameters.iter().map(|x| x.powi(3)).sum();
    if total == 0.0 {
        return 0.0;
    }
    diameters.iter().filter(|x| **x <= d).map(|x| x.powi(3)).sum::<f64>() / total
}

/// Size statistics of a sample, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeStats {
    /// Smallest diameter, m.
    pub d_min_m: f64,
    /// Largest diameter, m.
    pub d_max_m: f64,
    /// Mean diameter (by number), m.
    pub d_mean_m: f64,
    /// Standard deviation of the diameter (by number), m.
    pub d_std_m: f64,
    /// Diameter at 10 % passing by mass, m.
    pub d10_m: f64,
    /// Diameter at 50 % passing by mass (median by mass), m.
    pub d50_m: f64,
    /// Diameter at 60 % passing by mass, m.
    pub d60_m: f64,
    /// Coefficient of uniformity d60/d10.
    pub uniformity: f64,
}

impl SizeStats {
    /// Statistics of these diameters (at least one).
    pub fn of(diameters: &[f64]) -> Self {
        let n = diameters.len().max(1) as f64;
        let mut d = diameters.to_vec();
        d.sort_by(f64::total_cmp);
        let mean = d.iter().sum::<f64>() / n;
        let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let total: f64 = d.iter().map(|x| x.powi(3)).sum();
        // Mass passing at the sorted sizes; the diameter at fraction q is
        // interpolated between the grains where the cumulative mass crosses it.
        let at = |q: f64| -> f64 {
            let mut cum = 0.0;
            let mut prev_d = d.first().copied().unwrap_or(0.0);
            let mut prev_cum = 0.0;
            for &x in &d {
                cum += x.powi(3) / total;
                if cum >= q {
                    if cum - prev_cum <= 0.0 || x == prev_d {
                        return x;
                    }
                    return prev_d + (x - prev_d) * ((q - prev_cum) / (cum - prev_cum)).clamp(0.0, 1.0);
                }
                prev_d = x;
                prev_cum = cum;
            }
            prev_d
        };
        let (d10, d50, d60) = (at(0.1), at(0.5), at(0.6));
        SizeStats {
            d_min_m: d.first().copied().unwrap_or(0.0),
            d_max_m: d.last().copied().unwrap_or(0.0),
            d_mean_m: mean,
            d_std_m: var.sqrt(),
            d10_m: d10,
            d50_m: d50,
            d60_m: d60,
            uniformity: if d10 > 0.0 { d60 / d10 } else { 1.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn parse_the_command_line_forms() {
        assert_eq!(Psd::parse("mono").unwrap(), Psd::Mono { diameter_m: 1e-4 });
        assert_eq!(Psd::parse("mono:0.002").unwrap(), Psd::Mono { diameter_m: 0.002 });
        assert_eq!(Psd::parse("porter").unwrap(), Psd::porter());
        assert_eq!(Psd::parse("loguniform:7e-5:4.5e-4").unwrap(), Psd::porter());
        assert!(matches!(Psd::parse("mass:0.001=1,0.002=3").unwrap(), Psd::Discrete { basis: Basis::Mass, .. }));
        let e = Psd::parse("uniform:2:1").unwrap_err().to_string();
        assert!(e.contains("d_max") && e.contains("d_min"), "{e}");
        assert!(Psd::parse("gaussian").unwrap_err().to_string().contains("psd = gaussian"));
    }

    #[test]
    fn number_quantile_inverts_the_mass_curve_of_a_log_uniform() {
        let psd = Psd::porter();
        // Number CDF of mass-log-uniform: (d_min^-3 − d^-3)/(d_min^-3 − d_max^-3).
        let (a, b) = (0.07e-3f64, 0.45e-3f64);
        for u in [0.0, 0.1, 0.5, 0.9, 0.999, 1.0] {
            let d = psd.number_quantile(u);
            let g = (a.powi(-3) - d.powi(-3)) / (a.powi(-3) - b.powi(-3));
            assert!((g - u).abs() < 1e-9, "u = {u}: {g}");
        }
        // Mean d³ = 3 ln(b/a) / (a^-3 − b^-3).
        let exact = 3.0 * (b / a).ln() / (a.powi(-3) - b.powi(-3));
        assert!((psd.mean_cube_m3() / exact - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sieve_reading_units_and_fines() {
        let psd = Psd::parse_sieve("diameter_mm,passing\n0.1,5\n1,100\n0.5,60\n", "t").unwrap();
        let Psd::Sieve { diameters_m, passing } = &psd else { panic!() };
        assert_eq!(diameters_m.len(), 4);
        assert!((diameters_m[0] - 0.05e-3).abs() < 1e-15 && passing[0] == 0.0);
        assert!((psd.mass_passing(0.5e-3) - 0.6).abs() < 1e-12);
        let err = Psd::parse_sieve("0.1,10\n0.2,5\n0.3,100\n", "t").unwrap_err().to_string();
        assert!(err.contains("must not decrease"), "{err}");
    }

    #[test]
    fn largest_remainder_sums_to_n() {
        assert_eq!(largest_remainder(&[0.5, 0.25, 0.25], 5).iter().sum::<usize>(), 5);
        assert_eq!(largest_remainder(&[1.0 / 3.0; 3], 10), vec![4, 3, 3]);
    }

    #[test]
    fn stats_of_one_size() {
        let s = SizeStats::of(&[2e-3; 10]);
        assert_eq!((s.d50_m, s.d_min_m, s.uniformity), (2e-3, 2e-3, 1.0));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = Psd::porter().sample(20000, &mut rng);
        let s = SizeStats::of(&d);
        // d50 by mass of a log-uniform: the geometric mean of the bounds.
        assert!((s.d50_m / (0.07e-3f64 * 0.45e-3).sqrt() - 1.0).abs() < 0.01, "{}", s.d50_m);
    }
}
