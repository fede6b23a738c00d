//! `nanoservo export FILE.toml --format c|rust|json [--convention papers|cmsis]`: every
//! coefficient a scenario designs, for firmware. (`--format c-module`, the complete controller
//! as a C module, is [`c_module`].)
//!
//! Exported per actuator: the main controller as `gain` + second-order sections (the
//! cancellation-safe [`afc_core::Iir`] factorization of `diso_plant::iir`), the notch cascade
//! sections, the AFC bank's tick constants (its period `M` and per channel
//! `{harmonic h, λ cos θ, λ sin θ}`: what `afc_core::AfcChannel::from_period` takes) and the
//! command limit; plus the shared AFC bank. C and Rust outputs are `f32` (Cortex-M4F single
//! precision; each value is the nearest `f32` of the `f64` design, printed in the shortest
//! form that round-trips; harmonics and periods are exact up to 2^24); JSON is the `f64`
//! run-time structs themselves (`afc_core` with its `serde` feature, every value validated by
//! the constructors on the way back in), so `serde_json::from_str::<Exported>` gives back the
//! blocks the simulation ran. Every number in it is one the tick reads: an AFC channel has no
//! separate `θ` (the design's phase is the angle of the pair `(λ cos θ, λ sin θ)`, its step
//! size the pair's length), so editing the pair is editing `θ`, and nothing derived can go
//! stale.
//!
//! # Sign convention (written at the top of every output)
//! - `papers` (default): a section is `{b0, b1, b2, a1, a2}` of
//!   `H(z) = (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)`, i.e.
//!   `y = b0 x + b1 x[-1] + b2 x[-2] − a1 y[-1] − a2 y[-2]` (as in [`afc_core::Biquad`]).
//! - `cmsis`: `{b0, b1, b2, −a1, −a2}`, the layout `arm_biquad_cascade_df2T_f32` /
//!   `arm_biquad_cascade_df1_f32` expect (feedback coefficients added).
//!
//! JSON is always the papers convention (it is the run-time structs); a section is
//! `{"b": [b0, b1, b2], "a": [1, a1, a2]}`, the shape of `design notch --json` (and of scipy's
//! `sos` rows; `a0` is read back and normalized by [`afc_core::Biquad::new`]).

pub mod c_module;

use crate::design::{Design, SimBank, CONTROLLER_CAPACITY};
use afc_core::{Biquad, Iir, Saturation};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A C header (`static const float` arrays).
    C,
    /// A Rust module of `pub const` arrays.
    Rust,
    /// The run-time structs as JSON.
    Json,
}

/// Sign convention of the exported denominators (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// `{b0, b1, b2, a1, a2}`, `a` subtracted in the difference equation.
    Papers,
    /// `{b0, b1, b2, −a1, −a2}` (CMSIS-DSP).
    Cmsis,
}

/// Coefficients of `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`; serializes as
/// `{"b":[b0,b1,b2],"a":[1,a1,a2]}` (the section shape of every JSON output: `design notch`, the
/// reproductions' reports).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SectionCoefficients {
    /// numerator `[b0, b1, b2]`
    pub b: [f64; 3],
    /// denominator `[1, a1, a2]`
    pub a: [f64; 3],
}

/// One actuator's run-time coefficients.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedActuator {
    /// name from the scenario
    pub name: String,
    /// main controller `C(z)` (gain + sections)
    pub controller: Iir<f64, CONTROLLER_CAPACITY>,
    /// notch cascade sections (product), in order
    pub notches: Vec<Biquad<f64>>,
    /// per-actuator AFC bank (before-notch injection; no channels: none)
    pub afc: SimBank,
    /// command limit
    pub command_limit: Option<Saturation<f64>>,
}

/// Everything `export --format json` writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Exported {
    /// the sign convention, in words
    pub sign_convention: String,
    /// sample rate, Hz
    pub sample_rate_hz: f64,
    /// per actuator
    pub actuators: Vec<ExportedActuator>,
    /// the shared bank at the controller inputs (no channels: none)
    pub shared_afc: SimBank,
}

/// The papers' sign convention, in words.
pub const PAPERS_CONVENTION: &str = "each section {b0, b1, b2, a1, a2}: H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2), y = b0 x + b1 x[-1] + b2 x[-2] - a1 y[-1] - a2 y[-2] (papers convention); cascade output = gain * last section output";
/// CMSIS-DSP's sign convention, in words.
pub const CMSIS_CONVENTION: &str = "each section {b0, b1, b2, -a1, -a2} (CMSIS-DSP arm_biquad_cascade_df2T_f32): y = b0 x + b1 x[-1] + b2 x[-2] + A1 y[-1] + A2 y[-2] with A1 = -a1, A2 = -a2 of H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2); cascade output = gain * last section output";

