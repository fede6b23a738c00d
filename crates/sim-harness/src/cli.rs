//! Argument parsing of the `nanoservo` command line (hand-rolled, no dependencies).
//!
//! Grammar: `nanoservo <command> <subcommand> [options]`, options as `--name value` or
//! `--name=value`. An option that takes a value always consumes the next argument, even if it
//! starts with `-`: `--modal -1e5:0.02:395` and `--modal=-1e5:0.02:395` are the same. Flags
//! (`--json`, `--help`) take no value. Every problem is a [`UsageError`] with a one-line
//! message; the binary prints it on stderr and exits with code 2.

use core::fmt;

/// Usage text printed by `nanoservo --help`.
pub const USAGE: &str = "\
nanoservo: precision motion-control design and paper reproductions

USAGE:
  nanoservo design notch --fs HZ --f0 HZ --zeta-num Z --zeta-den Z [--json]
      matched-z notch (s^2+2 zn w0 s+w0^2)/(s^2+2 zd w0 s+w0^2), DC gain 1
  nanoservo analyze c2d --fs HZ --method zoh|matched|tustin --modal A:Z:F0,... --freqs F,...
      [--json]
      discretize the modal sum  sum A/(s^2+2 Z w0 s+w0^2), w0 = 2 pi F0, and print its
      frequency response (phase unwrapped from 0 Hz)
  nanoservo reproduce all|<name> [--set PATH=VALUE]... [--json] [--out DIR]
      paper reproductions, paper vs ours (names: see `nanoservo reproduce list`);
      --out DIR also writes figures (SVG) and traces (CSV) into DIR/<name>/ (all: one
      folder per paper, DIR/afc-diso/ ... DIR/miic/, and DIR/index.html)
  nanoservo reproduce list [--json]
  nanoservo run FILE.toml [--set PATH=VALUE]... [--float f64|f32] [--json] [--out DIR]
      scenario file (see scenarios/README.md): design what is `auto`, margins and
      stability, simulation summary; --out DIR writes trace.csv, SVG figures, report.json;
      the simulation runs the firmware's controller (afc_core::MisoController) in the
      --float type (default f64; f32 is the firmware's arithmetic), the plants in f64
  nanoservo export FILE.toml --format c|rust|json [--convention papers|cmsis]
      [--set PATH=VALUE]...
      every designed coefficient of the scenario, sign convention at the top
  nanoservo export FILE.toml --format c-module --prefix P --out DIR [--cmsis]
      [--set PATH=VALUE]...
      the [[actuator]] stage's complete f32 controller (what `run --float f32` simulates)
      as a C99 module DIR/P.h + DIR/P.c: P_init(&s) once, P_tick(&s, e, u) per sample;
      --cmsis: the cascades call CMSIS-DSP's arm_biquad_cascade_df2T_f32
  nanoservo sweep FILE.toml --param PATH --from A --to B --steps N [--log] [--simulate]
      [--set PATH=VALUE]... [--json] [--out DIR]
      design and stability of an [[actuator]] scenario at N values of PATH (linear, or
      logarithmic with --log), in parallel; stability boundaries refined by bisection;
      --simulate adds the simulated error RMS; --out DIR writes sweep.csv and sweep.svg
  nanoservo --help

Options taking a value accept `--name value` and `--name=value`; a value may start with '-'.
--set PATH=VALUE (repeatable) overrides one value of the file before it is parsed: PATH is
dotted with indices (duration_s, actuator[1].plant.modes[0].f0_hz, actuator[0].afc.lambda),
VALUE is TOML (3.5, true, [1.0, 2.0], \"auto\") or a bare word taken as a string.
Progress bars are drawn on stderr when it is a terminal (never with --json).
Warnings (the run succeeded, but look) are lines `nanoservo: warning: ...` on stderr and,
with --json, a \"warnings\" array (run, analyze c2d).
Exit codes: 0 success; 1 failure; 2 bad arguments or scenario file (one line on stderr);
3 `run`: the loop that runs is unstable (stability verdict \"unstable\"; report printed).
";

/// A one-line description of what is wrong with the arguments.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UsageError(pub String);

impl fmt::Display for UsageError {
    /// The message on one line: control characters of echoed arguments (e.g. a newline) are
    /// written escaped (`\n`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            if c.is_control() {
                write!(f, "{}", c.escape_default())?;
            } else {
                fmt::Write::write_char(f, c)?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for UsageError {}

fn err<T>(msg: impl Into<String>) -> Result<T, UsageError> {
    Err(UsageError(msg.into()))
}

/// Discretization method of `analyze c2d`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum C2dMethod {
    /// Zero-order hold (exact for piecewise-constant inputs).
    Zoh,
    /// Matched pole-zero with the DC gain matched.
    Matched,
    /// Tustin (bilinear), no pre-warping.
    Tustin,
}

impl C2dMethod {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Zoh => "zoh",
            Self::Matched => "matched",
            Self::Tustin => "tustin",
        }
    }
}

/// One mode `ALPHA / (s² + 2 ZETA ω0 s + ω0²)`, `ω0 = 2π F0_HZ`, as given by `--modal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeSpec {
    /// Residue α (output unit · s⁻² per input unit).
    pub alpha: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// Natural frequency, Hz.
    pub f0_hz: f64,
}

