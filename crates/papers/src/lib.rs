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
    pub run: fn(&[Override], Option<&std::path::Path>) -> Result<ReproductionOutput, String>,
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
