//! The `nanoservo` commands as library functions returning plain structs, and [`run`], which
//! turns a parsed [`Invocation`] into the text the binary prints.

use crate::cli::{self, C2dMethod, Command, Invocation, ModeSpec, UsageError};
use core::fmt;
use diso_plant::analysis::bode;
use diso_plant::{ModalSum, Mode, PlantError};
use papers::ReproductionError;
use report::staging::OutputError;
use report::table::{num, Table};
use serde::Serialize;
use sim_harness::export::SectionCoefficients;
use sim_harness::scenario_file::{self as sf, overrides, Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Why a command failed. [`RunError::exit_code`] is the process exit code.
#[derive(Debug)]
pub enum RunError {
    /// The arguments are malformed (exit code 2).
    Usage(UsageError),
    /// The arguments are well formed but define a model that cannot be built, e.g. a notch
    /// above Nyquist (exit code 2).
    BadModel(PlantError),
    /// A scenario file is malformed or describes an invalid stage (exit code 2): file, line,
    /// column, what was expected.
    Scenario(sim_harness::scenario_file::ScenarioError),
    /// A reproduction failed: exit code 2 if its paper file with the `--set` overrides is
    /// invalid ([`ReproductionError::is_scenario_error`], as `run FILE --set` with a bad value),
    /// 1 otherwise.
    Reproduction {
        /// The reproduction's name (`afc-diso`, …), the start of the message.
        name: &'static str,
        /// Why it failed.
        source: ReproductionError,
    },
    /// An output folder or file could not be written (exit code 1).
    Output(OutputError),
    /// The JSON output could not be serialized (exit code 1).
    Json(serde_json::Error),
}

impl RunError {
    /// 2 for bad arguments ([`RunError::Usage`], [`RunError::BadModel`],
    /// [`RunError::Scenario`], a reproduction's invalid paper file), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) | Self::BadModel(_) | Self::Scenario(_) => 2,
            Self::Reproduction { source, .. } if source.is_scenario_error() => 2,
            Self::Reproduction { .. } | Self::Output(_) | Self::Json(_) => 1,
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line, always: newlines in nested messages are flattened.
        let s = match self {
            Self::Usage(e) => e.to_string(),
            Self::BadModel(e) => format!("invalid model: {e}"),
            Self::Scenario(e) => e.to_string(),
            Self::Reproduction { name, source } => format!("{name}: {source}"),
            Self::Output(e) => e.to_string(),
            Self::Json(e) => format!("JSON serialization failed: {e}"),
        };
        f.write_str(&s.replace('\n', " "))
    }
}

impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Usage(e) => Some(e),
            Self::BadModel(e) => Some(e),
            Self::Scenario(e) => Some(e),
            Self::Reproduction { source, .. } => Some(source),
            Self::Output(e) => Some(e),
            Self::Json(e) => Some(e),
        }
    }
}

impl From<OutputError> for RunError {
    fn from(e: OutputError) -> Self {
        Self::Output(e)
    }
}

impl From<serde_json::Error> for RunError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

impl From<UsageError> for RunError {
    fn from(e: UsageError) -> Self {
        Self::Usage(e)
    }
}

impl From<PlantError> for RunError {
    fn from(e: PlantError) -> Self {
        Self::BadModel(e)
    }
}

/// `design notch`: the matched-z discretization (DC gain 1) of
/// `(s² + 2 ζ_num ω0 s + ω0²) / (s² + 2 ζ_den ω0 s + ω0²)`, `ω0 = 2π f0`, at `fs_hz`
/// ([`diso_plant::notch::matched_notch`]).
///
/// ```
/// // Table 3b, row 1 of the AFC-DISO paper: 0.878 -1.64 0.866 / 1 -1.65 0.755
/// let n = nanoservo_cli::commands::design_notch(2000.0, 112.0, 0.02, 0.4)?;
/// assert!((n.b[0] - 0.878).abs() < 0.005 && (n.a[2] - 0.755).abs() < 0.005);
/// # Ok::<(), diso_plant::PlantError>(())
/// ```
pub fn design_notch(
    fs_hz: f64,
    f0_hz: f64,
    zeta_num: f64,
    zeta_den: f64,
) -> Result<SectionCoefficients, PlantError> {
    let bq = diso_plant::notch::matched_notch(fs_hz, f0_hz, zeta_num, zeta_den)?;
    Ok(SectionCoefficients {
        b: bq.b(),
        a: bq.a(),
    })
}

