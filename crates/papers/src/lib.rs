//! The four papers, reproduced: one module per paper, the registry that `reproduce all` runs,
//! the papers' scenario files ([`paper_files`]) and the generator of the library crates' paper
//! constants ([`sourcegen`], run by the `sourcegen` binary of this crate).
//!
//! A reproduction reads its paper file through the same parser and design code as
//! `nanoservo run` (the `sim-harness` and `scenario-file` crates below this one) and keeps only
//! what is the paper's: its setup (the file) and its printed numbers (`PAPER_*`).
//!
//! To add a reproduction: write `src/<paper>.rs` with a function returning a plain
//! `Serialize` struct and a table renderer, and add one [`Reproduction`] to [`REGISTRY`].
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod afc_diso;
pub mod dcf;
pub mod hysteresis;
pub mod miic;
pub mod paper_files;
pub mod sourcegen;

use afc_diso::setup::FILE as AFC_DISO_FILE;
use report::staging::OutputError;
use sim_harness::scenario_file::ScenarioError;
use sim_harness::sections::dual_stage::DualStageError;
use sim_harness::stages::StageError;

/// Why a reproduction failed: its paper file (with any `--set`) is invalid, a design or
/// simulation step refused, or the file lacks what the reproduction reads.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproductionError {
    /// The paper's file, or an override of it, is invalid (parse, schema or design error,
    /// located at its line): the user's mistake, as for `nanoservo run FILE`.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A plant model, discretization or closed-loop state space.
    #[error(transparent)]
    Plant(#[from] diso_plant::PlantError),
    /// A stage's design or simulation ([`sim_harness::stages`]).
    #[error(transparent)]
    Stage(#[from] StageError),
    /// The dual stage's analysis or simulation.
    #[error(transparent)]
    DualStage(#[from] DualStageError),
    /// A DCF design variant (Fig. 4's η, β).
    #[error(transparent)]
    Dcf(#[from] ::dcf::design::DcfError),
    /// The run-time MISO controller refused a scheme's parts.
    #[error("{0}")]
    Miso(afc_core::miso::MisoError),
    /// An AFC bank could not be (re)designed.
    #[error("{0}")]
    Afc(afc_core::AfcError),
    /// Coleman-Hodgdon parameters out of range.
    #[error("{0}")]
    ChParams(::hysteresis::ChParamError),
    /// The RLS gain estimator refused its settings.
    #[error("{0}")]
    Rls(::hysteresis::RlsError),
    /// The adaptive compensator refused its parts.
    #[error("{0}")]
    Adaptive(::hysteresis::AdaptiveError),
    /// A figure or trace could not be written (`--out DIR`).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The report could not be serialized.
    #[error("JSON serialization failed: {0}")]
    Json(#[from] serde_json::Error),
    /// The AFC-DISO file lacks a table the reproduction reads (`[reference]`, …).
    #[error("{file}: no {0}", file = AFC_DISO_FILE)]
    AfcDisoMissing(&'static str),
    /// The AFC-DISO file has no `[[actuator]]` of this name.
    #[error("{file}: no [[actuator]] named `{0}`", file = AFC_DISO_FILE)]
    NoActuatorNamed(String),
    /// An AFC-DISO actuator's plant is not given by modes.
    #[error("{file}: `{0}`: expected a modal plant", file = AFC_DISO_FILE)]
    NotModal(String),
    /// An AFC-DISO actuator has no `[actuator.controller]`.
    #[error("{file}: `{0}` has no controller", file = AFC_DISO_FILE)]
    NoController(String),
    /// An AFC-DISO notch is given by coefficients, not by `f0_hz`, `zeta_num`, `zeta_den`.
    #[error("{file}: `{0}`: notches must be given as f0_hz, zeta_num, zeta_den", file = AFC_DISO_FILE)]
    NotchForm(String),
    /// The AFC-DISO reference is not a square wave.
    #[error("{file}: the reproduction needs a square-wave reference", file = AFC_DISO_FILE)]
    NotSquareWave,
    /// The sample rate is not an integer multiple of the reference frequency.
    #[error("{file}: fs / reference frequency is not an integer", file = AFC_DISO_FILE)]
    PeriodNotInteger,
    /// An actuator of the setup has no design.
    #[error("{file}: actuator `{0}` not designed", file = AFC_DISO_FILE)]
    NotDesigned(String),
    /// An AFC-DISO actuator has no `[actuator.afc]` bank (Table 6).
    #[error("{file}: `{0}` has no [actuator.afc] bank", file = AFC_DISO_FILE)]
    NoBank(String),
    /// A bank gives another number of λ than of harmonics.
    #[error("afc: {given} λ values for {harmonics} harmonics")]
    LambdaCount {
        /// λ values given.
        given: usize,
        /// Harmonics of the bank.
        harmonics: usize,
    },
    /// A bank gives another number of θ than of harmonics.
    #[error("afc: {given} θ values for {harmonics} harmonics")]
    ThetaCount {
        /// θ values given.
        given: usize,
        /// Harmonics of the bank.
        harmonics: usize,
    },
    /// An AFC frequency that is not a harmonic of the reference.
    #[error(transparent)]
    NotAHarmonic(#[from] afc_diso::setup::NotAHarmonic),
    /// An actuator has another number of notches than the paper prints.
    #[error("`{name}` has {in_file} notches in the file, the paper prints {printed}")]
    NotchCount {
        /// The actuator.
        name: String,
        /// Notches in the file.
        in_file: usize,
        /// Notches in the paper's table.
        printed: usize,
    },
    /// The AFC-DISO controller does not have two actuator chains.
    #[error("the AFC-DISO file must have two actuators")]
    NotTwoActuators,
    /// A chain of the AFC-DISO controller is missing.
    #[error("missing chain")]
    MissingChain,
    /// A simulated trace a figure needs is missing.
    #[error("missing trace {0}")]
    MissingTrace(String),
    /// The DCF file lacks a section the reproduction reads.
    #[error("scenarios/{file}: expected {0}", file = dcf::PAPER_FILE)]
    DcfExpected(&'static str),
    /// The hysteresis file has no parameter set of this name.
    #[error("the scenario has no set named `{0}`")]
    NoSetNamed(String),
    /// A set's closed-form stationary gain does not exist.
    #[error("no closed-form gain")]
    NoClosedFormGain,
    /// `figure_sets` names a set past the file's sets.
    #[error("figure set out of range")]
    FigureSetOutOfRange,
}

/// `From` for the run-time crates' error types (they implement `Display` but not
/// `std::error::Error`, so `#[from]` cannot name them as a source).
macro_rules! from_displayed {
    ($($variant:ident($t:ty)),* $(,)?) => {
        $(impl From<$t> for ReproductionError {
            fn from(e: $t) -> Self {
                Self::$variant(e)
            }
        })*
    };
}
from_displayed!(
    Miso(afc_core::miso::MisoError),
    Afc(afc_core::AfcError),
    ChParams(::hysteresis::ChParamError),
    Rls(::hysteresis::RlsError),
    Adaptive(::hysteresis::AdaptiveError),
);

impl ReproductionError {
    /// Whether the error is the user's: the paper file with the `--set` overrides is invalid
    /// (`reproduce NAME --set` exits 2, as `nanoservo run FILE --set` does).
    pub fn is_scenario_error(&self) -> bool {
        matches!(self, Self::Scenario(_))
    }
}

/// One override of a paper file: a dotted path and its new value.
pub type Override = (String, toml::Value);

/// What a reproduction prints: its JSON object and its human-readable table(s).
#[derive(Clone, Debug)]
pub struct ReproductionOutput {
    /// The reproduction's JSON object (`reproduce NAME --json`, and the value under `NAME` in
    /// `reproduce all --json`).
    pub json: serde_json::Value,
    /// The human-readable report.
    pub text: String,
}

/// One registered reproduction.
#[derive(Clone, Copy, Debug)]
pub struct Reproduction {
    /// Name on the command line and key in `reproduce all --json`.
    pub name: &'static str,
    /// What it reproduces (paper, sections, tables).
    pub title: &'static str,
    /// Its paper file in `scenarios/` ([`crate::paper_files`]), the whole setup.
    pub file: &'static str,
    /// Runs it on its paper file (`scenarios/<paper>.toml`) with the given overrides (dotted
    /// paths, `reproduce NAME --set PATH=VALUE`; none = the paper's setup); with `Some(dir)` it
    /// also writes its files (figures, traces) into `dir` itself. `reproduce … --out DIR`
    /// gives it its own sub-folder, [`Reproduction::folder`].
    pub run:
        fn(&[Override], Option<&std::path::Path>) -> Result<ReproductionOutput, ReproductionError>,
}

impl Reproduction {
    /// The folder of this reproduction's files under `reproduce … --out DIR`: `DIR/NAME/`
    /// (`DIR/afc-diso/`, …). Inside it the figures are `figNN_<what>.svg` (NN: the paper's
    /// figure number, two digits) or `<what>.svg` for a figure the paper does not number; the
    /// traces are `<what>.csv`.
    pub fn folder(&self, dir: &std::path::Path) -> std::path::PathBuf {
        dir.join(self.name)
    }
}

/// Every reproduction, in the order `reproduce all` runs them.
pub const REGISTRY: &[Reproduction] = &[Reproduction {
    name: "afc-diso",
    title: "AFC-DISO paper, Sections II-V: notches, base loop, AFC closed loop (Tables 3-8, Figs. 5-14)",
    file: "afc_diso.toml",
    run: afc_diso::run,
}, Reproduction {
    name: "hysteresis",
    title: "Hysteresis paper: Coleman-Hodgdon compensation and identification at 50 kHz (Tables I-III, Figs. 3-5)",
    file: "hysteresis.toml",
    run: hysteresis::run_reproduction,
}, Reproduction {
    name: "dcf",
    title: "DCF paper: 2-DOF DCF design, PTOS switching, Table 1, Figs. 4-6, 9-10 (5 kHz)",
    file: "dcf.toml",
    run: dcf::run,
}, Reproduction {
    name: "miic",
    title: "MIIC paper: coupled 2-axis stage, DFDC + MIIC, Tables 1-3, Figs. 5-7, 9-15 (10 kHz)",
    file: "miic.toml",
    run: miic::run,
}];

/// The reproduction called `name`, if registered.
pub fn find(name: &str) -> Option<&'static Reproduction> {
    REGISTRY.iter().find(|r| r.name == name)
}
