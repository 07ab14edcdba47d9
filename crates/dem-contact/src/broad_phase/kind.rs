//! Choice of a broad-phase implementation by name.

use super::{BroadPhase, CellGrid, ParryBvh};
use std::fmt;
use std::str::FromStr;

/// The available broad phases. `Default` is the one measured fastest on the
/// benchmark of `docs/performance.md` ("Broad phase").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BroadPhaseKind {
    /// [`CellGrid`], "cell_grid".
    #[default]
    CellGrid,
    /// [`ParryBvh`], "parry_bvh".
    ParryBvh,
}

impl BroadPhaseKind {
    /// All kinds, in declaration order.
    pub const ALL: [BroadPhaseKind; 2] = [BroadPhaseKind::CellGrid, BroadPhaseKind::ParryBvh];

    /// The name used by `FromStr`/`Display` and by [`BroadPhase::name`].
    pub fn as_str(self) -> &'static str {
        match self {
            BroadPhaseKind::CellGrid => "cell_grid",
            BroadPhaseKind::ParryBvh => "parry_bvh",
        }
    }

    /// A new broad phase of this kind, with empty buffers.
    pub fn build(self) -> Box<dyn BroadPhase> {
        match self {
            BroadPhaseKind::CellGrid => Box::new(CellGrid::new()),
            BroadPhaseKind::ParryBvh => Box::new(ParryBvh::new()),
        }
    }
}

/// The broad phase of [`BroadPhaseKind::default`].
pub fn default_broad_phase() -> Box<dyn BroadPhase> {
    BroadPhaseKind::default().build()
}

impl fmt::Display for BroadPhaseKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A string that names no [`BroadPhaseKind`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown broad phase {0:?} (expected \"cell_grid\" or \"parry_bvh\")")]
pub struct ParseBroadPhaseKindError(pub String);

impl FromStr for BroadPhaseKind {
    type Err = ParseBroadPhaseKindError;

    /// Parses "cell_grid" or "parry_bvh" (surrounding whitespace ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        Self::ALL.into_iter().find(|k| k.as_str() == s).ok_or_else(|| ParseBroadPhaseKindError(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for kind in BroadPhaseKind::ALL {
            assert_eq!(kind.to_string().parse::<BroadPhaseKind>(), Ok(kind));
            assert_eq!(kind.build().name(), kind.as_str());
        }
        assert!("octree".parse::<BroadPhaseKind>().is_err());
        assert_eq!(default_broad_phase().name(), BroadPhaseKind::default().as_str());
    }
}