/// A parsed command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `design notch`.
    DesignNotch {
        /// sample rate, Hz
        fs_hz: f64,
        /// notch centre, Hz
        f0_hz: f64,
        /// numerator damping ratio
        zeta_num: f64,
        /// denominator damping ratio
        zeta_den: f64,
    },
    /// `analyze c2d`.
    AnalyzeC2d {
        /// sample rate, Hz
        fs_hz: f64,
        /// discretization method
        method: C2dMethod,
        /// the modes of the modal sum
        modes: Vec<ModeSpec>,
        /// frequencies at which to print the response, Hz
        freqs_hz: Vec<f64>,
    },
    /// `reproduce <name>` (`all` runs every reproduction).
    Reproduce {
        /// `all` or a reproduction name
        name: String,
        /// `--out DIR`: where to write figures and traces
        out: Option<std::path::PathBuf>,
        /// `--set PATH=VALUE` overrides of the reproduction's paper file, in order (one
        /// reproduction only)
        sets: Vec<(String, String)>,
    },
    /// `reproduce list`.
    ReproduceList,
    /// `run FILE`.
    Run {
        /// the scenario file
        file: std::path::PathBuf,
        /// `--out DIR`
        out: Option<std::path::PathBuf>,
        /// `--float f64|f32`: the controller's float type in the simulation
        float: crate::run::FloatType,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `export FILE --format F [--convention C]`.
    Export {
        /// the scenario file
        file: std::path::PathBuf,
        /// output format
        format: crate::export::Format,
        /// sign convention of the denominators
        convention: crate::export::Convention,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `export FILE --format c-module --prefix P --out DIR [--cmsis]`.
    ExportCModule {
        /// the scenario file
        file: std::path::PathBuf,
        /// `--prefix`, `--out`, `--cmsis`
        options: crate::export::c_module::CModuleOptions,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `sweep FILE --param PATH --from A --to B --steps N`.
    Sweep {
        /// the scenario file
        file: std::path::PathBuf,
        /// the grid and what to compute
        spec: crate::sweep::SweepSpec,
        /// `--set PATH=VALUE` overrides applied before the swept value
        sets: Vec<(String, String)>,
        /// `--out DIR`
        out: Option<std::path::PathBuf>,
    },
    /// `--help`.
    Help,
}

/// A parsed command line.
#[derive(Clone, Debug, PartialEq)]
pub struct Invocation {
    /// What to do.
    pub command: Command,
    /// `--json`: print JSON instead of tables.
    pub json: bool,
}

/// Options that take a value.
const VALUE_OPTIONS: &[&str] = &[
    "fs",
    "f0",
    "zeta-num",
    "zeta-den",
    "method",
    "modal",
    "freqs",
    "out",
    "format",
    "convention",
    "set",
    "param",
    "from",
    "to",
    "float",
    "steps",
    "prefix",
];
/// Value options that may be given more than once (in order).
const REPEATABLE: &[&str] = &["set"];
/// Options that take no value.
const FLAGS: &[&str] = &["json", "help", "log", "simulate", "cmsis"];
/// Flags that only `sweep` takes.
const SWEEP_FLAGS: &[&str] = &["log", "simulate"];

/// Options and positionals before they are interpreted.
#[derive(Default)]
struct Raw {
    positionals: Vec<String>,
    values: Vec<(String, String)>,
    flags: Vec<String>,
}

fn looks_like_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

fn split(args: Vec<String>) -> Result<Raw, UsageError> {
    let mut raw = Raw::default();
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        if arg == "--" {
            raw.positionals.extend(it.by_ref());
            break;
        }
        if let Some(body) = arg.strip_prefix("--") {
            let (name, inline) = match body.split_once('=') {
                Some((n, v)) => (n.to_string(), Some(v.to_string())),
                None => (body.to_string(), None),
            };
            if VALUE_OPTIONS.contains(&name.as_str()) {
                let value = match inline {
                    Some(v) => v,
                    None => match it.next() {
                        Some(v) => v,
                        None => return err(format!("option --{name} needs a value")),
                    },
                };
                if !REPEATABLE.contains(&name.as_str())
                    && raw.values.iter().any(|(n, _)| *n == name)
                {
                    return err(format!("option --{name} given more than once"));
                }
                raw.values.push((name, value));
            } else if FLAGS.contains(&name.as_str()) {
                if inline.is_some() {
                    return err(format!("option --{name} takes no value"));
                }
                raw.flags.push(name);
            } else {
                return err(format!("unknown option --{name}"));
            }
        } else if arg == "-h" {
            raw.flags.push("help".to_string());
        } else if arg.starts_with('-') && arg.len() > 1 && !looks_like_number(&arg) {
            return err(format!("unknown option {arg}"));
        } else {
            raw.positionals.push(arg);
        }
    }
    Ok(raw)
}

impl Raw {
    fn check_allowed(&self, command: &str, allowed: &[&str]) -> Result<(), UsageError> {
        for (name, _) in &self.values {
            if !allowed.contains(&name.as_str()) {
                return err(format!("option --{name} does not apply to `{command}`"));
            }
        }
        Ok(())
    }

    /// Every `--set PATH=VALUE`, in order.
    fn sets(&self) -> Result<Vec<(String, String)>, UsageError> {
        self.values
            .iter()
            .filter(|(n, _)| n == "set")
            .map(|(_, v)| match v.split_once('=') {
                Some((p, x)) if !p.trim().is_empty() => {
                    Ok((p.trim().to_string(), x.trim().to_string()))
                }
                _ => err(format!("--set: expected PATH=VALUE, got '{v}'")),
            })
            .collect()
    }

    fn out(&self) -> Result<Option<std::path::PathBuf>, UsageError> {
        match self.value("out") {
            Some("") => err("--out needs a directory"),
            v => Ok(v.map(std::path::PathBuf::from)),
        }
    }

    fn flag(&self, name: &str) -> bool {
        self.flags.iter().any(|f| f == name)
    }

    fn value(&self, name: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn required(&self, command: &str, name: &str) -> Result<&str, UsageError> {
        match self.value(name) {
            Some(v) => Ok(v),
            None => err(format!("`{command}` needs --{name}")),
        }
    }

    fn number(&self, command: &str, name: &str) -> Result<f64, UsageError> {
        parse_number(name, self.required(command, name)?)
    }
}

fn parse_number(what: &str, s: &str) -> Result<f64, UsageError> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => err(format!("--{what}: '{s}' is not a finite number")),
        Err(_) => err(format!("--{what}: expected a number, got '{s}'")),
    }
}

