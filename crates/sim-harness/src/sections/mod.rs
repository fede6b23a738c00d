//! `nanoservo run` and `nanoservo export` for scenario files that describe their stage with a
//! paper section (`[hysteresis]`, `[dual_stage]`, `[coupled]`) instead of `[[actuator]]`.
//!
//! Each section has one module with its `run` and its `export` (its stage's design and
//! simulation are in [`crate::stages`], shared with the paper reproductions); [`export_file`]
//! is `nanoservo export FILE` for every kind of stage.

pub mod coupled;
pub mod dual_stage;
pub mod hysteresis;

use crate::export::{Convention, Format};
use crate::scenario_file::{unlocated, Scenario, ScenarioError};
use std::path::Path;

/// What `run` produced for a section scenario.
#[derive(Clone, Debug)]
pub struct SectionOutput {
    /// `--json` output.
    pub json: serde_json::Value,
    /// The human-readable summary.
    pub text: String,
    /// Files for `--out DIR` (name, bytes): figures, CSV traces, `report.json`; the command
    /// line writes them.
    pub files: Vec<(String, Vec<u8>)>,
}

fn sections_present(s: &Scenario) -> usize {
    usize::from(s.hysteresis.is_some())
        + usize::from(s.dual_stage.is_some())
        + usize::from(s.coupled.is_some())
        + usize::from(s.actuator.is_some())
}

fn one_stage(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    if sections_present(s) > 1 {
        return Err(ScenarioError {
            file: file.to_string(),
            at: None,
            message: "expected one stage description: [[actuator]], [hysteresis], [dual_stage] \
                      or [coupled], not several"
                .into(),
        });
    }
    Ok(())
}

/// `run` for a section scenario; `None` when the file uses `[[actuator]]` (or nothing).
pub fn run(s: &Scenario, file: &str, src: &str) -> Option<Result<SectionOutput, ScenarioError>> {
    if let Err(e) = one_stage(s, file) {
        return Some(Err(e));
    }
    if let Some(h) = &s.hysteresis {
        return Some(hysteresis::run(s, h, file, src));
    }
    if let Some(d) = &s.dual_stage {
        return Some(dual_stage::run(s, d, file, src));
    }
    if let Some(c) = &s.coupled {
        return Some(coupled::run(s, c, file, src));
    }
    None
}

/// `export` for a section scenario; `None` when the file uses `[[actuator]]` (or nothing).
pub fn export(
    s: &Scenario,
    file: &str,
    src: &str,
    format: Format,
    convention: Convention,
) -> Option<Result<String, ScenarioError>> {
    if let Err(e) = one_stage(s, file) {
        return Some(Err(e));
    }
    if let Some(h) = &s.hysteresis {
        return Some(hysteresis::export(s, h, file, src, format, convention));
    }
    if let Some(d) = &s.dual_stage {
        return Some(dual_stage::export(s, d, file, src, format, convention));
    }
    if let Some(c) = &s.coupled {
        return Some(coupled::export(s, c, file, src, format, convention));
    }
    None
}

/// `nanoservo export FILE` (no `--set`): parses and designs `path`, then renders the export —
/// the section's own ([`export`]) or, for `[[actuator]]` stages, the design of
/// [`crate::run::design`] through [`crate::export::render`].
pub fn export_file(path: &Path, format: Format, c: Convention) -> Result<String, ScenarioError> {
    let (s, src) = crate::scenario_file::parse_file(path)?;
    let file = path.display().to_string();
    if let Some(r) = export(&s, &file, &src, format, c) {
        return r;
    }
    let d = crate::run::design(&s, &file, &src)?;
    let name = if s.name.is_empty() {
        path.file_stem()
            .map_or("scenario".into(), |x| x.to_string_lossy().into_owned())
    } else {
        s.name.clone()
    };
    crate::export::render(&crate::export::Exported::from_design(&d), &name, format, c)
        .map_err(|e| unlocated(&file, e.to_string()))
}
