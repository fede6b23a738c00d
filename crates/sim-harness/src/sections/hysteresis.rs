//! `run` and `export` of a scenario with a `[hysteresis]` section.

use super::SectionOutput;
use crate::export::{Convention, Format};
use crate::scenario_file::hysteresis::HysteresisSection;
use crate::scenario_file::{Scenario, ScenarioError};
use toml::Spanned;

fn not_yet(file: &str) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        at: None,
        message: "[hysteresis] scenarios are not implemented yet".into(),
    }
}

/// Designs, analyses and simulates a `[hysteresis]` scenario.
pub fn run(
    _s: &Scenario,
    _section: &Spanned<HysteresisSection>,
    file: &str,
    _src: &str,
) -> Result<SectionOutput, ScenarioError> {
    Err(not_yet(file))
}

/// Every designed coefficient of a `[hysteresis]` scenario in `format`.
pub fn export(
    _s: &Scenario,
    _section: &Spanned<HysteresisSection>,
    file: &str,
    _src: &str,
    _format: Format,
    _convention: Convention,
) -> Result<String, ScenarioError> {
    Err(not_yet(file))
}