/// A frequency response at requested frequencies; serializes as
/// `{"freq_hz":[..],"mag_db":[..],"phase_deg":[..],"warnings":[..]}` (equal lengths but
/// `warnings`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResponseTable {
    /// frequencies, Hz
    pub freq_hz: Vec<f64>,
    /// `20 log10 |H|`, dB
    pub mag_db: Vec<f64>,
    /// `∠H`, degrees, unwrapped from 0 Hz
    pub phase_deg: Vec<f64>,
    /// one per requested frequency above Nyquist (the response of a sampled system is
    /// periodic in f: there it is the response at an alias)
    pub warnings: Vec<String>,
}

/// The modal sum `Σ α/(s² + 2ζω0 s + ω0²)` of the given modes.
pub fn modal_sum(modes: &[ModeSpec]) -> Result<ModalSum, PlantError> {
    ModalSum::new(
        modes
            .iter()
            .map(|m| Mode::from_hz(m.alpha, m.zeta, m.f0_hz))
            .collect(),
    )
}

/// `analyze c2d`: discretizes the modal sum at `fs_hz` with `method` and evaluates its
/// frequency response at `freqs_hz` (phase unwrapped from 0 Hz by
/// [`diso_plant::analysis::bode`]).
///
/// - `zoh`: exact, mode by mode ([`ModalSum::c2d_zoh`]);
/// - `matched`: the modal sum in ZPK form ([`ModalSum::to_zpk`]: exact modal poles, roots of
///   the summed numerator), then matched pole-zero with the DC gain matched;
/// - `tustin`: bilinear transform of the common-denominator transfer function, no pre-warping.
pub fn analyze_c2d(
    fs_hz: f64,
    method: C2dMethod,
    modes: &[ModeSpec],
    freqs_hz: &[f64],
) -> Result<ResponseTable, PlantError> {
    let g = modal_sum(modes)?;
    let ts = 1.0 / fs_hz;
    let b = match method {
        C2dMethod::Zoh => bode(&g.c2d_zoh(ts)?, fs_hz, freqs_hz),
        C2dMethod::Matched => {
            let zpk = g.to_zpk()?;
            bode(&diso_plant::c2d::matched(&zpk, ts)?, fs_hz, freqs_hz)
        }
        C2dMethod::Tustin => bode(
            &diso_plant::c2d::tustin_tf(&g.to_tf()?, ts, None)?,
            fs_hz,
            freqs_hz,
        ),
    };
    let nyquist = fs_hz / 2.0;
    let warnings = freqs_hz
        .iter()
        .filter(|&&f| f > nyquist)
        .map(|&f| {
            let folded = f.rem_euclid(fs_hz);
            let alias = folded.min(fs_hz - folded);
            format!(
                "--freqs {f} Hz is above the Nyquist frequency {nyquist} Hz: a sampled system's \
                 response is periodic in f, this is its response at the alias {alias} Hz"
            )
        })
        .collect();
    Ok(ResponseTable {
        freq_hz: b.freq_hz,
        mag_db: b.mag_db,
        phase_deg: b.phase_deg,
        warnings,
    })
}

fn to_json<T: Serialize>(v: &T) -> Result<String, RunError> {
    Ok(serde_json::to_string_pretty(v)? + "\n")
}

/// The `--set PATH=VALUE` overrides as TOML values ([`overrides::parse_value`]).
fn set_values(sets: &[(String, String)]) -> Vec<(String, toml::Value)> {
    sets.iter()
        .map(|(p, v)| (p.clone(), overrides::parse_value(v)))
        .collect()
}

/// The text of a scenario file and its folder (CSV references are relative to it).
fn read_source(path: &Path) -> Result<(String, PathBuf), RunError> {
    let src = std::fs::read_to_string(path).map_err(|e| {
        RunError::Scenario(ScenarioError {
            file: path.display().to_string(),
            at: None,
            message: format!("cannot read the file: {e}"),
        })
    })?;
    let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    Ok((src, dir))
}

/// Reads and parses a scenario file with the `--set` overrides applied (none: exactly
/// [`sf::parse_file`]). Returns the scenario and the text it was parsed from, with what it
/// takes to move an error found in that text back to the user's file
/// ([`overrides::Rewritten::relocate`]; errors returned here are already moved).
pub fn load_scenario(
    path: &Path,
    sets: &[(String, String)],
) -> Result<(Scenario, overrides::Rewritten), RunError> {
    let name = path.display().to_string();
    let (src, dir) = read_source(path)?;
    let text =
        overrides::rewrite(&src, &name, &set_values(sets), "--set").map_err(RunError::Scenario)?;
    let s = sf::parse(&text.text, &name, &dir).map_err(|e| RunError::Scenario(text.relocate(e)))?;
    Ok((s, text))
}

