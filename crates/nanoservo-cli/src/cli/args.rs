//! The command line as clap (derive) structs: every subcommand, flag and value, with the doc
//! comments that are its `--help`. [`super::parse`] turns them into a [`super::Command`].

use super::{C2dMethod, ModeSpec};
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// The paragraphs at the end of `nanoservo --help`.
const AFTER_HELP: &str = "\
Options taking a value accept `--name value` and `--name=value`; a value may start with '-' \
(`--modal -1e5:0.02:395` and `--modal=-1e5:0.02:395` are the same).

--set PATH=VALUE (repeatable) overrides one value of the file before it is parsed: PATH is dotted \
with indices (duration_s, actuator[1].plant.modes[0].f0_hz, actuator[0].afc.lambda), VALUE is TOML \
(3.5, true, [1.0, 2.0], \"auto\") or a bare word taken as a string.

--json prints JSON on stdout instead of tables, on every command that has a JSON output; the \
others (export, completions, --help, --version) refuse it.

Progress bars are drawn on stderr when it is a terminal (never with --json).

Warnings (the run succeeded, but look) are lines `nanoservo: warning: ...` on stderr and, with \
--json, a \"warnings\" array (run, analyze c2d).

Exit codes: 0 success; 1 failure; 2 bad arguments or scenario file (one line \
`nanoservo: error: ...` on stderr); 3 `run`: the loop that runs is unstable (stability verdict \
\"unstable\"; the report is printed all the same).

`nanoservo help COMMAND` or `nanoservo COMMAND --help`: that command's options.";

/// The exit codes and warnings, at the end of `nanoservo run --help`.
const RUN_AFTER_HELP: &str = "\
Warnings (the run succeeded, but look) are lines `nanoservo: warning: ...` on stderr and, with \
--json, the \"warnings\" array: a controller pole outside the unit circle, two AFC banks on one \
harmonic, an output beyond its actuator's stroke.

Exit codes: 0 success (verdict stable, marginal or unresolved); 1 failure; 2 bad arguments or \
scenario file (one line on stderr); 3 the loop that runs (with the banks, if any) is unstable \
(the report is printed all the same).";

/// nanoservo: precision motion-control design and paper reproductions.
#[derive(Debug, Parser)]
#[command(
    name = "nanoservo",
    version,
    subcommand_required = true,
    arg_required_else_help = false,
    after_help = AFTER_HELP,
    max_term_width = 100
)]
pub(super) struct Cli {
    /// The same as `--json` after the command (kept for `nanoservo --json COMMAND ...`).
    #[arg(long, hide = true)]
    pub json: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Sub,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub(super) enum Sub {
    /// Design a filter (`design notch`).
    #[command(arg_required_else_help = false)]
    Design {
        /// What to design.
        #[command(subcommand)]
        target: DesignTarget,
    },
    /// Analyze a model (`analyze c2d`).
    #[command(arg_required_else_help = false)]
    Analyze {
        /// What to analyze.
        #[command(subcommand)]
        target: AnalyzeTarget,
    },
    /// Paper reproductions, paper vs ours (`reproduce all`, `reproduce NAME`, `reproduce list`).
    ///
    /// `all` runs every reproduction; NAME one of them, on its paper file (scenarios/NAME.toml)
    /// with the `--set` overrides if any; `list` prints the names.
    Reproduce(ReproduceArgs),
    /// Design, analyse and simulate a scenario file (see scenarios/README.md).
    ///
    /// Designs what the file leaves `auto`, prints the margins and the stability verdict of the
    /// base loop and of the loop with AFC, and the simulation summary. The simulation runs the
    /// firmware's controller (afc_core::MisoController) in the --float type, the plants in f64.
    #[command(after_help = RUN_AFTER_HELP)]
    Run(RunArgs),
    /// Every designed coefficient of a scenario file, or its C99 controller module.
    ///
    /// `--format c|rust|json`: a C header, a Rust module or JSON of every designed coefficient,
    /// the sign convention at the top. `--format c-module --prefix P --out DIR [--cmsis]`: the
    /// [[actuator]] stage's complete f32 controller (what `run --float f32` simulates) as a C99
    /// module DIR/P.h + DIR/P.c: P_init(&s) once, P_tick(&s, e, u) per sample.
    Export(ExportArgs),
    /// Design and stability of an [[actuator]] scenario over a range of one parameter.
    ///
    /// N values of PATH (linear, or logarithmic with --log), in parallel; stability boundaries
    /// refined by bisection to 1e-3 of the step; --simulate adds the simulated error RMS;
    /// --out DIR writes sweep.csv and sweep.svg.
    Sweep(SweepArgs),
    /// Print a shell completion script on stdout.
    ///
    /// bash: `nanoservo completions bash > ~/.local/share/bash-completion/completions/nanoservo`;
    /// zsh: `nanoservo completions zsh > ~/.zfunc/_nanoservo`;
    /// fish: `nanoservo completions fish > ~/.config/fish/completions/nanoservo.fish`.
    Completions(CompletionsArgs),
}

/// `design TARGET`.
#[derive(Debug, Subcommand)]
pub(super) enum DesignTarget {
    /// Matched-z notch (s²+2 ζ_num ω0 s+ω0²)/(s²+2 ζ_den ω0 s+ω0²), ω0 = 2π f0, DC gain 1.
    ///
    /// Prints b0, b1, b2, a1, a2 of H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2);
    /// --json: {"b": [b0, b1, b2], "a": [1, a1, a2]}.
    Notch(NotchArgs),
}

/// `analyze TARGET`.
#[derive(Debug, Subcommand)]
pub(super) enum AnalyzeTarget {
    /// Discretize a modal sum Σ A/(s²+2 Z ω0 s+ω0²), ω0 = 2π F0, and print its frequency response.
    ///
    /// Magnitude in dB, phase in degrees unwrapped from 0 Hz; a frequency above Nyquist is
    /// answered with the response at its alias and a warning. --json: {"freq_hz": [...],
    /// "mag_db": [...], "phase_deg": [...], "warnings": [...]}.
    C2d(C2dArgs),
}

/// `--json`, on the commands that print JSON.
#[derive(Debug, Args)]
pub(super) struct JsonFlag {
    /// Print JSON on stdout instead of a table (keys: crates/sim-harness/README.md).
    #[arg(long)]
    pub json: bool,
}

/// `--set PATH=VALUE`, repeatable.
#[derive(Debug, Args)]
pub(super) struct SetArgs {
    /// Override one value of the file before it is parsed (repeatable, applied in order).
    ///
    /// PATH is dotted with indices (duration_s, actuator[1].plant.modes[0].f0_hz,
    /// actuator[0].afc.lambda); VALUE is TOML (3.5, true, [1.0, 2.0], "auto") or a bare word
    /// taken as a string; the value is in the unit of the file's key.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = set, allow_hyphen_values = true)]
    pub sets: Vec<(String, String)>,
}

/// `--out DIR`.
#[derive(Debug, Args)]
pub(super) struct OutArg {
    /// Also write the figures (SVG) and data (CSV, JSON) into DIR (created; written through a
    /// temporary folder, so nothing is half-written).
    #[arg(long, value_name = "DIR", value_parser = directory, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
}

/// `design notch`.
#[derive(Debug, Args)]
pub(super) struct NotchArgs {
    /// Sample rate, Hz (> 0).
    #[arg(long = "fs", value_name = "HZ", value_parser = positive, allow_hyphen_values = true)]
    pub fs_hz: f64,
    /// Notch centre frequency f0, Hz (> 0, below Nyquist fs/2).
    #[arg(long = "f0", value_name = "HZ", value_parser = positive, allow_hyphen_values = true)]
    pub f0_hz: f64,
    /// Numerator damping ratio ζ_num (dimensionless, ≥ 0): the depth at f0 is ζ_num/ζ_den.
    #[arg(long, value_name = "ZETA", value_parser = non_negative, allow_hyphen_values = true)]
    pub zeta_num: f64,
    /// Denominator damping ratio ζ_den (dimensionless, > 0): the width of the notch.
    #[arg(long, value_name = "ZETA", value_parser = positive, allow_hyphen_values = true)]
    pub zeta_den: f64,
    #[command(flatten)]
    pub json: JsonFlag,
}

/// `analyze c2d`.
#[derive(Debug, Args)]
pub(super) struct C2dArgs {
    /// Sample rate, Hz (> 0).
    #[arg(long = "fs", value_name = "HZ", value_parser = positive, allow_hyphen_values = true)]
    pub fs_hz: f64,
    /// Discretization method.
    #[arg(long, value_name = "METHOD")]
    pub method: C2dMethod,
    /// The modes, comma-separated: A:Z:F0 is A/(s²+2 Z ω0 s+ω0²), ω0 = 2π F0.
    ///
    /// A the residue (output unit · s⁻² per input unit, any sign), Z the damping ratio
    /// (dimensionless, ≥ 0), F0 the natural frequency in Hz (> 0). A leading '-' is a value:
    /// `--modal -1e5:0.02:395`.
    #[arg(
        long,
        value_name = "A:Z:F0,...",
        value_parser = mode,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub modal: Vec<ModeSpec>,
    /// Frequencies at which to print the response, Hz (≥ 0), comma-separated.
    #[arg(
        long,
        value_name = "F,...",
        value_parser = non_negative,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub freqs: Vec<f64>,
    #[command(flatten)]
    pub json: JsonFlag,
}

/// `reproduce all|NAME|list`.
#[derive(Debug, Args)]
pub(super) struct ReproduceArgs {
    /// `all`, `list`, or the name of one reproduction (see `nanoservo reproduce list`).
    #[arg(value_name = "REPRODUCTION", value_parser = reproductions())]
    pub name: String,
    #[command(flatten)]
    pub set: SetArgs,
    /// Also write each reproduction's figures (SVG) and traces (CSV) into DIR/NAME/ (`all`:
    /// one folder per paper, DIR/afc-diso/ ... DIR/miic/, and DIR/index.html).
    #[arg(long, value_name = "DIR", value_parser = directory, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub json: JsonFlag,
}

/// `--float`: the controller's arithmetic in the simulation.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum FloatArg {
    /// double precision (the default)
    F64,
    /// single precision: the firmware's arithmetic, every coefficient rounded once to f32
    F32,
}

