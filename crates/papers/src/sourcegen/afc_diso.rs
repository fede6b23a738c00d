//! Generated data of the AFC-DISO paper (`diso_plant::presets::afc_diso`, afc-core's test data),
//! from its scenario file.
//!
//! `scenarios/afc_diso.toml` is the single source of the paper's setup; the two library
//! crates keep Rust constants of it (for their doc examples, unit tests, benches and the
//! firmware), written here:
//! - [`PRESETS_DATA`]: `include!`d by `crates/diso-plant/src/presets.rs` into
//!   `diso_plant::presets::afc_diso` (sample time, reference, duration, Tables 1–2, 3a/4a, 5, 6,
//!   eqs. (4)/(6));
//! - [`AFC_CORE_TEST_DATA`]: `include!`d by `crates/afc-core/src/testing/afc_diso_paper.rs`
//!   (afc-core depends on no other workspace crate; `#[cfg(test)]`): Tables 5 and 6 only.
//!
//! Table 5/6 harmonics are in Hz in the file and harmonic numbers of the reference frequency
//! in the constants: `h = f / f_ref`, checked to be an integer
//! ([`crate::afc_diso::setup::harmonic_number`]). The paper's printed results
//! (Tables 3b/4b, eq. (6) as printed) are not setup and stay hand-written in `presets.rs`.

use super::{lit, lit_array, SourcegenError, HEADER};
use crate::afc_diso::setup::{BankTable, Setup, FILE};
use std::fmt::Write as _;

/// The generated part of `diso_plant::presets::afc_diso` (workspace-relative path).
pub const PRESETS_DATA: &str = "crates/diso-plant/src/presets/afc_diso_data.rs";
/// The generated part of afc-core's test data (workspace-relative path).
pub const AFC_CORE_TEST_DATA: &str = "crates/afc-core/src/testing/afc_diso_paper_data.rs";
/// The constants afc-core's test data holds (the bank tables of its AFC unit tests).
const AFC_CORE_CONSTANTS: [&str; 4] = ["TABLE5", "LAMBDA_TABLE5", "TABLE6_LOWER", "TABLE6_UPPER"];

fn triples(xs: &[(f64, f64, f64)]) -> String {
    let mut s = String::from("[\n");
    for &(a, b, c) in xs {
        let _ = writeln!(s, "    ({}, {}, {}),", lit(a), lit(b), lit(c));
    }
    s.push(']');
    s
}

fn pairs(xs: &[(u32, f64)]) -> String {
    let mut s = String::from("[\n");
    for &(h, th) in xs {
        let _ = writeln!(s, "    ({h}, {}),", lit(th));
    }
    s.push(']');
    s
}

fn table(b: &BankTable, what: &'static str) -> Result<(Vec<(u32, f64)>, f64), SourcegenError> {
    let p = b.pairs().ok_or(SourcegenError::ThetaAuto { bank: what })?;
    let l = b
        .common_lambda()
        .ok_or(SourcegenError::LambdaPerChannel { bank: what })?;
    Ok((p, l))
}

/// Which crate a file is for (docs and the set of constants differ).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Target {
    Presets,
    AfcCore,
}

