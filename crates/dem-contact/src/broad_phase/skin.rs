//! Verlet-skin bookkeeping: when must the pair list be rebuilt?

use crate::math::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Remembers the positions at the last pair-list rebuild and says when some
/// particle has moved more than half the skin since then.
///
/// Use it with `find_pairs(.., margin_m = skin_m(), ..)`: a list found with
/// margin = skin remains a superset of the touching pairs until a particle
/// has moved skin / 2 (two particles then approach by at most the skin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkinTracker {
    /// Skin thickness (m).
    skin_m: f64,
    /// Positions (m) at the last rebuild; `None` before the first one.
    reference: Option<Vec<Vec3>>,
}

impl SkinTracker {
    /// A tracker for a skin of `skin_m` (m); NaN or negative becomes 0 (a
    /// rebuild at any motion). It needs a rebuild until [`Self::record`].
    pub fn new(skin_m: f64) -> Self {
        Self { skin_m: if skin_m > 0.0 { skin_m } else { 0.0 }, reference: None }
    }

    /// Skin thickness (m).
    pub fn skin_m(&self) -> f64 {
        self.skin_m
    }

    /// True when never recorded, when the particle count changed, or when
    /// an active particle has moved more than `skin / 2` (m) since
    /// [`Self::record`]. A particle beyond `active.len()` counts as active.
    /// A position that became finite or non-finite counts as a move (it
    /// enters or leaves the broad phase); one that stayed non-finite does not.
    pub fn needs_rebuild(&self, positions: &[Vec3], active: &[bool]) -> bool {
        let Some(reference) = &self.reference else {
            return true;
        };
        if reference.len() != positions.len() {
            return true;
        }
        let half = 0.5 * self.skin_m;
        let limit2 = half * half;
        let moved = |i: usize, p: &Vec3, p0: &Vec3| {
            if !active.get(i).copied().unwrap_or(true) {
                return false;
            }
            match (is_finite(p), is_finite(p0)) {
                (true, true) => (p - p0).norm_squared() > limit2,
                (false, false) => false,
                _ => true,
            }
        };
        // In chunks: rayon's `any` checks a shared flag between items.
        const CHUNK: usize = 1024;
        let chunks = positions.par_chunks(CHUNK).zip(reference.par_chunks(CHUNK));
        chunks
            .enumerate()
            .any(|(c, (ps, p0s))| ps.iter().zip(p0s).enumerate().any(|(k, (p, p0))| moved(c * CHUNK + k, p, p0)))
    }

    /// Remembers `positions` (m) as the reference; call right after a
    /// rebuild.
    pub fn record(&mut self, positions: &[Vec3]) {
        match &mut self.reference {
            Some(reference) => {
                reference.clear();
                reference.extend_from_slice(positions);
            }
            None => self.reference = Some(positions.to_vec()),
        }
    }
}

fn is_finite(p: &Vec3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triggers_exactly_past_half_skin() {
        // All values below are exact in binary floating point.
        let mut t = SkinTracker::new(10.0);
        let p0 = vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.0, 0.0)];
        let active = [true, true];
        assert!(t.needs_rebuild(&p0, &active), "never built");
        t.record(&p0);
        assert!(!t.needs_rebuild(&p0, &active));

        let mut p = p0.clone();
        p[1].x += 5.0; // exactly skin / 2
        assert!(!t.needs_rebuild(&p, &active));
        p[1].x = f64::from_bits(p[1].x.to_bits() + 1); // one ulp further
        assert!(t.needs_rebuild(&p, &active));
        // Inactive particles are ignored.
        assert!(!t.needs_rebuild(&p, &[true, false]));

        // Diagonal move of length exactly 5 (3-4-5), then slightly more.
        let mut q = p0.clone();
        q[0] += Vec3::new(3.0, -4.0, 0.0);
        assert!(!t.needs_rebuild(&q, &active));
        q[0].z += 1e-3;
        assert!(t.needs_rebuild(&q, &active));

        // After a new record the reference moves.
        t.record(&q);
        assert!(!t.needs_rebuild(&q, &active));
        assert_eq!(t.skin_m(), 10.0);
    }

    #[test]
    fn count_change_and_nan() {
        let mut t = SkinTracker::new(1e-3);
        let p0 = vec![Vec3::zeros(); 3];
        t.record(&p0);
        assert!(t.needs_rebuild(&p0[..2], &[true; 2]), "count changed");
        let mut p = p0.clone();
        p[2].y = f64::NAN;
        assert!(t.needs_rebuild(&p, &[true; 3]), "became NaN");
        t.record(&p);
        assert!(!t.needs_rebuild(&p, &[true; 3]), "stayed NaN");
        assert_eq!(SkinTracker::new(f64::NAN).skin_m(), 0.0);
        assert_eq!(SkinTracker::new(-1.0).skin_m(), 0.0);
    }

    #[test]
    fn is_serializable() {
        fn check<T: Serialize + serde::de::DeserializeOwned>() {}
        check::<SkinTracker>();
    }
}