/// `run FILE`.
#[derive(Debug, Args)]
pub(super) struct RunArgs {
    /// The scenario file (TOML).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    #[command(flatten)]
    pub set: SetArgs,
    /// Float type of the controller in the simulation (the plants run in f64).
    #[arg(long, value_name = "TYPE", default_value = "f64")]
    pub float: FloatArg,
    /// Also write trace.csv, the SVG figures (error, outputs, sensitivity) and report.json into
    /// DIR (through a temporary folder: nothing half-written).
    #[arg(long, value_name = "DIR", value_parser = directory, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub json: JsonFlag,
}

/// `export --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(super) enum FormatArg {
    /// a C header of `static const float` arrays
    C,
    /// a Rust module of `pub const` arrays
    Rust,
    /// the run-time structs as JSON (biquads as {"b": [...], "a": [1, a1, a2]})
    Json,
    /// the complete f32 controller as a C99 module DIR/P.h + DIR/P.c (needs --prefix, --out)
    CModule,
}

/// `export --convention`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum ConventionArg {
    /// {b0, b1, b2, a1, a2}, a1 and a2 subtracted in the difference equation (the papers')
    Papers,
    /// {b0, b1, b2, -a1, -a2}: the layout of CMSIS-DSP's biquad cascades
    Cmsis,
}