impl Exported {
    /// The coefficients of a design.
    pub fn from_design(d: &Design) -> Self {
        Self {
            sign_convention: PAPERS_CONVENTION.to_string(),
            sample_rate_hz: d.fs_hz,
            actuators: d
                .actuators
                .iter()
                .map(|a| ExportedActuator {
                    name: a.name.clone(),
                    controller: a.controller,
                    notches: a.notches.sections().to_vec(),
                    afc: a.afc,
                    command_limit: a.limit,
                })
                .collect(),
            shared_afc: d.shared_afc,
        }
    }
}

/// `[A-Za-z0-9_]`, not starting with a digit.
pub fn ident(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// A section's five numbers in the convention.
pub fn section_row(b: &Biquad<f64>, c: Convention) -> [f64; 5] {
    let (bb, a) = (b.b(), b.a());
    let s = match c {
        Convention::Papers => 1.0,
        Convention::Cmsis => -1.0,
    };
    [bb[0], bb[1], bb[2], s * a[1], s * a[2]]
}

/// The shortest decimal form that round-trips through `f32`.
pub fn f32_lit(x: f64) -> String {
    let v = x as f32;
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// A bank's rows `{harmonic, λ cos θ, λ sin θ}`, one per channel.
fn afc_rows(b: &SimBank) -> Vec<Vec<f64>> {
    b.harmonics()
        .zip(b.channels_learning())
        .map(|(h, l)| vec![f64::from(h), l.lambda_cos_theta(), l.lambda_sin_theta()])
        .collect()
}

/// The bank's period as a one-row table (none for an empty bank).
fn afc_period(b: &SimBank) -> Vec<Vec<f64>> {
    if b.is_empty() {
        Vec::new()
    } else {
        vec![vec![f64::from(b.period())]]
    }
}

const AFC_COMMENT: &str = "AFC channels at harmonics of the period (the _period table, samples): each {harmonic h, lambda*cos(theta), lambda*sin(theta)}; per tick p += e*(lc*cos(h*wT*k) - ls*sin(..)), q += e*(lc*sin(..) + ls*cos(..)), u = p*cos + q*sin (eqs. 11-13, learn then output)";

/// The tables one output contains: `(identifier, rows of numbers, comment)`.
fn tables(e: &Exported, c: Convention) -> Vec<(String, Vec<Vec<f64>>, String)> {
    let mut t = Vec::new();
    for a in &e.actuators {
        let id = ident(&a.name);
        t.push((
            format!("{id}_controller_sos"),
            a.controller
                .sections()
                .iter()
                .map(|s| section_row(s, c).to_vec())
                .collect(),
            format!(
                "main controller C(z) of `{}`: sections (cascade, its gain in the first)",
                a.name
            ),
        ));
        t.push((
            format!("{id}_notch_sos"),
            a.notches
                .iter()
                .map(|s| section_row(s, c).to_vec())
                .collect(),
            "notch cascade N(z) sections (product, gain 1)".to_string(),
        ));
        t.push((
            format!("{id}_afc_period"),
            afc_period(&a.afc),
            "period of the actuator's AFC bank, samples".to_string(),
        ));
        t.push((
            format!("{id}_afc"),
            afc_rows(&a.afc),
            format!("{AFC_COMMENT}; injected after the controller, before the notches"),
        ));
        if let Some(l) = &a.command_limit {
            let (lo, hi) = l.limits();
            t.push((
                format!("{id}_command_limit"),
                vec![vec![lo, hi]],
                "command limit {min, max}".to_string(),
            ));
        }
    }
    t.push((
        "shared_afc_period".to_string(),
        afc_period(&e.shared_afc),
        "period of the shared AFC bank, samples".to_string(),
    ));
    t.push((
        "shared_afc".to_string(),
        afc_rows(&e.shared_afc),
        format!("{AFC_COMMENT}; shared bank, added to the error at every controller input"),
    ));
    t
}

/// Why an export could not be rendered or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// `--format json --convention cmsis`: the JSON is the run-time structs, always in the
    /// papers convention.
    #[error(
        "--convention cmsis applies to c and rust; JSON is the run-time structs (papers convention)"
    )]
    CmsisJson,
    /// [`render_tables`] called for JSON.
    #[error("render_tables writes c and rust; JSON is render_json")]
    TablesAsJson,
    /// The export struct could not be serialized.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// `--prefix` is not a C identifier.
    #[error(
        "--prefix '{0}' is not a C identifier (ASCII letters, digits and '_', not starting with a digit)"
    )]
    PrefixNotIdentifier(String),
    /// `--prefix` is a C/C++ keyword.
    #[error("--prefix '{0}' is a C/C++ keyword")]
    PrefixKeyword(String),
    /// The C module runs the `f32` controller; a coefficient does not fit.
    #[error(transparent)]
    NotF32(#[from] crate::design::DoesNotFitF32),
    /// A bank channel with leakage or an amplitude limit (the C module implements the plain
    /// learning step only).
    #[error(
        "{bank}: channel {channel} has leakage or an amplitude limit, which --format c-module does not implement"
    )]
    NotPlainLearning {
        /// Which bank (`the shared bank`, ``the bank of `lower` ``).
        bank: String,
        /// The channel's index in it.
        channel: usize,
    },
}

