//! `run` and `export` of a scenario with a `[coupled]` section.

use super::SectionOutput;
use crate::export::{Convention, Format};
use crate::scenario_file::coupled::CoupledSection;
use crate::scenario_file::{Scenario, ScenarioError};
use toml::Spanned;

fn not_yet(file: &str) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        at: None,
        message: "[coupled] scenarios are not implemented yet".into(),
    }
}

/// Designs, analyses and simulates a `[coupled]` scenario.
pub fn run(
    _s: &Scenario,
    _section: &Spanned<CoupledSection>,
    file: &str,
    _src: &str,
) -> Result<SectionOutput, ScenarioError> {
    Err(not_yet(file))
}

/// Every designed coefficient of a `[coupled]` scenario in `format`.
pub fn export(
    _s: &Scenario,
    _section: &Spanned<CoupledSection>,
    file: &str,
    _src: &str,
    _format: Format,
    _convention: Convention,
) -> Result<String, ScenarioError> {
    Err(not_yet(file))
}