/// Exit code of `nanoservo run` when the loop that runs (with the banks, if any) has the
/// stability verdict `"unstable"`; the report is printed all the same.
pub const EXIT_UNSTABLE: u8 = 3;

/// What a command that succeeded prints, and its exit code.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// The text (or JSON) for stdout.
    pub stdout: String,
    /// Lines for stderr, each printed as `nanoservo: warning: …` (the same text is in the
    /// JSON's `warnings` array where the command has one).
    pub warnings: Vec<String>,
    /// 0, or [`EXIT_UNSTABLE`].
    pub exit_code: u8,
}

/// Runs a parsed invocation and returns what to print on stdout ([`run_outcome`] without
/// the warnings and the exit code).
pub fn run(inv: &Invocation) -> Result<String, RunError> {
    run_outcome(inv).map(|o| o.stdout)
}

/// Runs a parsed invocation: stdout, the warnings for stderr and the exit code.
///
/// Progress bars ([`sim_harness::progress`]) are switched off for `--json`.
pub fn run_outcome(inv: &Invocation) -> Result<Outcome, RunError> {
    let mut warnings = Vec::new();
    let mut exit_code = 0;
    let stdout = dispatch(inv, &mut warnings, &mut exit_code)?;
    Ok(Outcome {
        stdout,
        warnings,
        exit_code,
    })
}

