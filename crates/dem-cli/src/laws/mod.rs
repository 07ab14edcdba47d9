//! The contact laws that scene files and case configs can name, and how a
//! law chosen by name at run time reaches the generic engine.
//!
//! Each registered law ([`RegisteredLaw::of`]) holds the scene runner and
//! the cases made for its type, so that `World<L>` stays a concrete
//! type in every run. A built-in law is one file in `dem-contact` (the law
//! and its [`NamedLaw`] impl) and one line in [`Laws::builtin`]; a law of
//! one's own crate is added with [`crate::app::Dem::law`].

pub use crate::law_choice::{CheckLaw, LawChoice, LawError, CALCITE_COLUMN, DEFAULT_KIND};

use crate::build;
use crate::cases::heap::{self, HeapConfig, HeapSummary};
use crate::cases::oedometer::{self, OedometerConfig, OedometerSummary};
use crate::cases::repose::{self, ReposeConfig, ReposeSummary};
use crate::cases::triaxial::{self, TriaxialConfig, TriaxialSummary};
use crate::cases::ucs::{self, UcsConfig, UcsSummary};
use crate::cases::CaseArgs;
use crate::cli::RunArgs;
use crate::error::CliError;
use crate::runner::RunSummary;
use crate::scene::Scene;
use dem_contact::law::{CalciteBond, CohesiveFrictional, NamedLaw, ParallelBond};
use dem_contact::Material;

/// Checks a law choice against the materials and a degree of cementation.
type CheckFn = fn(&LawChoice, &[Material], Option<f64>) -> Result<(), LawError>;

/// One law, with every run made for its type.
#[derive(Clone, Copy)]
pub struct RegisteredLaw {
    /// Its `kind`.
    pub kind: &'static str,
    check: CheckFn,
    defaults: fn() -> Result<LawChoice, String>,
    scene: fn(&Scene, &RunArgs) -> Result<RunSummary, CliError>,
    repose: fn(&CaseArgs, ReposeConfig) -> Result<ReposeSummary, CliError>,
    heap: fn(&CaseArgs, HeapConfig) -> Result<HeapSummary, CliError>,
    ucs: fn(&CaseArgs, UcsConfig) -> Result<UcsSummary, CliError>,
    triaxial: fn(&CaseArgs, TriaxialConfig) -> Result<TriaxialSummary, CliError>,
    oedometer: fn(&CaseArgs, OedometerConfig) -> Result<OedometerSummary, CliError>,
    part_ways: fn() -> Result<(), CliError>,
}

impl RegisteredLaw {
    /// The entry of law `L`.
    pub fn of<L: NamedLaw>() -> Self {
        RegisteredLaw {
            kind: L::KIND,
            check: |choice, materials, degree| law_for::<L>(choice, materials, degree).map(|_| ()),
            defaults: || {
                // The law of an empty table, as a file without [law.<kind>] gets it; no material to name.
                let empty = LawChoice { kind: L::KIND.to_string(), tables: toml::Table::new() };
                let law = empty.build::<L>(&[]).map_err(|e| {
                    let kind = L::KIND;
                    format!("this law has no default for every parameter ({e}); write its table [law.{kind}] by hand")
                })?;
                LawChoice::of(&law)
            },
            scene: |scene, args| {
                let degree = scene.cementation.as_ref().and_then(|c| c.degree);
                let law = law_for::<L>(&scene.law, &scene.materials, degree).map_err(|e| scene_law_error(scene, e))?;
                build::run_with(law, scene, args)
            },
            repose: |args, cfg| {
                let law = case_law::<L>(&cfg.law, &cfg.materials(), None, args)?;
                repose::run_with(args, cfg, law)
            },
            heap: |args, cfg| {
                let law = case_law::<L>(&cfg.law, &cfg.materials(), None, args)?;
                heap::run_with(args, cfg, law)
            },
            ucs: |args, cfg| {
                let law = case_law::<L>(&cfg.law, &cfg.materials(), cfg.cementation.degree, args)?;
                ucs::run_with(args, cfg, law)
            },
            triaxial: |args, cfg| {
                let materials = crate::cases::box_sample::cell_materials(&cfg.material);
                let law = case_law::<L>(&cfg.law, &materials, cfg.cementation_degree(), args)?;
                triaxial::run_with(args, cfg, law)
            },
            oedometer: |args, cfg| {
                let materials = crate::cases::box_sample::cell_materials(&cfg.material);
                let law = case_law::<L>(&cfg.law, &materials, cfg.cementation_degree(), args)?;
                oedometer::run_with(args, cfg, law)
            },
            part_ways: crate::ranks::part_ways::<L>,
        }
    }
}

impl RegisteredLaw {
    /// The `[law]` table of this law with its default parameters (those of
    /// an empty table), or why it has none.
    pub fn default_choice(&self) -> Result<LawChoice, String> {
        (self.defaults)()
    }
}

/// The laws a run can name.
#[derive(Clone)]
pub struct Laws {
    entries: Vec<RegisteredLaw>,
}

impl Default for Laws {
    fn default() -> Self {
        Laws::builtin()
    }
}

impl Laws {
    /// The built-in laws. A new one is one line here.
    pub fn builtin() -> Self {
        Laws { entries: Vec::new() }.with::<CohesiveFrictional>().with::<ParallelBond>().with::<CalciteBond>()
    }