fn positive(what: &str, v: f64) -> Result<f64, UsageError> {
    if v > 0.0 {
        Ok(v)
    } else {
        err(format!("--{what} must be > 0, got {v}"))
    }
}

fn non_negative(what: &str, v: f64) -> Result<f64, UsageError> {
    if v >= 0.0 {
        Ok(v)
    } else {
        err(format!("--{what} must be >= 0, got {v}"))
    }
}

/// Parses `ALPHA:ZETA:F0_HZ,...`.
pub fn parse_modal(s: &str) -> Result<Vec<ModeSpec>, UsageError> {
    let mut modes = Vec::new();
    for (i, item) in s.split(',').enumerate() {
        let fields: Vec<&str> = item.split(':').collect();
        let [alpha, zeta, f0] = fields.as_slice() else {
            return err(format!(
                "--modal: mode {} is '{item}', expected ALPHA:ZETA:F0_HZ",
                i + 1
            ));
        };
        let alpha = parse_number("modal", alpha)?;
        let zeta = non_negative("modal zeta", parse_number("modal", zeta)?)?;
        let f0_hz = positive("modal F0_HZ", parse_number("modal", f0)?)?;
        modes.push(ModeSpec { alpha, zeta, f0_hz });
    }
    Ok(modes)
}

/// Parses `F1,F2,...` (Hz, each >= 0).
pub fn parse_freqs(s: &str) -> Result<Vec<f64>, UsageError> {
    s.split(',')
        .map(|f| parse_number("freqs", f).and_then(|v| non_negative("freqs", v)))
        .collect()
}