fn dispatch(
    inv: &Invocation,
    warnings: &mut Vec<String>,
    exit_code: &mut u8,
) -> Result<String, RunError> {
    sim_harness::progress::set_enabled(!inv.json);
    match &inv.command {
        Command::Help(text) => Ok(text.clone()),
        Command::Completions(shell) => Ok(cli::completions(*shell)),
        Command::DesignNotch {
            fs_hz,
            f0_hz,
            zeta_num,
            zeta_den,
        } => {
            let n = design_notch(*fs_hz, *f0_hz, *zeta_num, *zeta_den)?;
            if inv.json {
                return Ok(serde_json::to_string(&n)? + "\n");
            }
            let mut t = Table::new(["coefficient", "value"]).title(format!(
                "matched-z notch, fs = {fs_hz} Hz, f0 = {f0_hz} Hz, zeta_num = {zeta_num}, \
                 zeta_den = {zeta_den} (DC gain 1)\n\
                 H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)"
            ));
            for (name, v) in ["b0", "b1", "b2"].iter().zip(n.b) {
                t.row([name.to_string(), num(v, 6)]);
            }
            for (name, v) in ["a1", "a2"].iter().zip([n.a[1], n.a[2]]) {
                t.row([name.to_string(), num(v, 6)]);
            }
            Ok(t.render())
        }
        Command::AnalyzeC2d {
            fs_hz,
            method,
            modes,
            freqs_hz,
        } => {
            let r = analyze_c2d(*fs_hz, *method, modes, freqs_hz)?;
            warnings.extend(r.warnings.iter().cloned());
            if inv.json {
                return Ok(serde_json::to_string(&r)? + "\n");
            }
            let mut t = Table::new(["freq [Hz]", "mag [dB]", "phase [deg]"])
                .align(0, report::table::Align::Right)
                .title(format!(
                    "{} discretization at fs = {fs_hz} Hz of a {}-mode modal sum \
                 (phase unwrapped from 0 Hz)",
                    method.name(),
                    modes.len()
                ));
            for ((f, m), p) in r.freq_hz.iter().zip(&r.mag_db).zip(&r.phase_deg) {
                t.row([num(*f, 3), num(*m, 4), num(*p, 3)]);
            }
            Ok(t.render())
        }
        Command::Run {
            file,
            out,
            sets,
            float,
        } => {
            let (sc, text) = load_scenario(file, sets)?;
            let (src, at_user) = (&text.text, |e| RunError::Scenario(text.relocate(e)));
            let name = file.display().to_string();
            if let Some(r) = sim_harness::sections::run(&sc, &name, src) {
                let r = r.map_err(at_user)?;
                if let Some(dir) = out {
                    crate::run_report::write_section_files(&r, dir)?;
                }
                if inv.json {
                    return to_json(&r.json);
                }
                return Ok(r.text);
            }
            let r = sim_harness::run::run_scenario(&sc, &name, src, *float).map_err(at_user)?;
            warnings.extend(r.report.warnings.iter().cloned());
            let runs = r.report.afc_loop.as_ref().unwrap_or(&r.report.base_loop);
            if runs.stability == "unstable" {
                *exit_code = EXIT_UNSTABLE;
            }
            if let Some(dir) = out {
                // an output that cannot be written is not the scenario's fault (exit 1)
                crate::run_report::write_outputs(&r, dir)?;
            }
            if inv.json {
                return to_json(&r.report);
            }
            Ok(crate::run_report::render(&r.report))
        }
        Command::Export {
            file,
            format,
            convention,
            sets,
        } => {
            if sets.is_empty() {
                return sim_harness::sections::export_file(file, *format, *convention)
                    .map_err(RunError::Scenario);
            }
            let (sc, text) = load_scenario(file, sets)?;
            let (src, at_user) = (&text.text, |e| RunError::Scenario(text.relocate(e)));
            let name = file.display().to_string();
            if let Some(r) = sim_harness::sections::export(&sc, &name, src, *format, *convention) {
                return r.map_err(at_user);
            }
            // as sections::export_file, on the overridden scenario
            let d = sim_harness::run::design(&sc, &name, src).map_err(at_user)?;
            let title = if sc.name.is_empty() {
                file.file_stem()
                    .map_or("scenario".into(), |x| x.to_string_lossy().into_owned())
            } else {
                sc.name.clone()
            };
            sim_harness::export::render(
                &sim_harness::export::Exported::from_design(&d),
                &title,
                *format,
                *convention,
            )
            .map_err(|e| RunError::Scenario(sf::unlocated(&name, e.to_string())))
        }
        Command::ExportCModule {
            file,
            options,
            sets,
        } => {
            let (sc, text) = load_scenario(file, sets)?;
            let m = sim_harness::export::c_module::export(&sc, file, &text.text, options)
                .map_err(|e| RunError::Scenario(text.relocate(e)))?;
            let names = [
                format!("{}.h", options.prefix),
                format!("{}.c", options.prefix),
            ];
            // all or nothing, as every --out folder
            report::staging::write_staged(&options.out, |tmp| -> Result<(), OutputError> {
                for (name, text) in names.iter().zip([&m.header, &m.source]) {
                    std::fs::write(tmp.join(name), text).map_err(|source| OutputError::Write {
                        name: name.clone(),
                        source,
                    })?;
                }
                Ok(())
            })?;
            let [h, c] = names.map(|n| options.out.join(n));
            Ok(format!("wrote {} and {}\n", h.display(), c.display()))
        }
        Command::Sweep {
            file,
            spec,
            sets,
            out,
        } => {
            let name = file.display().to_string();
            let (src, dir) = read_source(file)?;
            let r = sim_harness::sweep::sweep(&src, &name, &dir, &set_values(sets), spec, true)
                .map_err(RunError::Scenario)?;
            if let Some(d) = out {
                crate::sweep_report::write_outputs(&r, spec.spacing, d)
                    .map_err(|e| RunError::Scenario(sf::unlocated(&name, e.to_string())))?;
            }
            if inv.json {
                return to_json(&r);
            }
            Ok(crate::sweep_report::render(&r))
        }
        Command::ReproduceList => {
            if inv.json {
                let list: Vec<serde_json::Value> = papers::REGISTRY
                    .iter()
                    .map(|r| {
                        serde_json::json!({
                            "name": r.name,
                            "reproduces": r.title,
                            "file": format!("scenarios/{}", r.file),
                        })
                    })
                    .collect();
                return to_json(&list);
            }
            let mut t = Table::new(["name", "reproduces"]).align(1, report::table::Align::Left);
            for r in papers::REGISTRY {
                t.row([r.name, r.title]);
            }
            Ok(t.render())
        }
        Command::Reproduce { name, out, sets } => {
            let overrides = set_values(sets);
            let all = name == "all";
            let selected: Vec<&papers::Reproduction> = if all {
                papers::REGISTRY.iter().collect()
            } else {
                match papers::find(name) {
                    Some(r) => vec![r],
                    None => {
                        let names: Vec<&str> = papers::REGISTRY.iter().map(|r| r.name).collect();
                        return Err(UsageError(format!(
                            "unknown reproduction '{name}' (known: all, {})",
                            names.join(", ")
                        ))
                        .into());
                    }
                }
            };
            if !overrides.is_empty() {
                // a bad path or value is the user's mistake (exit 2), found before any work
                for r in &selected {
                    papers::paper_files::load(r.file, &overrides).map_err(RunError::Scenario)?;
                }
            }
            let mut json = serde_json::Map::new();
            let mut text = String::new();
            // Runs the selected reproductions, writing each one's files into `dir/NAME/` (and,
            // for `all`, the index.html of report::html into `dir`) if given.
            let mut reproduce_into = |dir: Option<&std::path::Path>| -> Result<(), RunError> {
                let mut sections = Vec::new();
                // one step per reproduction (a terminal only, sim_harness::progress)
                let bar = sim_harness::progress::Progress::new(selected.len() as u64, "reproduce");
                for r in &selected {
                    let folder = dir.map(|d| r.folder(d));
                    let o = (r.run)(&overrides, folder.as_deref()).map_err(|source| {
                        RunError::Reproduction {
                            name: r.name,
                            source,
                        }
                    })?;
                    if let (true, Some(d)) = (all, &folder) {
                        sections.push(report::html::Section {
                            name: r.name.to_string(),
                            title: format!("{} (setup: scenarios/{})", r.title, r.file),
                            text: o.text.clone(),
                            figures: report::html::figures(d),
                        });
                    }
                    if inv.json {
                        json.insert(r.name.to_string(), o.json);
                    } else {
                        if !text.is_empty() {
                            text.push('\n');
                        }
                        text.push_str(&o.text);
                    }
                    bar.inc(1);
                }
                bar.finish();
                if let (true, Some(d)) = (all, dir) {
                    report::html::write_index(d, &sections)?;
                }
                Ok(())
            };
            match out.as_deref() {
                // All or nothing: a failure part-way leaves DIR as it was (report::staging).
                Some(dir) => report::staging::write_staged(dir, |tmp| reproduce_into(Some(tmp)))?,
                None => reproduce_into(None)?,
            }
            if inv.json && !all {
                // `reproduce NAME --json` prints that reproduction's object itself.
                return to_json(json.values().next().unwrap_or(&serde_json::Value::Null));
            }
            if inv.json {
                // `reproduce all --json` prints {"NAME": {...}, ...}.
                to_json(&serde_json::Value::Object(json))
            } else if sets.is_empty() {
                Ok(text)
            } else {
                let list: Vec<String> = sets.iter().map(|(p, v)| format!("{p} = {v}")).collect();
                Ok(format!(
                    "NOTE: the paper's setup with overrides: {} (the \"paper\" columns are the \
                     paper's values for its own setup)\n\n{text}",
                    list.join(", ")
                ))
            }
        }
    }
}

