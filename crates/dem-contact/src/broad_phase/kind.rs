//! Choice of a broad-phase implementation by name.

#[cfg(feature = "parry")]
use super::ParryBvh;
use super::{BroadPhase, CellGrid};
use std::fmt;
use std::str::FromStr;

/// The available broad phases. `Default` is the one measured fastest on the
/// benchmark of `docs/performance.md` ("Broad phase").
///
/// `ParryBvh` exists only with the crate's `parry` cargo feature (on by
/// default): code that names it does not compile without the feature, and
/// the name "parry_bvh" then parses to
/// [`ParseBroadPhaseKindError::FeatureDisabled`], which says which feature
/// to enable. The enum is `non_exhaustive`, so a `match` on it written
/// without the feature still compiles when another crate turns it on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum BroadPhaseKind {
    /// [`CellGrid`], "cell_grid".
    #[default]
    CellGrid,
    /// [`ParryBvh`], "parry_bvh" (cargo feature `parry`).
    #[cfg(feature = "parry")]
    ParryBvh,
}

/// The name of the BVH broad phase, and the cargo feature that brings it.
const PARRY_NAME: &str = "parry_bvh";
const PARRY_FEATURE: &str = "parry";

impl BroadPhaseKind {
    /// All kinds this build has, in declaration order.
    pub const ALL: &'static [BroadPhaseKind] = &[
        BroadPhaseKind::CellGrid,
        #[cfg(feature = "parry")]
        BroadPhaseKind::ParryBvh,
    ];

    /// The name used by `FromStr`/`Display` and by [`BroadPhase::name`].
    pub fn as_str(self) -> &'static str {
        match self {
            BroadPhaseKind::CellGrid => "cell_grid",
            #[cfg(feature = "parry")]
            BroadPhaseKind::ParryBvh => PARRY_NAME,
        }
    }

    /// A new broad phase of this kind, with empty buffers.
    pub fn build(self) -> Box<dyn BroadPhase> {
        match self {
            BroadPhaseKind::CellGrid => Box::new(CellGrid::new()),
            #[cfg(feature = "parry")]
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

/// The names of [`BroadPhaseKind::ALL`], quoted, comma-separated.
fn known_names() -> String {
    let quoted: Vec<String> = BroadPhaseKind::ALL.iter().map(|k| format!("{:?}", k.as_str())).collect();
    quoted.join(", ")
}

/// A string that names no [`BroadPhaseKind`] of this build.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseBroadPhaseKindError {
    /// No broad phase has this name.
    #[error("unknown broad phase {0:?} (expected one of: {names})", names = known_names())]
    Unknown(String),
    /// The broad phase exists, but this build of dem-contact was made
    /// without the cargo feature that brings it.
    #[error(
        "broad phase {name:?} needs dem-contact's cargo feature {feature:?} (on by default), \
         which this build leaves out"
    )]
    FeatureDisabled {
        /// The name parsed.
        name: &'static str,
        /// The cargo feature to enable.
        feature: &'static str,
    },
}

impl FromStr for BroadPhaseKind {
    type Err = ParseBroadPhaseKindError;

    /// Parses "cell_grid" or "parry_bvh" (surrounding whitespace ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        if let Some(kind) = Self::ALL.iter().find(|k| k.as_str() == s) {
            return Ok(*kind);
        }
        if s == PARRY_NAME {
            return Err(ParseBroadPhaseKindError::FeatureDisabled { name: PARRY_NAME, feature: PARRY_FEATURE });
        }
        Err(ParseBroadPhaseKindError::Unknown(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for &kind in BroadPhaseKind::ALL {
            assert_eq!(kind.to_string().parse::<BroadPhaseKind>(), Ok(kind));
            assert_eq!(kind.build().name(), kind.as_str());
        }
        let unknown = "octree".parse::<BroadPhaseKind>().unwrap_err();
        assert_eq!(unknown, ParseBroadPhaseKindError::Unknown("octree".into()));
        assert!(unknown.to_string().contains("\"cell_grid\""), "{unknown}");
        assert_eq!(default_broad_phase().name(), BroadPhaseKind::default().as_str());
    }

    #[cfg(feature = "parry")]
    #[test]
    fn parry_bvh_with_the_feature() {
        assert_eq!(" parry_bvh ".parse::<BroadPhaseKind>(), Ok(BroadPhaseKind::ParryBvh));
        assert_eq!(BroadPhaseKind::ALL.len(), 2);
    }

    #[cfg(not(feature = "parry"))]
    #[test]
    fn parry_bvh_without_the_feature_names_it() {
        let err = "parry_bvh".parse::<BroadPhaseKind>().unwrap_err();
        assert_eq!(err, ParseBroadPhaseKindError::FeatureDisabled { name: "parry_bvh", feature: "parry" });
        assert!(err.to_string().contains("feature \"parry\""), "{err}");
        assert_eq!(BroadPhaseKind::ALL, &[BroadPhaseKind::CellGrid]);
    }
}