fn generate(target: Target) -> Result<String, SourcegenError> {
    let s = Setup::load(&[])?;
    let (t5, l5) = table(&s.shared_bank, "[afc] (Table 5)")?;
    let (t6l, l6l) = table(s.lower_bank()?, "lower [actuator.afc] (Table 6)")?;
    let (t6u, l6u) = table(s.upper_bank()?, "upper [actuator.afc] (Table 6)")?;
    let f_ref = lit(s.reference_hz);
    let (lo, up) = (&s.lower, &s.upper);
    let mut o = String::from(HEADER);
    let _ = writeln!(
        o,
        "// The AFC-DISO paper's setup from scenarios/{FILE}, `include!`d by {}.\n",
        match target {
            Target::Presets => "crates/diso-plant/src/presets.rs",
            Target::AfcCore => "crates/afc-core/src/testing/afc_diso_paper.rs",
        }
    );
    let presets = target == Target::Presets;
    // afc-core's unit tests read only the bank tables (its other constants went with the
    // design code to diso-plant).
    let mut item = |doc: &[String], decl: String| {
        let afc_core_reads = AFC_CORE_CONSTANTS
            .iter()
            .any(|n| decl.starts_with(&format!("pub const {n}:")));
        if presets || afc_core_reads {
            super::item(&mut o, doc, &decl);
        }
    };
    item(
        &[format!(
            "Sample time `T_s` of the DSP, s (Section III; `1 / sample_rate_hz`, {} Hz).",
            lit(s.fs_hz)
        )],
        format!("pub const TS: f64 = {};", lit(s.ts)),
    );
    if presets {
        item(
            &[
                "Frequency of the square-wave reference of Section IV, Hz; the AFC harmonics are \
               multiples of it."
                    .to_string(),
            ],
            format!("pub const REFERENCE_HZ: f64 = {f_ref};"),
        );
        item(
            &[
                "Amplitude of the square-wave reference of Section IV, µm (`r = ±amplitude`, \
               starting at `+`)."
                    .to_string(),
            ],
            format!(
                "pub const REFERENCE_AMPLITUDE_UM: f64 = {};",
                lit(s.reference_amplitude_um)
            ),
        );
        item(
            &[
                "Simulated time of the closed-loop runs of `nanoservo reproduce afc-diso`, s \
               (`duration_s`; not a paper value: the paper converges in \"about 30 s\")."
                    .to_string(),
            ],
            format!(
                "pub const DURATION_S: f64 = {};",
                lit(s.scenario.duration_s)
            ),
        );
        for (a, name, part) in [
            (&s.lower, "LOWER", "lower (coarse) piezo MF-120"),
            (&s.upper, "UPPER", "upper (fine) piezo MF-20"),
        ] {
            item(
                &[format!(
                    "Stroke of the {part}, µm (Section II; `actuator[{}].stroke`): the command \
                     limit is `±(stroke/2)/|DC gain|` (`afc_core::miso::ActuatorChain::with_stroke`).",
                    a.index
                )],
                format!(
                    "pub const {name}_STROKE_UM: f64 = {};",
                    lit(a.stroke_um.unwrap_or(f64::NAN))
                ),
            );
        }
    }
    let modes_doc = |t: &str, eq: &str, p: &str| {
        vec![format!(
            "{t} `(f_i [Hz], α_i, ζ_i)` of `{p}(s) = Σ α_i/(s² + 2ζ_i ω_i s + ω_i²)`, eq. ({eq}); \
             `ω_i = 2π·f_i`."
        )]
    };
    item(
        &modes_doc("Table 1", "1", "P_lp"),
        format!(
            "pub const LOWER_PIEZO_TABLE1: [(f64, f64, f64); {}] = {};",
            lo.modes.len(),
            triples(&lo.modes)
        ),
    );
    item(
        &modes_doc("Table 2", "2", "P_up"),
        format!(
            "pub const UPPER_PIEZO_TABLE2: [(f64, f64, f64); {}] = {};",
            up.modes.len(),
            triples(&up.modes)
        ),
    );
    let notch_doc = |t: &str, who: &str, sym: &str| {
        vec![format!(
            "{t} `(f0 [Hz], ζ_n, ζ_d)` of the {who} notches `{sym}` (ω_n = ω_d = 2π f0), in \
             cascade order."
        )]
    };
    item(
        &notch_doc("Table 3a", "lower-piezo", "N_lps,i"),
        format!(
            "pub const LOWER_NOTCHES_TABLE3A: [(f64, f64, f64); {}] = {};",
            lo.notch_specs.len(),
            triples(&lo.notch_specs)
        ),
    );
    item(
        &notch_doc("Table 4a", "upper-piezo", "N_ups,i"),
        format!(
            "pub const UPPER_NOTCHES_TABLE4A: [(f64, f64, f64); {}] = {};",
            up.notch_specs.len(),
            triples(&up.notch_specs)
        ),
    );
    let poly =
        |name: &str, v: &[f64]| format!("pub const {name}: [f64; {}] = {};", v.len(), lit_array(v));
    item(
        &[
            "Eq. (4) numerator of the lower-piezo main controller `C_mlp(z)`, ascending powers of \
           `z^-1`, as printed."
                .to_string(),
        ],
        poly("C_MLP_NUM", &lo.controller_num),
    );
    let mut den_doc = vec![
        "Eq. (4) denominator of `C_mlp(z)`, ascending powers of `z^-1`, as printed.".to_string(),
    ];
    if presets {
        den_doc.push(
            "It shares the factor `(1 − z^-1)` with [`C_MLP_NUM`] (an exact pole/zero \
             cancellation at `z = 1`)."
                .to_string(),
        );
    }
    item(&den_doc, poly("C_MLP_DEN", &lo.controller_den));
    item(
        &[
            "Eq. (6) numerator of the upper-piezo main controller `C_mup(z)`, ascending powers of \
           `z^-1`, as printed."
                .to_string(),
        ],
        poly("C_MUP_NUM", &up.controller_num),
    );
    let mut den_doc = vec![
        "Eq. (6) denominator of `C_mup(z)`, ascending powers of `z^-1`, **with our reading of a \
         typo**: the paper prints `… + 1.45 z^-2 − 0.33 z^-2` (`z^-2` twice); we read the last \
         term as `−0.33 z^-3`."
            .to_string(),
    ];
    if presets {
        den_doc.push(
            "Read literally ([`C_MUP_DEN_AS_PRINTED`]) `C_mup` has poles at `1.05 ± 0.13j` \
             (unstable)."
                .to_string(),
        );
    }
    item(&den_doc, poly("C_MUP_DEN", &up.controller_den));
    let bank_doc = |what: &str, lambda: &str| {
        vec![format!(
            "{what}: `(harmonic h of the {f_ref} Hz reference, θ [deg])`, step size \
             {}.",
            if presets {
                format!("[`{lambda}`]")
            } else {
                format!("`{lambda}` of the paper")
            }
        )]
    };
    item(
        &bank_doc(
            "Table 5 (previous scheme, one bank at the common controller input)",
            "LAMBDA_TABLE5",
        ),
        format!(
            "pub const TABLE5: [(u32, f64); {}] = {};",
            t5.len(),
            pairs(&t5)
        ),
    );
    item(
        &["Table 5 step size `λ_ai` (all channels).".to_string()],
        format!("pub const LAMBDA_TABLE5: f64 = {};", lit(l5)),
    );
    item(
        &bank_doc(
            "Table 6, lower piezo (proposed scheme)",
            "LAMBDA_TABLE6_LOWER",
        ),
        format!(
            "pub const TABLE6_LOWER: [(u32, f64); {}] = {};",
            t6l.len(),
            pairs(&t6l)
        ),
    );
    item(
        &["Table 6 lower step size `λ_ali`.".to_string()],
        format!("pub const LAMBDA_TABLE6_LOWER: f64 = {};", lit(l6l)),
    );
    item(
        &bank_doc(
            "Table 6, upper piezo (proposed scheme)",
            "LAMBDA_TABLE6_UPPER",
        ),
        format!(
            "pub const TABLE6_UPPER: [(u32, f64); {}] = {};",
            t6u.len(),
            pairs(&t6u)
        ),
    );
    item(
        &["Table 6 upper step size `λ_aui`.".to_string()],
        format!("pub const LAMBDA_TABLE6_UPPER: f64 = {};", lit(l6u)),
    );
    // one trailing newline
    while o.ends_with("\n\n") {
        o.pop();
    }
    Ok(o)
}

/// The text of [`PRESETS_DATA`].
pub fn generate_presets_data() -> Result<String, SourcegenError> {
    generate(Target::Presets)
}

/// The text of [`AFC_CORE_TEST_DATA`].
pub fn generate_afc_core_test_data() -> Result<String, SourcegenError> {
    generate(Target::AfcCore)
}

/// Every generated file of this paper: `(workspace-relative path, text)`.
pub fn generated_files() -> Result<Vec<(&'static str, String)>, SourcegenError> {
    Ok(vec![
        (PRESETS_DATA, generate_presets_data()?),
        (AFC_CORE_TEST_DATA, generate_afc_core_test_data()?),
    ])
}
