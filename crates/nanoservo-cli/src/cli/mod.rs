//! The `nanoservo` command line, on clap (derive): the subcommands and their flags are the
//! structs of `args` (their doc comments are `nanoservo SUB --help`), [`parse`] turns the
//! arguments into an [`Invocation`].
//!
//! `nanoservo SUB --help` and `nanoservo help SUB` print that subcommand's help, `--version`
//! the version, `completions SHELL` a completion script ([`completions`]). Options taking a
//! value accept `--name value` and `--name=value`, and the value may start with `-`
//! (`--modal -1e5:0.02:395`). Every problem is a [`UsageError`] with a one-line message (clap's
//! multi-line errors are written on one line); the binary prints it on stderr and exits with
//! code 2. `--json` is refused where a command has no JSON output (`export`, `completions`,
//! `--help`, `--version`).

mod args;
mod usage_error;

use args::{AnalyzeTarget, Cli, DesignTarget, FormatArg, Sub};
use clap::error::ErrorKind;
use clap::{CommandFactory, FromArgMatches};
use usage_error::err;
pub use usage_error::UsageError;

/// Discretization method of `analyze c2d`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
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
        float: sim_harness::run::FloatType,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `export FILE --format F [--convention C]`.
    Export {
        /// the scenario file
        file: std::path::PathBuf,
        /// output format
        format: sim_harness::export::Format,
        /// sign convention of the denominators
        convention: sim_harness::export::Convention,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `export FILE --format c-module --prefix P --out DIR [--cmsis]`.
    ExportCModule {
        /// the scenario file
        file: std::path::PathBuf,
        /// `--prefix`, `--out`, `--cmsis`
        options: sim_harness::export::c_module::CModuleOptions,
        /// `--set PATH=VALUE` overrides, in order
        sets: Vec<(String, String)>,
    },
    /// `sweep FILE --param PATH --from A --to B --steps N`.
    Sweep {
        /// the scenario file
        file: std::path::PathBuf,
        /// the grid and what to compute
        spec: sim_harness::sweep::SweepSpec,
        /// `--set PATH=VALUE` overrides applied before the swept value
        sets: Vec<(String, String)>,
        /// `--out DIR`
        out: Option<std::path::PathBuf>,
    },
    /// `--help`, `SUB --help`, `help SUB`, `--version`: the text clap renders, printed on
    /// stdout (exit code 0).
    Help(String),
    /// `completions SHELL`: the completion script ([`completions`]).
    Completions(clap_complete::Shell),
}

/// A parsed command line.
#[derive(Clone, Debug, PartialEq)]
pub struct Invocation {
    /// What to do.
    pub command: Command,
    /// `--json`: print JSON instead of tables.
    pub json: bool,
}

/// The command line's definition, as clap sees it (the help, the completions and the README
/// test read it): [`parse`] parses with it.
pub fn command() -> clap::Command {
    Cli::command()
}

/// The completion script of `nanoservo completions SHELL`.
pub fn completions(shell: clap_complete::Shell) -> String {
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command(), "nanoservo", &mut script);
    String::from_utf8_lossy(&script).into_owned()
}

/// Parses the arguments after the program name.
pub fn parse<I, S>(args: I) -> Result<Invocation, UsageError>
where
    I: IntoIterator<Item = S>,
    S: Into<String>,
{
    let args: Vec<String> = args.into_iter().map(Into::into).collect();
    let argv = std::iter::once("nanoservo".to_string()).chain(args.iter().cloned());
    let parsed = command()
        .try_get_matches_from(argv)
        .and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => invocation(cli),
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            // clap stops at --help wherever it is: a --json anywhere would go unnoticed
            let mut options = args.iter().take_while(|a| *a != "--");
            if options.any(|a| a == "--json" || a.starts_with("--json=")) {
                return err("--json does not apply to --help or --version (they print text)");
            }
            Ok(Invocation {
                command: Command::Help(e.render().to_string()),
                json: false,
            })
        }
        Err(e) => Err(UsageError::from_clap(&e, &command(), &args)),
    }
}