/// `export FILE`.
#[derive(Debug, Args)]
pub(super) struct ExportArgs {
    /// The scenario file (TOML).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// Output format (printed on stdout; c-module writes two files).
    #[arg(long, value_name = "FORMAT")]
    pub format: FormatArg,
    /// Sign convention of the denominators (c, rust, json; default papers).
    #[arg(long, value_name = "CONVENTION")]
    pub convention: Option<ConventionArg>,
    /// c-module: the C identifier every macro (upper case), type and function starts with.
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    pub prefix: Option<String>,
    /// c-module: the folder where P.h and P.c are written.
    #[arg(long, value_name = "DIR", value_parser = directory, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    /// c-module: the cascades call CMSIS-DSP's arm_biquad_cascade_df2T_f32.
    #[arg(long)]
    pub cmsis: bool,
    #[command(flatten)]
    pub set: SetArgs,
    /// Refused: the output is chosen with --format.
    #[arg(long, hide = true)]
    pub json: bool,
}

/// `sweep FILE`.
#[derive(Debug, Args)]
pub(super) struct SweepArgs {
    /// The scenario file (TOML, with [[actuator]] sections).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// Dotted path of the swept value, an existing number of the file (e.g.
    /// actuator[0].afc.lambda), in the unit of that key.
    #[arg(long, value_name = "PATH", value_parser = path, allow_hyphen_values = true)]
    pub param: String,
    /// First value of PATH (its unit).
    #[arg(long, value_name = "A", value_parser = number, allow_hyphen_values = true)]
    pub from: f64,
    /// Last value of PATH (its unit; ≠ --from).
    #[arg(long, value_name = "B", value_parser = number, allow_hyphen_values = true)]
    pub to: f64,
    /// Number of values, both ends included (2 to 100000).
    #[arg(long, value_name = "N", value_parser = steps, allow_hyphen_values = true)]
    pub steps: usize,
    /// Space the values logarithmically (--from and --to > 0); linear without it.
    #[arg(long)]
    pub log: bool,
    /// Also simulate at every value and report the error RMS (the unit of the plant's output).
    #[arg(long)]
    pub simulate: bool,
    #[command(flatten)]
    pub set: SetArgs,
    /// Also write sweep.csv and sweep.svg (max |S| against the parameter, boundaries marked)
    /// into DIR.
    #[arg(long, value_name = "DIR", value_parser = directory, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub json: JsonFlag,
}