/// Parses the arguments after the program name.
pub fn parse<I, S>(args: I) -> Result<Invocation, UsageError>
where
    I: IntoIterator<Item = S>,
    S: Into<String>,
{
    let raw = split(args.into_iter().map(Into::into).collect())?;
    let json = raw.flags.iter().any(|f| f == "json");
    if raw.flags.iter().any(|f| f == "help") {
        return Ok(Invocation {
            command: Command::Help,
            json,
        });
    }
    let pos: Vec<&str> = raw.positionals.iter().map(String::as_str).collect();
    if pos.first() != Some(&"sweep") {
        if let Some(f) = raw.flags.iter().find(|f| SWEEP_FLAGS.contains(&f.as_str())) {
            return err(format!("option --{f} only applies to `sweep`"));
        }
    }
    if raw.flag("cmsis")
        && (pos.first() != Some(&"export") || raw.value("format") != Some("c-module"))
    {
        return err("option --cmsis only applies to `export --format c-module`");
    }
    let command = match pos.as_slice() {
        [] => return err("missing command (try `nanoservo --help`)"),
        ["help"] => Command::Help,
        [cmd, ..]
            if !["design", "analyze", "reproduce", "run", "export", "sweep"].contains(cmd) =>
        {
            return err(format!("unknown command '{cmd}' (try `nanoservo --help`)"))
        }
        [_, _, extra, ..] => return err(format!("unexpected argument '{extra}'")),
        ["design", "notch"] => {
            let c = "design notch";
            raw.check_allowed(c, &["fs", "f0", "zeta-num", "zeta-den"])?;
            let fs_hz = positive("fs", raw.number(c, "fs")?)?;
            let f0_hz = positive("f0", raw.number(c, "f0")?)?;
            if f0_hz >= fs_hz / 2.0 {
                return err(format!(
                    "--f0 must be below Nyquist ({} Hz), got {f0_hz}",
                    fs_hz / 2.0
                ));
            }
            let zeta_num = non_negative("zeta-num", raw.number(c, "zeta-num")?)?;
            let zeta_den = positive("zeta-den", raw.number(c, "zeta-den")?)?;
            Command::DesignNotch {
                fs_hz,
                f0_hz,
                zeta_num,
                zeta_den,
            }
        }
        ["design", other] => return err(format!("unknown design target '{other}' (try: notch)")),
        ["design"] => return err("`design` needs a target (try: design notch)"),
        ["analyze", "c2d"] => {
            let c = "analyze c2d";
            raw.check_allowed(c, &["fs", "method", "modal", "freqs"])?;
            let fs_hz = positive("fs", raw.number(c, "fs")?)?;
            let method = match raw.required(c, "method")? {
                "zoh" => C2dMethod::Zoh,
                "matched" => C2dMethod::Matched,
                "tustin" => C2dMethod::Tustin,
                other => {
                    return err(format!(
                        "--method: unknown method '{other}' (expected zoh, matched or tustin)"
                    ))
                }
            };
            let modes = parse_modal(raw.required(c, "modal")?)?;
            let freqs_hz = parse_freqs(raw.required(c, "freqs")?)?;
            Command::AnalyzeC2d {
                fs_hz,
                method,
                modes,
                freqs_hz,
            }
        }
        ["analyze", other] => return err(format!("unknown analysis '{other}' (try: c2d)")),
        ["analyze"] => return err("`analyze` needs a target (try: analyze c2d)"),
        ["reproduce", "list"] => {
            raw.check_allowed("reproduce list", &[])?;
            Command::ReproduceList
        }
        ["reproduce", name] => {
            raw.check_allowed("reproduce", &["out", "set"])?;
            let out = match raw.value("out") {
                Some("") => return err("--out needs a directory"),
                v => v.map(std::path::PathBuf::from),
            };
            let sets = raw.sets()?;
            if *name == "all" && !sets.is_empty() {
                return err("--set applies to one reproduction (its paper file), not to `all`");
            }
            Command::Reproduce {
                name: (*name).to_string(),
                out,
                sets,
            }
        }
        ["reproduce"] => return err("`reproduce` needs a name: all, or see `reproduce list`"),
        ["run", file] => {
            raw.check_allowed("run", &["out", "set", "float"])?;
            let float = match raw.value("float").unwrap_or("f64") {
                "f64" => crate::run::FloatType::F64,
                "f32" => crate::run::FloatType::F32,
                other => {
                    return err(format!(
                        "--float: unknown float type '{other}' (expected f64 or f32)"
                    ))
                }
            };
            Command::Run {
                file: std::path::PathBuf::from(file),
                out: raw.out()?,
                float,
                sets: raw.sets()?,
            }
        }
        ["sweep", file] => {
            let c = "sweep";
            raw.check_allowed(c, &["param", "from", "to", "steps", "set", "out"])?;
            let param = raw.required(c, "param")?.trim().to_string();
            if param.is_empty() {
                return err("--param needs a dotted path (e.g. actuator[0].afc.lambda)");
            }
            let from = raw.number(c, "from")?;
            let to = raw.number(c, "to")?;
            if from == to {
                return err(format!("--from and --to must differ, both are {from}"));
            }
            let steps_text = raw.required(c, "steps")?;
            let steps = match steps_text.trim().parse::<usize>() {
                Ok(n) if (2..=100_000).contains(&n) => n,
                _ => {
                    return err(format!(
                        "--steps: expected an integer from 2 to 100000, got '{steps_text}'"
                    ))
                }
            };
            let log = raw.flag("log");
            if log && !(from > 0.0 && to > 0.0) {
                return err(format!(
                    "--log needs --from and --to > 0, got {from} and {to}"
                ));
            }
            Command::Sweep {
                file: std::path::PathBuf::from(file),
                spec: crate::sweep::SweepSpec {
                    param,
                    from,
                    to,
                    steps,
                    spacing: if log {
                        crate::sweep::Spacing::Log
                    } else {
                        crate::sweep::Spacing::Linear
                    },
                    simulate: raw.flag("simulate"),
                },
                sets: raw.sets()?,
                out: raw.out()?,
            }
        }
        ["export", file] if raw.value("format") == Some("c-module") => {
            raw.check_allowed(
                "export --format c-module",
                &["format", "prefix", "out", "set"],
            )?;
            let prefix = raw.required("export --format c-module", "prefix")?;
            crate::export::c_module::check_prefix(prefix).map_err(UsageError)?;
            let Some(out) = raw.out()? else {
                return err("`export --format c-module` needs --out DIR");
            };
            Command::ExportCModule {
                file: std::path::PathBuf::from(file),
                options: crate::export::c_module::CModuleOptions {
                    prefix: prefix.to_string(),
                    out,
                    cmsis: raw.flag("cmsis"),
                },
                sets: raw.sets()?,
            }
        }
        ["export", file] => {
            raw.check_allowed("export", &["format", "convention", "set"])?;
            let format = match raw.required("export", "format")? {
                "c" => crate::export::Format::C,
                "rust" => crate::export::Format::Rust,
                "json" => crate::export::Format::Json,
                other => {
                    return err(format!(
                        "--format: unknown format '{other}' (expected c, rust, json or c-module)"
                    ))
                }
            };
            let convention = match raw.value("convention").unwrap_or("papers") {
                "papers" => crate::export::Convention::Papers,
                "cmsis" => crate::export::Convention::Cmsis,
                other => {
                    return err(format!(
                        "--convention: unknown convention '{other}' (expected papers or cmsis)"
                    ))
                }
            };
            Command::Export {
                file: std::path::PathBuf::from(file),
                format,
                convention,
                sets: raw.sets()?,
            }
        }
        ["run" | "export" | "sweep"] => {
            return err("`run`/`export`/`sweep` need a scenario file (FILE.toml)")
        }
        [_, ..] => return err("bad command line (try `nanoservo --help`)"),
    };
    if json && matches!(command, Command::Export { .. }) {
        return err(
            "--json does not apply to `export` (choose the output with --format c|rust|json)",
        );
    }
    Ok(Invocation { command, json })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<Invocation, UsageError> {
        parse(s.split_whitespace())
    }

    #[test]
    fn negative_values_after_value_options_are_values() {
        let a = p("analyze c2d --fs 2000 --method zoh --modal -1e5:0.02:395 --freqs 10").unwrap();
        let b = p("analyze c2d --fs=2000 --method=zoh --modal=-1e5:0.02:395 --freqs=10").unwrap();
        assert_eq!(a, b);
        let Command::AnalyzeC2d { modes, .. } = a.command else {
            panic!("wrong command")
        };
        assert_eq!(
            modes,
            vec![ModeSpec {
                alpha: -1e5,
                zeta: 0.02,
                f0_hz: 395.0
            }]
        );
    }

    #[test]
    fn design_notch_parses_with_json_anywhere() {
        let a = p("--json design notch --fs 2000 --f0 112 --zeta-num 0.02 --zeta-den 0.4").unwrap();
        assert!(a.json);
        assert_eq!(
            a.command,
            Command::DesignNotch {
                fs_hz: 2000.0,
                f0_hz: 112.0,
                zeta_num: 0.02,
                zeta_den: 0.4
            }
        );
    }

    #[test]
    fn set_is_repeatable_and_sweep_parses() {
        let a = p("run f.toml --set a=1 --set=b.c[0]=x=y --json").unwrap();
        assert_eq!(
            a.command,
            Command::Run {
                file: "f.toml".into(),
                out: None,
                sets: vec![("a".into(), "1".into()), ("b.c[0]".into(), "x=y".into())],
                float: crate::run::FloatType::F64,
            }
        );
        let s = p("sweep f.toml --param a.b --from -1 --to 1e3 --steps 5 --simulate --set x=2")
            .unwrap();
        let Command::Sweep {
            spec, sets, out, ..
        } = s.command
        else {
            panic!("not a sweep")
        };
        assert_eq!((spec.from, spec.to, spec.steps), (-1.0, 1e3, 5));
        assert!(spec.simulate && spec.spacing == crate::sweep::Spacing::Linear);
        assert_eq!(sets, vec![("x".into(), "2".into())]);
        assert_eq!(out, None);
        let l = p("sweep f.toml --param a --from 1 --to 10 --steps 2 --log").unwrap();
        let Command::Sweep { spec, .. } = l.command else {
            panic!("not a sweep")
        };
        assert_eq!(spec.spacing, crate::sweep::Spacing::Log);
    }

    #[test]
    fn bad_arguments_are_one_line_errors() {
        for bad in [
            "",
            "frobnicate",
            "design notch --fs 2000",
            "design notch --fs abc --f0 1 --zeta-num 0 --zeta-den 1",
            "design notch --fs 2000 --f0 1500 --zeta-num 0 --zeta-den 1",
            "design notch --fs 2000 --f0 100 --zeta-num 0 --zeta-den 1 --modal 1:1:1",
            "analyze c2d --fs 2000 --method foh --modal 1:0.1:10 --freqs 10",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1 --freqs 10",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1:10 --freqs 10,-3",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1:10 --freqs",
            "reproduce",
            "reproduce all extra",
            "reproduce all --bogus",
            "reproduce all --json=1",
            "design notch --fs 1 --fs 2 --f0 0.1 --zeta-num 0 --zeta-den 1",
            "run f.toml --set novalue",
            "run f.toml --set =3",
            "run f.toml --log",
            "export f.toml --format c --simulate",
            "sweep f.toml --param a --from 1 --to 2",
            "sweep f.toml --param a --from 1 --to 1 --steps 3",
            "sweep f.toml --param a --from 1 --to 2 --steps 2.5",
            "sweep f.toml --param a --from 0 --to 2 --steps 3 --log",
            "sweep f.toml --from 1 --to 2 --steps 3",
            "sweep f.toml --param a --from 1 --to 2 --steps 3 --format c",
            "sweep",
        ] {
            let e = p(bad).unwrap_err();
            assert!(!e.0.is_empty() && !e.0.contains('\n'), "{bad:?}: {e}");
        }
    }
}
