//! Generated data of the hysteresis paper, from `scenarios/hysteresis.toml`:
//! `crates/hysteresis/src/table_i.rs`, `hysteresis::TABLE_I` (the `[[hysteresis.set]]`
//! entries; `no_std` constants, included by `crates/hysteresis/src/model.rs`). Everything else
//! (the reproduction, the reliability and soak tests) reads the file
//! ([`crate::hysteresis::paper_setup`]).
//!
//! Checked by `crates/nanoservo-cli/tests/it/sourcegen_hysteresis.rs`.

use super::{lit, lit_array, SourcegenError, HEADER};
use crate::hysteresis::paper_setup;
use sim_harness::scenario_file::hysteresis::{SetReference, Setup};
use std::fmt::Write as _;

/// Path of the generated `TABLE_I`, relative to the workspace root.
pub const TABLE_I_PATH: &str = "crates/hysteresis/src/table_i.rs";

fn paper() -> Result<Setup, SourcegenError> {
    Ok(paper_setup()?)
}

/// A Rust string literal.
fn str_lit(s: &str) -> String {
    format!("{s:?}")
}

/// `crates/hysteresis/src/table_i.rs` from the sets of `setup`.
pub fn table_i_source(setup: &Setup) -> String {
    let mut o = String::from(HEADER);
    let _ = writeln!(
        o,
        "\n/// Table I of the hysteresis paper, in the printed order: the `[[hysteresis.set]]` \
         entries\n/// of `scenarios/hysteresis.toml` (α in 1/V, β in µm/V, γ in µm/V², K in µm/V).\n\
         pub const TABLE_I: [TableISet; {}] = [",
        setup.sets.len()
    );
    for s in &setup.sets {
        let (amp, freq) = match s.reference {
            SetReference::Triangle {
                amplitude_um,
                frequency_hz,
            } => (amplitude_um, format!("Some({})", lit(frequency_hz))),
            SetReference::Prbs => (
                setup.prbs.as_ref().map_or(f64::NAN, |p| p.amplitude_um),
                "None".to_string(),
            ),
        };
        let _ = writeln!(
            o,
            "    TableISet {{\n        name: {},\n        amplitude_um: {},\n        \
             frequency_hz: {freq},\n        theta: {},\n        k: {},\n    }},",
            str_lit(&s.name),
            lit(amp),
            lit_array(&s.params.theta()),
            lit(s.k)
        );
    }
    o.push_str("];\n");
    o
}

/// `hysteresis::TABLE_I` from the paper file.
pub fn generate_table_i() -> Result<String, SourcegenError> {
    Ok(table_i_source(&paper()?))
}
