//! `run` and `export` of a scenario with a `[dual_stage]` section.

use super::SectionOutput;
use crate::export::{Convention, Format};
use crate::scenario_file::dual_stage::DualStageSection;
use crate::scenario_file::{Scenario, ScenarioError};
use toml::Spanned;

fn not_yet(file: &str) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        at: None,
        message: "[dual_stage] scenarios are not implemented yet".into(),
    }
}

/// Designs, analyses and simulates a `[dual_stage]` scenario.
pub fn run(
    _s: &Scenario,
    _section: &Spanned<DualStageSection>,
    file: &str,
    _src: &str,
) -> Result<SectionOutput, ScenarioError> {
    Err(not_yet(file))
}

/// Every designed coefficient of a `[dual_stage]` scenario in `format`.
pub fn export(
    _s: &Scenario,
    _section: &Spanned<DualStageSection>,
    file: &str,
    _src: &str,
    _format: Format,
    _convention: Convention,
) -> Result<String, ScenarioError> {
    Err(not_yet(file))
}
