//! `nanoservo export FILE.toml --format c-module --prefix P --out DIR [--cmsis]`: the
//! complete `f32` controller of an `[[actuator]]` scenario as a drop-in C99 module, `DIR/P.h`
//! and `DIR/P.c`.
//!
//! The module is the run-time [`afc_core::miso::MisoController`] that `nanoservo run FILE
//! --float f32` simulates (`sim_harness::run::run_scenario`: the `f64` design cast to `f32`), with
//! the very same `f32` coefficients: the cascades' sections with their gains folded in, the
//! AFC banks' learning constants and integer-phase oscillator plans, the command limits. The
//! C code performs the Rust `f32` tick's operations in the same order, so compiled with
//! `-ffp-contract=off` (and without `-ffast-math`) it gives the same commands
//! (`tests/it/c_module.rs` replays simulated errors through both).
//!
//! - [`model`]: what is read off the `f32` controller (one job: the numbers and plans);
//! - [`header`]: `P.h` (state type, the two calls);
//! - [`helpers`]: the C twins of the afc-core functions the tick calls;
//! - [`source`]: `P.c` (the data, the recovery, `P_init`, `P_tick`).

pub mod header;
pub mod helpers;
pub mod model;
pub mod source;

use super::ExportError;
use crate::design::{self, Design, DoesNotFitF32, SimController};
use crate::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// What `--format c-module` is given besides the scenario.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CModuleOptions {
    /// `--prefix P`: the C identifier every macro (upper case), type and function starts with
    pub prefix: String,
    /// `--out DIR`: where the command line writes `P.h` and `P.c`
    pub out: PathBuf,
    /// `--cmsis`: the cascades call CMSIS-DSP's `arm_biquad_cascade_df2T_f32`
    pub cmsis: bool,
}

/// The two files of a module.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CModule {
    /// `P.h`
    pub header: String,
    /// `P.c`
    pub source: String,
}

/// C and C++ keywords a prefix or field name must not be (C99, C11, C++17).
const KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "alignas",
    "alignof",
    "and",
    "and_eq",
    "asm",
    "bitand",
    "bitor",
    "bool",
    "catch",
    "class",
    "compl",
    "constexpr",
    "const_cast",
    "decltype",
    "delete",
    "dynamic_cast",
    "explicit",
    "export",
    "false",
    "friend",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "not",
    "not_eq",
    "nullptr",
    "operator",
    "or",
    "or_eq",
    "private",
    "protected",
    "public",
    "reinterpret_cast",
    "static_assert",
    "static_cast",
    "template",
    "this",
    "thread_local",
    "throw",
    "true",
    "try",
    "typeid",
    "typename",
    "using",
    "virtual",
    "wchar_t",
    "xor",
    "xor_eq",
];

/// `Ok` if `prefix` is a C identifier (ASCII letters, digits, `_`, not starting with a digit)
/// that is not a C/C++ keyword; the error is one line naming the rule.
///
/// ```
/// use scenario_file::export::c_module::check_prefix;
/// assert!(check_prefix("servo_a").is_ok());
/// let e = check_prefix("2servo").unwrap_err();
/// assert!(e.to_string().contains("not a C identifier"));
/// ```
pub fn check_prefix(prefix: &str) -> Result<(), ExportError> {
    let ok = prefix
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(ExportError::PrefixNotIdentifier(prefix.to_string()));
    }
    if KEYWORDS.contains(&prefix) {
        return Err(ExportError::PrefixKeyword(prefix.to_string()));
    }
    Ok(())
}

/// Names the module itself uses where an actuator's field name goes (state members, macros).
const RESERVED: &[&str] = &[
    "any_clipped",
    "shared_afc",
    "shared_afc_phase",
    "shared_afc_gap_phase",
    "actuators",
    "sample_rate_hz",
    "h_nanoservo_c_module",
];

/// A field name for `name` that is a C identifier, no keyword and none of the module's own.
pub(crate) fn field_name(name: &str) -> String {
    let id = super::ident(name);
    if KEYWORDS.contains(&id.as_str()) || RESERVED.contains(&id.as_str()) {
        id + "_"
    } else {
        id
    }
}

/// `text` safe inside a C comment of the generated files (no `*/`, no line break, no `@`, the
/// generator's prefix placeholder).
pub(crate) fn comment_safe(text: &str) -> String {
    text.replace("*/", "* /")
        .replace('@', "(at)")
        .replace(['\n', '\r'], " ")
}

/// The `f32` controller `nanoservo run --float f32` simulates for design `d`.
///
/// Errors: a coefficient that does not fit `f32` (the message of `run --float f32`).
pub fn f32_controller(d: &Design) -> Result<SimController<f32>, DoesNotFitF32> {
    d.controller.cast().ok_or(DoesNotFitF32)
}

/// The module of design `d` (scenario `scenario`, exported from `file`).
///
/// Errors: an invalid prefix ([`check_prefix`]), a design that does not fit `f32`, or a bank
/// the module does not support ([`model::Module::of`]).
pub fn render(
    d: &Design,
    scenario: &str,
    file: &str,
    prefix: &str,
    cmsis: bool,
) -> Result<CModule, ExportError> {
    check_prefix(prefix)?;
    let ctl = f32_controller(d)?;
    let names: Vec<&str> = d.actuators.iter().map(|a| a.name.as_str()).collect();
    let m = model::Module::of(&ctl, &names, d.fs_hz)?;
    let scenario = comment_safe(scenario);
    let mut command = comment_safe(&format!(
        "nanoservo export {file} --format c-module --prefix {prefix}"
    ));
    if cmsis {
        command.push_str(" --cmsis");
    }
    let about = header::About {
        scenario: &scenario,
        command: &command,
        prefix,
        cmsis,
    };
    Ok(CModule {
        header: header::render(&m, &about),
        source: source::render(&m, &about),
    })
}

/// Refuses the stage kinds the module does not implement (`[hysteresis]`, `[dual_stage]`,
/// `[coupled]`), naming what it does.
pub fn check_supported(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let other = [
        (s.hysteresis.is_some(), "[hysteresis]"),
        (s.dual_stage.is_some(), "[dual_stage] (dcf)"),
        (s.coupled.is_some(), "[coupled]"),
    ];
    match other.iter().find(|(present, _)| *present) {
        Some((_, kind)) => Err(ScenarioError {
            file: file.to_string(),
            at: None,
            message: format!(
                "--format c-module exports the [[actuator]] stage (afc_core::miso::MisoController: controllers, notches, AFC banks, limits); a {kind} scenario is not supported (use --format c, rust or json)"
            ),
        }),
        None => Ok(()),
    }
}

/// Designs the parsed scenario `s` (from `file`, source `src`) and renders its module: the
/// texts of `P.h` and `P.c` (`nanoservo export --format c-module` writes them into `--out`).
pub fn export(
    s: &Scenario,
    file: &Path,
    src: &str,
    opts: &CModuleOptions,
) -> Result<CModule, ScenarioError> {
    let name = file.display().to_string();
    let fail = |e: ExportError| ScenarioError {
        file: name.clone(),
        at: None,
        message: e.to_string(),
    };
    check_prefix(&opts.prefix).map_err(fail)?;
    check_supported(s, &name)?;
    let d = design::design(s, &name, src)?;
    let title = if s.name.is_empty() {
        file.file_stem()
            .map_or("scenario".into(), |x| x.to_string_lossy().into_owned())
    } else {
        s.name.clone()
    };
    render(&d, &title, &name, &opts.prefix, opts.cmsis).map_err(fail)
}
