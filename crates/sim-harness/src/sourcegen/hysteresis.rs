//! Generated data of the hysteresis paper, from `scenarios/hysteresis.toml`:
//!
//! - `crates/hysteresis/src/table_i.rs`: `hysteresis::TABLE_I` (the `[[hysteresis.set]]`
//!   entries; `no_std` constants, included by `crates/hysteresis/src/model.rs`);
//! - `crates/sim-harness/src/scenarios/hysteresis/paper.rs`: the few setup values that code
//!   outside the reproduction needs as constants (the reliability and soak tests); the
//!   reproduction itself reads the file.
//!
//! Checked by `crates/sim-harness/tests/sourcegen_hysteresis.rs`.

use super::{lit, lit_array, HEADER};
use crate::scenario_file::hysteresis::{SetReference, Setup};
use crate::scenarios::hysteresis::paper_setup;
use std::fmt::Write as _;

/// Path of the generated `TABLE_I`, relative to the workspace root.
pub const TABLE_I_PATH: &str = "crates/hysteresis/src/table_i.rs";
/// Path of the generated setup constants, relative to the workspace root.
pub const PAPER_CONSTS_PATH: &str = "crates/sim-harness/src/scenarios/hysteresis/paper.rs";

fn paper() -> Result<Setup, String> {
    paper_setup()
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
pub fn generate_table_i() -> Result<String, String> {
    Ok(table_i_source(&paper()?))
}

/// `crates/sim-harness/src/scenarios/hysteresis/paper.rs` from `setup`.
pub fn paper_consts_source(setup: &Setup) -> Result<String, String> {
    let id = setup
        .identification
        .as_ref()
        .ok_or("the paper file has no [hysteresis.identification]")?;
    let ad = setup
        .adaptive
        .as_ref()
        .ok_or("the paper file has no [hysteresis.adaptive]")?;
    let periods = setup
        .stationary_periods
        .ok_or("the paper file has no hysteresis.stationary_periods")?;
    let mut o = String::from(HEADER);
    o.push_str(
        "\n//! Setup values of `scenarios/hysteresis.toml` as constants, for code that needs them at\n\
         //! compile time (the reliability and soak tests). The reproduction reads the file\n\
         //! ([`super::paper_setup`]); `tests/sourcegen_hysteresis.rs` keeps this mirror in step.\n\n",
    );
    let mut c = |doc: &str, decl: &str, value: String| {
        let _ = writeln!(o, "/// {doc}\npub const {decl} = {value};");
    };
    c(
        "Sample rate, Hz (`sample_rate_hz`).",
        "FS_HZ: f64",
        lit(setup.fs_hz),
    );
    c("Sample time, s.", "TS: f64", "1.0 / FS_HZ".into());
    c(
        "Triangle smoothing, fraction of the period per extremum (`hysteresis.triangle.blend`).",
        "BLEND_FRACTION: f64",
        lit(setup.blend),
    );
    c(
        "Periods before the stationary one (`hysteresis.stationary_periods`).",
        "STATIONARY_PERIODS: usize",
        periods.to_string(),
    );
    c(
        "Regressor filter cut-off, Hz (`hysteresis.identification.regressor_cutoff_hz`).",
        "REGRESSOR_FC_HZ: f64",
        lit(id.regressor_cutoff_hz),
    );
    c(
        "Forgetting factor of the identification runs, 1/s (`hysteresis.identification.lambda`).",
        "ID_LAMBDA: f64",
        lit(id.lambda),
    );
    c(
        "Generic start `(α, β, γ)` (`hysteresis.identification.theta0`).",
        "ID_THETA0: [f64; 3]",
        lit_array(&id.theta0),
    );
    c(
        "`P(0)` diagonal (`hysteresis.identification.p0`).",
        "ID_P0: [f64; 3]",
        lit_array(&id.p0),
    );
    c(
        "Forgetting factor of the adaptive loop, 1/s (`hysteresis.adaptive.lambda`).",
        "ADAPTIVE_LAMBDA: f64",
        lit(ad.lambda),
    );
    Ok(o)
}

/// The setup constants from the paper file.
pub fn generate_paper_consts() -> Result<String, String> {
    paper_consts_source(&paper()?)
}
