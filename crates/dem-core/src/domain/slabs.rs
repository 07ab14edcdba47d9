//! Which rank owns a sphere: slabs along one axis, cut so that each holds
//! about as many spheres as the others.

use dem_contact::Vec3;
use serde::{Deserialize, Serialize};

/// Slabs along `axis`: rank k owns the centres with `cuts[k-1] <= x < cuts[k]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Slabs {
    /// 0, 1 or 2 (x, y, z).
    pub axis: usize,
    /// The P − 1 cuts, m, ascending.
    pub cuts: Vec<f64>,
}

impl Slabs {
    /// Slabs of `ranks` ranks along `axis` with equal shares of `coordinates` (m).
    pub fn balanced(axis: usize, mut coordinates: Vec<f64>, ranks: usize) -> Slabs {
        coordinates.sort_by(f64::total_cmp);
        let n = coordinates.len();
        let cuts = (1..ranks).map(|k| if n == 0 { 0.0 } else { coordinates[(k * n / ranks).min(n - 1)] }).collect();
        Slabs { axis, cuts }
    }

    /// The rank whose slab holds centre `x`.
    pub fn owner(&self, x: &Vec3) -> usize {
        self.cuts.partition_point(|&c| c <= x[self.axis])
    }
}

/// The longest side (0, 1 or 2) of the box around `centres`, and its length, m.
pub(crate) fn longest_side<'a>(centres: impl Iterator<Item = &'a Vec3>) -> (usize, f64) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for c in centres.filter(|c| c.iter().all(|v| v.is_finite())) {
        lo = lo.inf(c);
        hi = hi.sup(c);
    }
    let side = hi - lo;
    let axis = (0..3).max_by(|&a, &b| side[a].total_cmp(&side[b])).unwrap_or(0);
    (axis, side[axis].max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_slabs_share_the_centres_equally() {
        let xs: Vec<f64> = (0..100).map(|i| (i * 37 % 100) as f64).collect();
        let slabs = Slabs::balanced(0, xs.clone(), 4);
        let mut counts = [0; 4];
        for &x in &xs {
            counts[slabs.owner(&Vec3::new(x, 0.0, 0.0))] += 1;
        }
        assert_eq!(counts, [25; 4]);
        assert_eq!(Slabs::balanced(2, xs, 1).owner(&Vec3::new(0.0, 0.0, 1e9)), 0);
    }

    #[test]
    fn the_longest_side_is_found() {
        let c = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 3.0, -2.0), Vec3::new(f64::NAN, 9.0, 9.0)];
        assert_eq!(longest_side(c.iter()), (1, 3.0));
    }
}