/// `completions SHELL`.
#[derive(Debug, Args)]
pub(super) struct CompletionsArgs {
    /// The shell.
    #[arg(value_name = "SHELL")]
    pub shell: clap_complete::Shell,
}

/// `all`, `list` and the registered reproductions ([`papers::REGISTRY`]), each
/// with what it reproduces (shown by `reproduce --help`, completed by the shells).
fn reproductions() -> PossibleValuesParser {
    let registered = papers::REGISTRY
        .iter()
        .map(|r| PossibleValue::new(r.name).help(format!("{} (scenarios/{})", r.title, r.file)));
    let values: Vec<PossibleValue> = [
        PossibleValue::new("all").help("every reproduction"),
        PossibleValue::new("list").help("print the names"),
    ]
    .into_iter()
    .chain(registered)
    .collect();
    PossibleValuesParser::new(values)
}

/// Why an option's value is refused (clap shows it after `invalid value 'X' for --opt: `).
#[derive(Debug, thiserror::Error)]
enum ValueError {
    /// A number that is infinite or NaN.
    #[error("not a finite number")]
    NotFinite,
    /// Not a number.
    #[error("expected a number")]
    NotANumber,
    /// A number ≤ 0 where it must be > 0.
    #[error("must be > 0, got {0}")]
    NotPositive(f64),
    /// A number < 0 where it must be ≥ 0.
    #[error("must be >= 0, got {0}")]
    Negative(f64),
    /// `--mode` not of three fields.
    #[error("expected ALPHA:ZETA:F0_HZ")]
    ModeFields,
    /// One field of `--mode` refused.
    #[error("{field} '{text}': {why}")]
    ModeField {
        /// `ALPHA`, `ZETA` or `F0_HZ`.
        field: &'static str,
        /// The field as given.
        text: String,
        /// Why it is refused.
        why: Box<ValueError>,
    },
    /// `--set` without `=` or with an empty path.
    #[error("expected PATH=VALUE")]
    NotPathValue,
    /// An empty directory name.
    #[error("needs a directory")]
    NoDirectory,
    /// An empty dotted path.
    #[error("needs a dotted path (e.g. actuator[0].afc.lambda)")]
    NoPath,
    /// `--steps` out of range or not an integer.
    #[error("expected an integer from 2 to 100000")]
    Steps,
}

/// A finite number.
fn number(s: &str) -> Result<f64, ValueError> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(ValueError::NotFinite),
        Err(_) => Err(ValueError::NotANumber),
    }
}

/// A finite number > 0.
fn positive(s: &str) -> Result<f64, ValueError> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ValueError::NotPositive(v))
    }
}

/// A finite number ≥ 0.
fn non_negative(s: &str) -> Result<f64, ValueError> {
    let v = number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ValueError::Negative(v))
    }
}

/// `ALPHA:ZETA:F0_HZ`.
fn mode(s: &str) -> Result<ModeSpec, ValueError> {
    let fields: Vec<&str> = s.split(':').collect();
    let [alpha, zeta, f0] = fields.as_slice() else {
        return Err(ValueError::ModeFields);
    };
    let field = |field: &'static str, f: fn(&str) -> Result<f64, ValueError>, x: &str| {
        f(x).map_err(|why| ValueError::ModeField {
            field,
            text: x.to_string(),
            why: Box::new(why),
        })
    };
    Ok(ModeSpec {
        alpha: field("ALPHA", number, alpha)?,
        zeta: field("ZETA", non_negative, zeta)?,
        f0_hz: field("F0_HZ", positive, f0)?,
    })
}

/// `PATH=VALUE`, both trimmed, PATH not empty (VALUE may hold '=').
fn set(s: &str) -> Result<(String, String), ValueError> {
    match s.split_once('=') {
        Some((p, v)) if !p.trim().is_empty() => Ok((p.trim().to_string(), v.trim().to_string())),
        _ => Err(ValueError::NotPathValue),
    }
}

/// A directory name (not empty).
fn directory(s: &str) -> Result<PathBuf, ValueError> {
    if s.is_empty() {
        Err(ValueError::NoDirectory)
    } else {
        Ok(PathBuf::from(s))
    }
}

/// A dotted path (trimmed, not empty).
fn path(s: &str) -> Result<String, ValueError> {
    match s.trim() {
        "" => Err(ValueError::NoPath),
        p => Ok(p.to_string()),
    }
}

/// An integer from 2 to 100 000.
fn steps(s: &str) -> Result<usize, ValueError> {
    match s.trim().parse::<usize>() {
        Ok(n) if (2..=100_000).contains(&n) => Ok(n),
        _ => Err(ValueError::Steps),
    }
}
