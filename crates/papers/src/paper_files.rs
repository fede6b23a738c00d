//! The papers' setups, as the scenario files in `scenarios/` (the single source of every
//! paper's plants, controllers, banks, references and durations).
//!
//! `nanoservo reproduce X` reads `scenarios/X.toml` through the same parser
//! ([`sim_harness::scenario_file::parse`]) and design code that `nanoservo run` uses. The files are
//! compiled into the binary (`include_str!`), so `reproduce` works from any directory and an
//! edited file takes effect at the next build; the paper's *reported results* (the "paper"
//! column of every table) stay in the reproductions.
//!
//! The library crates' paper constants (`diso_plant::presets`, `hysteresis::TABLE_I`, the DCF
//! design's paper gains, afc-core's test data) are generated from these files by
//! [`crate::sourcegen`]; a test fails when a generated file is out of date.

use sim_harness::scenario_file::{self as sf, overrides, Scenario, ScenarioError};
use std::path::Path;

/// One paper's scenario file.
#[derive(Clone, Copy, Debug)]
pub struct PaperFile {
    /// File name in `scenarios/`.
    pub file: &'static str,
    /// Its text.
    pub src: &'static str,
}

/// Every paper's scenario file.
pub const PAPER_FILES: &[PaperFile] = &[
    PaperFile {
        file: "afc_diso.toml",
        src: include_str!("../../../scenarios/afc_diso.toml"),
    },
    PaperFile {
        file: "dcf.toml",
        src: include_str!("../../../scenarios/dcf.toml"),
    },
    PaperFile {
        file: "hysteresis.toml",
        src: include_str!("../../../scenarios/hysteresis.toml"),
    },
    PaperFile {
        file: "miic.toml",
        src: include_str!("../../../scenarios/miic.toml"),
    },
];

/// A paper file name that is not compiled in.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no paper scenario file `scenarios/{0}`")]
pub struct UnknownPaperFile(pub String);

/// The scenario file `scenarios/{file}` (e.g. `"afc_diso.toml"`).
pub fn paper_file(file: &str) -> Result<PaperFile, UnknownPaperFile> {
    PAPER_FILES
        .iter()
        .copied()
        .find(|p| p.file == file)
        .ok_or_else(|| UnknownPaperFile(file.to_string()))
}

/// Parses `scenarios/{file}` with `overrides` applied (dotted paths, see
/// [`overrides::rewrite`]; a parse error is located in the paper's file or at the override);
/// returns the scenario and the text it was parsed from.
pub fn load(
    file: &str,
    overrides: &[(String, toml::Value)],
) -> Result<(Scenario, String), ScenarioError> {
    let p = paper_file(file).map_err(|e| ScenarioError {
        file: file.to_string(),
        at: None,
        message: e.to_string(),
    })?;
    let name = format!("scenarios/{}", p.file);
    let text = overrides::rewrite(p.src, &name, overrides, "--set")?;
    let s = sf::parse(&text.text, &name, Path::new("scenarios")).map_err(|e| text.relocate(e))?;
    Ok((s, text.text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_paper_file_parses_and_is_the_file_in_scenarios() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        for p in PAPER_FILES {
            let on_disk = std::fs::read_to_string(dir.join(p.file)).unwrap();
            assert_eq!(on_disk, p.src, "{}", p.file);
            load(p.file, &[]).unwrap();
        }
        assert!(paper_file("nope.toml").is_err());
        // every reproduction names a paper file that is compiled in
        for r in crate::REGISTRY {
            assert!(paper_file(r.file).is_ok(), "{}: {}", r.name, r.file);
        }
    }
}