/// One exported table: `(identifier, rows of numbers, comment)`.
pub type ExportTable = (String, Vec<Vec<f64>>, String);

/// Renders the export.
pub fn render(
    e: &Exported,
    scenario: &str,
    format: Format,
    c: Convention,
) -> Result<String, ExportError> {
    if format == Format::Json {
        return render_json(e, c);
    }
    render_tables(scenario, e.sample_rate_hz, &tables(e, c), format, c)
}

/// `--format json` of any export struct: pretty JSON of the `f64` run-time structs, which are
/// always in the papers convention (`--convention cmsis` is an error).
pub fn render_json<T: Serialize>(e: &T, c: Convention) -> Result<String, ExportError> {
    if c == Convention::Cmsis {
        return Err(ExportError::CmsisJson);
    }
    Ok(serde_json::to_string_pretty(e)? + "\n")
}

/// `--format c|rust` of `tables` (a C header of `static const float` arrays or a Rust module
/// of `pub const` `f32` arrays) with the sign convention `c` and the sample rate (Hz) at the
/// top; the one C/Rust writer of every `export` (paper sections included). `Format::Json` is
/// an error here (use [`render_json`]).
pub fn render_tables(
    scenario: &str,
    sample_rate_hz: f64,
    tables: &[ExportTable],
    format: Format,
    c: Convention,
) -> Result<String, ExportError> {
    let conv = match c {
        Convention::Papers => PAPERS_CONVENTION,
        Convention::Cmsis => CMSIS_CONVENTION,
    };
    let mut o = String::new();
    match format {
        Format::Json => {
            return Err(ExportError::TablesAsJson);
        }
        Format::C => {
            let guard = format!("NANOSERVO_{}_H", ident(scenario).to_ascii_uppercase());
            let _ = writeln!(
                o,
                "/* nanoservo export of scenario `{scenario}`; generated, do not edit."
            );
            let _ = writeln!(o, " * Sign convention: {conv}.");
            let _ = writeln!(
                o,
                " * Values: nearest float of the double-precision design. */"
            );
            let _ = writeln!(o, "#ifndef {guard}\n#define {guard}\n");
            let _ = writeln!(
                o,
                "#define NANOSERVO_SAMPLE_RATE_HZ {}f\n",
                f32_lit(sample_rate_hz)
            );
            for (id, rows, comment) in tables {
                let up = id.to_ascii_uppercase();
                let cols = rows.first().map_or(0, Vec::len);
                let _ = writeln!(o, "/* {comment} */");
                let _ = writeln!(o, "#define {up}_LEN {}", rows.len());
                if rows.is_empty() {
                    let _ = writeln!(o);
                    continue;
                }
                let body: Vec<String> = rows
                    .iter()
                    .map(|r| {
                        format!(
                            "{{{}}}",
                            r.iter()
                                .map(|x| format!("{}f", f32_lit(*x)))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                    .collect();
                let _ = writeln!(
                    o,
                    "static const float {id}[{}][{cols}] = {{\n    {}\n}};\n",
                    rows.len(),
                    body.join(",\n    ")
                );
            }
            let _ = writeln!(o, "#endif /* {guard} */");
        }
        Format::Rust => {
            let _ = writeln!(
                o,
                "//! nanoservo export of scenario `{scenario}`; generated, do not edit."
            );
            let _ = writeln!(o, "//! Sign convention: {conv}.");
            let _ = writeln!(o, "//! Values: nearest f32 of the f64 design.\n");
            let _ = writeln!(
                o,
                "/// Sample rate, Hz.\npub const SAMPLE_RATE_HZ: f32 = {};\n",
                f32_lit(sample_rate_hz)
            );
            for (id, rows, comment) in tables {
                if rows.is_empty() {
                    // as the C header: a length, no zero-width array
                    let _ = writeln!(
                        o,
                        "/// {comment} (none in this scenario)\npub const {}_LEN: usize = 0;\n",
                        id.to_ascii_uppercase()
                    );
                    continue;
                }
                let cols = rows.first().map_or(0, Vec::len);
                let body: Vec<String> = rows
                    .iter()
                    .map(|r| {
                        format!(
                            "[{}]",
                            r.iter().map(|x| f32_lit(*x)).collect::<Vec<_>>().join(", ")
                        )
                    })
                    .collect();
                let _ = writeln!(
                    o,
                    "/// {comment}\npub const {}: [[f32; {cols}]; {}] = [{}];\n",
                    id.to_ascii_uppercase(),
                    rows.len(),
                    body.join(", ")
                );
            }
        }
    }
    Ok(o)
}