/// The [`Invocation`] of what clap parsed: the checks that involve more than one value.
fn invocation(cli: Cli) -> Result<Invocation, UsageError> {
    let (command, json) = match cli.command {
        Sub::Design {
            target: DesignTarget::Notch(a),
        } => {
            if a.f0_hz >= a.fs_hz / 2.0 {
                return err(format!(
                    "--f0 must be below Nyquist ({} Hz), got {}",
                    a.fs_hz / 2.0,
                    a.f0_hz
                ));
            }
            let notch = Command::DesignNotch {
                fs_hz: a.fs_hz,
                f0_hz: a.f0_hz,
                zeta_num: a.zeta_num,
                zeta_den: a.zeta_den,
            };
            (notch, a.json.json)
        }
        Sub::Analyze {
            target: AnalyzeTarget::C2d(a),
        } => {
            let c2d = Command::AnalyzeC2d {
                fs_hz: a.fs_hz,
                method: a.method,
                modes: a.modal,
                freqs_hz: a.freqs,
            };
            (c2d, a.json.json)
        }
        Sub::Reproduce(a) => {
            let json = a.json.json;
            (reproduce(a)?, json)
        }
        Sub::Run(a) => {
            let run = Command::Run {
                file: a.file,
                out: a.out,
                float: match a.float {
                    args::FloatArg::F64 => sim_harness::run::FloatType::F64,
                    args::FloatArg::F32 => sim_harness::run::FloatType::F32,
                },
                sets: a.set.sets,
            };
            (run, a.json.json)
        }
        Sub::Export(a) => {
            if a.json || cli.json {
                return err(
                    "--json does not apply to `export` (choose the output with --format c|rust|json)",
                );
            }
            (export(a)?, false)
        }
        Sub::Sweep(a) => {
            let json = a.json.json;
            (sweep(a)?, json)
        }
        Sub::Completions(a) => {
            if cli.json {
                return err("--json does not apply to `completions` (it prints a shell script)");
            }
            (Command::Completions(a.shell), false)
        }
    };
    Ok(Invocation {
        command,
        json: json || cli.json,
    })
}

/// `reproduce all|NAME|list`.
fn reproduce(a: args::ReproduceArgs) -> Result<Command, UsageError> {
    let sets = a.set.sets;
    if a.name == "list" {
        if !sets.is_empty() {
            return err("option --set does not apply to `reproduce list`");
        }
        if a.out.is_some() {
            return err("option --out does not apply to `reproduce list`");
        }
        return Ok(Command::ReproduceList);
    }
    if a.name == "all" && !sets.is_empty() {
        return err("--set applies to one reproduction (its paper file), not to `all`");
    }
    Ok(Command::Reproduce {
        name: a.name,
        out: a.out,
        sets,
    })
}

/// `export FILE --format c|rust|json [--convention C]` or
/// `export FILE --format c-module --prefix P --out DIR [--cmsis]`.
fn export(a: args::ExportArgs) -> Result<Command, UsageError> {
    let format = match a.format {
        FormatArg::C => sim_harness::export::Format::C,
        FormatArg::Rust => sim_harness::export::Format::Rust,
        FormatArg::Json => sim_harness::export::Format::Json,
        FormatArg::CModule => return export_c_module(a),
    };
    for (given, name) in [
        (a.prefix.is_some(), "prefix"),
        (a.out.is_some(), "out"),
        (a.cmsis, "cmsis"),
    ] {
        if given {
            return err(format!(
                "option --{name} only applies to `export --format c-module`"
            ));
        }
    }
    let convention = match a.convention {
        None | Some(args::ConventionArg::Papers) => sim_harness::export::Convention::Papers,
        Some(args::ConventionArg::Cmsis) => sim_harness::export::Convention::Cmsis,
    };
    Ok(Command::Export {
        file: a.file,
        format,
        convention,
        sets: a.set.sets,
    })
}

/// `export FILE --format c-module --prefix P --out DIR [--cmsis]`.
fn export_c_module(a: args::ExportArgs) -> Result<Command, UsageError> {
    if a.convention.is_some() {
        return err("option --convention does not apply to `export --format c-module`");
    }
    let Some(prefix) = a.prefix else {
        return err("`export --format c-module` needs --prefix P");
    };
    sim_harness::export::c_module::check_prefix(&prefix).map_err(|e| UsageError(e.to_string()))?;
    let Some(out) = a.out else {
        return err("`export --format c-module` needs --out DIR");
    };
    Ok(Command::ExportCModule {
        file: a.file,
        options: sim_harness::export::c_module::CModuleOptions {
            prefix,
            out,
            cmsis: a.cmsis,
        },
        sets: a.set.sets,
    })
}