    /// These laws and `L`, which replaces a law of the same kind in its place.
    pub fn with<L: NamedLaw>(mut self) -> Self {
        let entry = RegisteredLaw::of::<L>();
        match self.entries.iter_mut().find(|e| e.kind == L::KIND) {
            Some(slot) => *slot = entry,
            None => self.entries.push(entry),
        }
        self
    }

    /// The kinds, in registration order.
    pub fn kinds(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.kind).collect()
    }

    /// The law named by `choice`, or an error listing the known kinds.
    pub fn find(&self, choice: &LawChoice) -> Result<&RegisteredLaw, LawError> {
        self.entries.iter().find(|e| e.kind == choice.kind).ok_or_else(|| LawError {
            path: "law.kind".into(),
            value: Some(format!("\"{}\"", choice.kind)),
            reason: format!(
                "unknown law (known: {})",
                self.kinds().iter().map(|k| format!("\"{k}\"")).collect::<Vec<_>>().join(", ")
            ),
        })
    }

    /// Runs `scene` with the law it names.
    pub fn run_scene(&self, scene: &Scene, args: &RunArgs) -> Result<RunSummary, CliError> {
        let entry = self.find(&scene.law).map_err(|e| scene_law_error(scene, e))?;
        (entry.scene)(scene, args)
    }

    /// Runs case 1 with the law its config names.
    pub fn run_repose(&self, args: &CaseArgs, cfg: ReposeConfig) -> Result<ReposeSummary, CliError> {
        let entry = self.find(&cfg.law).map_err(|e| case_law_error(e, args))?;
        (entry.repose)(args, cfg)
    }

    /// Runs case 2 with the law its config names.
    pub fn run_heap(&self, args: &CaseArgs, cfg: HeapConfig) -> Result<HeapSummary, CliError> {
        let entry = self.find(&cfg.law).map_err(|e| case_law_error(e, args))?;
        (entry.heap)(args, cfg)
    }

    /// Runs case 3 with the law its config names.
    pub fn run_ucs(&self, args: &CaseArgs, cfg: UcsConfig) -> Result<UcsSummary, CliError> {
        let entry = self.find(&cfg.law).map_err(|e| case_law_error(e, args))?;
        (entry.ucs)(args, cfg)
    }

    /// Runs the triaxial test with the law its config names.
    pub fn run_triaxial(&self, args: &CaseArgs, cfg: TriaxialConfig) -> Result<TriaxialSummary, CliError> {
        let entry = self.find(&cfg.law).map_err(|e| case_law_error(e, args))?;
        (entry.triaxial)(args, cfg)
    }

    /// [`crate::ranks::part_ways`] with the law `choice` names: for a
    /// command that runs several cases of that law in turn (rank 0 runs
    /// them; the other ranks follow it through all of them).
    pub fn part_ways(&self, choice: &LawChoice, args: &CaseArgs) -> Result<(), CliError> {
        let entry = self.find(choice).map_err(|e| case_law_error(e, args))?;
        (entry.part_ways)()
    }

    /// Runs the oedometer test with the law its config names.
    pub fn run_oedometer(&self, args: &CaseArgs, cfg: OedometerConfig) -> Result<OedometerSummary, CliError> {
        let entry = self.find(&cfg.law).map_err(|e| case_law_error(e, args))?;
        (entry.oedometer)(args, cfg)
    }
}

/// The law `L` of `choice` ([`LawChoice::build`]), refused when a degree
/// of cementation (`cementation.degree`) is given and the law does not read
/// the grains' calcite: the one check of every run, scene or case.
fn law_for<L: NamedLaw>(choice: &LawChoice, materials: &[Material], degree: Option<f64>) -> Result<L, LawError> {
    let law = choice.build::<L>(materials)?;
    match degree {
        Some(d) if !law.user_columns().iter().any(|c| c == CALCITE_COLUMN) => Err(LawError {
            path: "cementation.degree".to_string(),
            value: Some(d.to_string()),
            reason: format!(
                "law \"{}\" does not read the grains' calcite: set [law] kind = \"calcite_bond\" (or a law of your own that reads the `{CALCITE_COLUMN}` column)",
                L::KIND
            ),
        }),
        _ => Ok(law),
    }
}

impl CheckLaw for Laws {
    fn check(&self, choice: &LawChoice, materials: &[Material], degree: Option<f64>) -> Result<(), LawError> {
        (self.find(choice)?.check)(choice, materials, degree)
    }
}

/// The law of a case config ([`law_for`]), its errors pointed at the config's line.
fn case_law<L: NamedLaw>(
    choice: &LawChoice,
    materials: &[Material],
    degree: Option<f64>,
    args: &CaseArgs,
) -> Result<L, CliError> {
    law_for::<L>(choice, materials, degree).map_err(|e| case_law_error(e, args))
}

fn case_law_error(e: LawError, args: &CaseArgs) -> CliError {
    crate::cases::config::at_line(CliError::Message(format!("config: {e}")), args.config.as_deref())
}

/// A law error of a scene built in code (a loaded scene's law was checked
/// with its line by the loader).
fn scene_law_error(scene: &Scene, e: LawError) -> CliError {
    crate::scene::SceneError::invalid(&scene.file, e.path, e.value, e.reason).into()
}
