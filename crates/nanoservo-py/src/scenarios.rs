//! Scenario files and paper reproductions: the `nanoservo run / reproduce / export` commands
//! run in-process through the command line's own entry point
//! (`nanoservo_cli::commands::run_args`), so the JSON is the very string the CLI prints.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A command's error as the CLI reports it: `ValueError` for bad arguments, models and
/// scenario files (exit code 2), `RuntimeError` for a failed run (exit code 1); the message
/// is the CLI's one line (without the `nanoservo: error: ` prefix).
fn run_error(e: nanoservo_cli::commands::RunError) -> PyErr {
    if e.exit_code() == 1 {
        PyRuntimeError::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// Runs the command line `args` (after the program name) with the GIL released and returns
/// its standard output.
pub fn cli_text(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    py.detach(|| nanoservo_cli::commands::run_args(args))
        .map_err(run_error)
}

/// Runs a `--json` command line and returns `json.loads` of what it prints.
pub fn cli_json(py: Python<'_>, args: Vec<String>) -> PyResult<Bound<'_, PyAny>> {
    let text = cli_text(py, args)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python value as the TOML text of a `--set PATH=VALUE`: bool, int, float (inf/nan
/// included), or a list/tuple of those and of strings; a top-level string is passed as
/// written (TOML, or a bare word taken as a string, as on the command line).
fn toml_text(v: &Bound<'_, PyAny>, top: bool) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return Ok(if f.is_nan() {
            "nan".into()
        } else {
            format!("{f:?}")
        });
    }
    if v.is_instance_of::<PyString>() {
        let s: String = v.extract()?;
        return Ok(if top { s } else { format!("{s:?}") });
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<String>> = v.try_iter()?.map(|i| toml_text(&i?, false)).collect();
        return Ok(format!("[{}]", items?.join(", ")));
    }
    // numpy scalars and anything else float-like
    if let Ok(f) = v.extract::<f64>() {
        return Ok(format!("{f:?}"));
    }
    Err(PyValueError::new_err(format!(
        "override value {} is not a bool, number, string or list",
        v.repr()?
    )))
}

/// The overrides `{path: value}` as `(PATH, VALUE)` text pairs of `--set PATH=VALUE`.
pub fn set_pairs(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut pairs = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyValueError::new_err("override paths must be strings"))?;
            pairs.push((k, toml_text(&v, true)?));
        }
    }
    Ok(pairs)
}

/// `--set PATH=VALUE` arguments from a dict `{path: value}`.
fn set_args(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    Ok(set_pairs(overrides)?
        .into_iter()
        .flat_map(|(k, v)| ["--set".to_string(), format!("{k}={v}")])
        .collect())
}

/// A path as the UTF-8 text the command line takes.
pub fn path_arg(path: PathBuf) -> PyResult<String> {
    path.to_str()
        .map(str::to_string)
        .ok_or_else(|| PyValueError::new_err(format!("path {path:?} is not valid UTF-8")))
}

/// `nanoservo run FILE --json [--float F] [--set PATH=VALUE]...`: designs what the scenario
/// file leaves `auto`, analyses margins and stability and simulates it, the controller in
/// `float` arithmetic (`"f64"`, or `"f32"`: the firmware's), the plants in f64.
///
/// `overrides`: `{"actuator[0].afc.lambda": 0.01, ...}` as the CLI's `--set` (dotted paths
/// with indices; values bool/int/float/str/list, a str taken as TOML or a bare word).
/// Returns the CLI's JSON report as Python objects (same keys, same numbers).
/// Raises ValueError with the CLI's one-line message (file, line, column, what was
/// expected) for a bad file or override, RuntimeError for a failed run.
#[pyfunction]
#[pyo3(signature = (path, overrides = None, float = "f64"))]
pub fn run_scenario<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
    float: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let mut args = vec![
        "run".to_string(),
        path_arg(path)?,
        "--json".into(),
        format!("--float={float}"),
    ];
    args.extend(set_args(overrides)?);
    cli_json(py, args)
}

/// `nanoservo reproduce NAME --json [--set PATH=VALUE]...`: one paper reproduction (names:
/// `reproduction_names()`; `"all"` gives `{name: report}`), paper vs ours, as Python objects.
/// `overrides` apply to the paper's setup file, as `--set`. Raises ValueError for an unknown
/// name or a bad override, RuntimeError if the reproduction fails.
#[pyfunction]
#[pyo3(signature = (name, overrides = None))]
pub fn reproduce<'py>(
    py: Python<'py>,
    name: &str,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut args = vec!["reproduce".to_string(), name.to_string(), "--json".into()];
    args.extend(set_args(overrides)?);
    cli_json(py, args)
}

/// The names `reproduce` accepts (besides `"all"`), in the CLI's order.
#[pyfunction]
pub fn reproduction_names() -> Vec<&'static str> {
    papers::REGISTRY.iter().map(|r| r.name).collect()
}

/// `nanoservo export FILE --format F --convention C [--set PATH=VALUE]...`: every designed
/// coefficient of the scenario as text: `format` `"json"`, `"c"` or `"rust"`; `convention`
/// `"papers"` (`1 + a1 z^-1 + a2 z^-2`, a1/a2 added) or `"cmsis"` (a1/a2 negated, the
/// CMSIS-DSP layout), stated at the top of the text. Raises ValueError as run_scenario.
#[pyfunction]
#[pyo3(signature = (path, format = "json", convention = "papers", overrides = None))]
pub fn export(
    py: Python<'_>,
    path: PathBuf,
    format: &str,
    convention: &str,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let mut args = vec![
        "export".to_string(),
        path_arg(path)?,
        format!("--format={format}"),
        format!("--convention={convention}"),
    ];
    args.extend(set_args(overrides)?);
    cli_text(py, args)
}