/// `sweep FILE --param PATH --from A --to B --steps N [--log] [--simulate]`.
fn sweep(a: args::SweepArgs) -> Result<Command, UsageError> {
    if a.from == a.to {
        return err(format!("--from and --to must differ, both are {}", a.from));
    }
    if a.log && !(a.from > 0.0 && a.to > 0.0) {
        return err(format!(
            "--log needs --from and --to > 0, got {} and {}",
            a.from, a.to
        ));
    }
    Ok(Command::Sweep {
        file: a.file,
        spec: sim_harness::sweep::SweepSpec {
            param: a.param,
            from: a.from,
            to: a.to,
            steps: a.steps,
            spacing: if a.log {
                sim_harness::sweep::Spacing::Log
            } else {
                sim_harness::sweep::Spacing::Linear
            },
            simulate: a.simulate,
        },
        sets: a.set.sets,
        out: a.out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<Invocation, UsageError> {
        parse(s.split_whitespace())
    }

    #[test]
    fn the_clap_definition_is_consistent() {
        command().debug_assert();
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
        for line in [
            "--json design notch --fs 2000 --f0 112 --zeta-num 0.02 --zeta-den 0.4",
            "design notch --fs 2000 --json --f0 112 --zeta-num 0.02 --zeta-den 0.4",
        ] {
            let a = p(line).unwrap();
            assert!(a.json, "{line}");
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
                float: sim_harness::run::FloatType::F64,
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
        assert!(spec.simulate && spec.spacing == sim_harness::sweep::Spacing::Linear);
        assert_eq!(sets, vec![("x".into(), "2".into())]);
        assert_eq!(out, None);
        let l = p("sweep f.toml --param a --from 1 --to 10 --steps 2 --log").unwrap();
        let Command::Sweep { spec, .. } = l.command else {
            panic!("not a sweep")
        };
        assert_eq!(spec.spacing, sim_harness::sweep::Spacing::Log);
    }

    #[test]
    fn export_c_module_parses() {
        let a = p("export f.toml --format c-module --prefix afc --out d --cmsis").unwrap();
        assert_eq!(
            a.command,
            Command::ExportCModule {
                file: "f.toml".into(),
                options: sim_harness::export::c_module::CModuleOptions {
                    prefix: "afc".into(),
                    out: "d".into(),
                    cmsis: true
                },
                sets: vec![]
            }
        );
        let b = p("export f.toml --format rust --convention cmsis").unwrap();
        assert_eq!(
            b.command,
            Command::Export {
                file: "f.toml".into(),
                format: sim_harness::export::Format::Rust,
                convention: sim_harness::export::Convention::Cmsis,
                sets: vec![]
            }
        );
    }

    #[test]
    fn help_and_version_are_text() {
        for line in [
            "--help",
            "-h",
            "help",
            "run --help",
            "help sweep",
            "--version",
            "-V",
        ] {
            let Command::Help(text) = p(line).unwrap().command else {
                panic!("{line}: not help")
            };
            assert!(text.contains("nanoservo"), "{line}: {text}");
        }
    }

    #[test]
    fn bad_arguments_are_one_line_errors() {
        for bad in [
            "",
            "frobnicate",
            "design",
            "design notch --fs 2000",
            "design notch --fs abc --f0 1 --zeta-num 0 --zeta-den 1",
            "design notch --fs 2000 --f0 1500 --zeta-num 0 --zeta-den 1",
            "design notch --fs 2000 --f0 100 --zeta-num 0 --zeta-den 1 --modal 1:1:1",
            "analyze c2d --fs 2000 --method foh --modal 1:0.1:10 --freqs 10",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1 --freqs 10",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1:10 --freqs 10,-3",
            "analyze c2d --fs 2000 --method zoh --modal 1:0.1:10 --freqs",
            "reproduce",
            "reproduce nope",
            "reproduce all extra",
            "reproduce all --bogus",
            "reproduce all --json=1",
            "reproduce list --out d",
            "design notch --fs 1 --fs 2 --f0 0.1 --zeta-num 0 --zeta-den 1",
            "run f.toml --set novalue",
            "run f.toml --set =3",
            "run f.toml --log",
            "run f.toml --float f16",
            "export f.toml --format c --simulate",
            "export f.toml --format c --json",
            "export f.toml --format c --cmsis",
            "export f.toml --format c-module --out d",
            "export f.toml --format c-module --prefix 9x --out d",
            "export f.toml --format c-module --prefix p --out d --json",
            "--json export f.toml --format c",
            "sweep f.toml --param a --from 1 --to 2",
            "sweep f.toml --param a --from 1 --to 1 --steps 3",
            "sweep f.toml --param a --from 1 --to 2 --steps 2.5",
            "sweep f.toml --param a --from 0 --to 2 --steps 3 --log",
            "sweep f.toml --from 1 --to 2 --steps 3",
            "sweep f.toml --param a --from 1 --to 2 --steps 3 --format c",
            "sweep",
            "completions",
            "completions tcsh",
            "completions bash --json",
            "--json completions bash",
            "--help --json",
            "--json --help",
            "run --help --json",
            "--version --json",
        ] {
            let e = p(bad).unwrap_err();
            assert!(!e.0.is_empty() && !e.0.contains('\n'), "{bad:?}: {e}");
        }
    }
}