/// Parses the arguments after the program name and runs them.
pub fn run_args<I, S>(args: I) -> Result<String, RunError>
where
    I: IntoIterator<Item = S>,
    S: Into<String>,
{
    run(&cli::parse(args)?)
}

/// Parses the arguments after the program name and runs them ([`run_outcome`]).
pub fn run_args_outcome<I, S>(args: I) -> Result<Outcome, RunError>
where
    I: IntoIterator<Item = S>,
    S: Into<String>,
{
    run_outcome(&cli::parse(args)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use diso_plant::ContinuousResponse;

    /// Well below Nyquist all three methods approximate the continuous response: at 10 Hz
    /// (ωT = 0.031) within 0.05 dB for the modal sum of Table 1 (a DC-dominated plant).
    #[test]
    fn all_methods_agree_with_continuous_at_low_frequency() {
        let modes: Vec<ModeSpec> = diso_plant::presets::afc_diso::LOWER_PIEZO_TABLE1
            .iter()
            .map(|&(f0_hz, alpha, zeta)| ModeSpec { alpha, zeta, f0_hz })
            .collect();
        let g = modal_sum(&modes).unwrap();
        let mag_c = 20.0 * g.response_hz(10.0).norm().log10();
        for m in [C2dMethod::Zoh, C2dMethod::Matched, C2dMethod::Tustin] {
            let r = analyze_c2d(2000.0, m, &modes, &[10.0]).unwrap();
            assert!((r.mag_db[0] - mag_c).abs() < 0.05, "{m:?}: {r:?}");
        }
    }
}
