//! The cases by the names `dem config` and `dem calibrate` take
//! (`repose`, `ucs-jawad`, `triaxial-cemented`, …): each name's default
//! config, its run, and the figures of its `summary.json` that a
//! calibration can aim at.

use super::heap::HeapConfig;
use super::oedometer::OedometerConfig;
use super::repose::ReposeConfig;
use super::triaxial::TriaxialConfig;
use super::ucs::{UcsConfig, UcsPreset};
use super::CaseArgs;
use crate::error::CliError;
use crate::laws::{LawChoice, Laws};
use serde::Serialize;

/// A case with its preset: what one name of [`CaseName::ALL`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseName {
    /// Case 1, `dem repose`.
    Repose,
    /// Case 2, `dem heap` (at the config's triad fraction).
    Heap,
    /// Case 3, `dem ucs --case <preset>`.
    Ucs(UcsPreset),
    /// `dem triaxial`, loose or `--cemented`.
    Triaxial {
        /// Cemented as `dem ucs` does.
        cemented: bool,
    },
    /// `dem oedometer`, loose or `--cemented`.
    Oedometer {
        /// Cemented as `dem ucs` does.
        cemented: bool,
    },
}

impl CaseName {
    /// Every case, in the order `dem config` lists them.
    pub const ALL: [CaseName; 9] = [
        CaseName::Repose,
        CaseName::Heap,
        CaseName::Ucs(UcsPreset::Jawad),
        CaseName::Ucs(UcsPreset::Porter),
        CaseName::Ucs(UcsPreset::PorterSwapped),
        CaseName::Triaxial { cemented: false },
        CaseName::Triaxial { cemented: true },
        CaseName::Oedometer { cemented: false },
        CaseName::Oedometer { cemented: true },
    ];

    /// Its name: `repose`, `ucs-jawad`, `triaxial-cemented`, …
    pub fn name(self) -> &'static str {
        match self {
            CaseName::Repose => "repose",
            CaseName::Heap => "heap",
            CaseName::Ucs(UcsPreset::Jawad) => "ucs-jawad",
            CaseName::Ucs(UcsPreset::Porter) => "ucs-porter",
            CaseName::Ucs(UcsPreset::PorterSwapped) => "ucs-porter-swapped",
            CaseName::Triaxial { cemented: false } => "triaxial",
            CaseName::Triaxial { cemented: true } => "triaxial-cemented",
            CaseName::Oedometer { cemented: false } => "oedometer",
            CaseName::Oedometer { cemented: true } => "oedometer-cemented",
        }
    }

    /// The case named `name`; the refusal lists the names (`what`: who asks, e.g. `dem config`).
    pub fn parse(name: &str, what: &str) -> Result<Self, CliError> {
        CaseName::ALL.into_iter().find(|c| c.name() == name).ok_or_else(|| {
            let known: Vec<&str> = CaseName::ALL.iter().map(|c| c.name()).collect();
            CliError::Message(format!("{what} {name}: unknown case (known: {})", known.join(", ")))
        })
    }

    /// The figures of the case's `summary.json` (dotted paths into it, in
    /// SI units or degrees as named) that a calibration can aim at.
    pub fn targets(self) -> &'static [&'static str] {
        match self {
            CaseName::Repose => &["angle_of_repose_deg", "angle_left_deg", "angle_right_deg", "pile_height_m"],
            CaseName::Heap => &["slope_angle_deg", "heap_height_m", "base_radius_m", "profile_exponent", "profile_r2"],
            CaseName::Ucs(_) => &[
                "peak_stress_pa",
                "strain_at_peak",
                "initial_modulus_pa",
                "porosity",
                "bonds_initial",
                "bonds_broken_tensile",
                "bonds_broken_shear",
                "height_loss",
            ],
            CaseName::Triaxial { .. } => &[
                "friction_angle_deg",
                "cohesion_pa",
                "predicted_ucs_pa",
                "critical_envelope.friction_angle_deg",
                "critical_envelope.cohesion_pa",
                "packing_porosity",
            ],
            CaseName::Oedometer { .. } => {
                &["k0", "k0_tangent", "compression_index", "swelling_index", "initial_void_ratio"]
            }
        }
    }

    /// The case's default config with `law` as its `[law]` table, as TOML text.
    pub fn default_config_toml(self, law: LawChoice) -> Result<String, CliError> {
        use super::config::to_toml;
        match self {
            CaseName::Repose => to_toml(&ReposeConfig { law, ..ReposeConfig::default() }),
            CaseName::Heap => to_toml(&HeapConfig { law, ..HeapConfig::default() }),
            CaseName::Ucs(preset) => ucs_config_text(law, preset),
            CaseName::Triaxial { cemented: false } => to_toml(&TriaxialConfig { law, ..TriaxialConfig::default() }),
            CaseName::Triaxial { cemented: true } => to_toml(&TriaxialConfig { law, ..TriaxialConfig::cemented() }),
            CaseName::Oedometer { cemented: false } => to_toml(&OedometerConfig { law, ..OedometerConfig::default() }),
            CaseName::Oedometer { cemented: true } => to_toml(&OedometerConfig { law, ..OedometerConfig::cemented() }),
        }
    }

    /// The whole config that `args` gives the case (the defaults, its
    /// config file over them, the options), checked, as a TOML table.
    pub fn config_table(self, args: &CaseArgs) -> Result<toml::Table, CliError> {
        fn table(config: &impl Serialize) -> Result<toml::Table, CliError> {
            toml::Table::try_from(config).map_err(|e| CliError::Message(format!("config: {e}")))
        }
        match self {
            CaseName::Repose => table(&ReposeConfig::of_args(args)?),
            CaseName::Heap => table(&HeapConfig::of_args(args, None)?),
            CaseName::Ucs(preset) => table(&UcsConfig::of_args(args, preset, None, false)?),
            CaseName::Triaxial { cemented } => table(&TriaxialConfig::of_args(args, cemented, None)?),
            CaseName::Oedometer { cemented } => table(&OedometerConfig::of_args(args, cemented)?),
        }
    }

    /// Runs the case with `args`, with the laws of `laws`, on the pool of
    /// the calling thread; its outputs and `summary.json` are in `args.out`.
    pub fn run(self, laws: &Laws, args: &CaseArgs) -> Result<(), CliError> {
        match self {
            CaseName::Repose => laws.run_repose(args, ReposeConfig::of_args(args)?).map(drop),
            CaseName::Heap => laws.run_heap(args, HeapConfig::of_args(args, None)?).map(drop),
            CaseName::Ucs(preset) => laws.run_ucs(args, UcsConfig::of_args(args, preset, None, false)?).map(drop),
            CaseName::Triaxial { cemented } => {
                laws.run_triaxial(args, TriaxialConfig::of_args(args, cemented, None)?).map(drop)
            }
            CaseName::Oedometer { cemented } => {
                laws.run_oedometer(args, OedometerConfig::of_args(args, cemented)?).map(drop)
            }
        }
    }
}

/// A compression preset's config, with the optional `platen_friction`
/// (absent by default: the grains' friction) shown as a comment where it goes.
fn ucs_config_text(law: LawChoice, preset: UcsPreset) -> Result<String, CliError> {
    let text = super::config::to_toml(&UcsConfig { law, ..UcsConfig::preset(preset) })?;
    let hint = "# platen_friction = 0.0  # the platens' friction coefficient; absent: material.friction (0: smooth)\n";
    Ok(match text.find("\n[") {
        Some(end_of_top_keys) => format!("{}{hint}\n{}", &text[..end_of_top_keys], &text[end_of_top_keys + 1..]),
        None => text + hint,
    })
}
