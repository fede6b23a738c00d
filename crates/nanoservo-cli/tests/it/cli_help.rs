//! Issue 15 §2: the command line on clap — every subcommand's own help (`SUB --help`,
//! `help SUB`), `--version`, shell completions, one-line usage errors, `--json` refused where
//! it does not apply, and every flag in the README.

use std::process::{Command, Output};

fn nanoservo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .output()
        .expect("the nanoservo binary runs")
}

/// stdout of a run that must succeed with nothing on stderr.
fn ok_stdout(args: &[&str]) -> String {
    let out = nanoservo(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty(), "{args:?}");
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// The one line on stderr of a usage error (exit 2, nothing on stdout).
fn usage_error(args: &[&str]) -> String {
    let out = nanoservo(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.starts_with("nanoservo: error: "), "{args:?}: {err}");
    err
}

/// Every leaf subcommand (`design notch`, …, `completions`) as its path of names, with its
/// clap definition.
fn leaves() -> Vec<(Vec<String>, clap::Command)> {
    fn walk(cmd: &clap::Command, path: &[String], out: &mut Vec<(Vec<String>, clap::Command)>) {
        for sub in cmd.get_subcommands() {
            let mut p = path.to_vec();
            p.push(sub.get_name().to_string());
            if sub.get_subcommands().next().is_none() {
                out.push((p, sub.clone()));
            } else {
                walk(sub, &p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(&nanoservo_cli::cli::command(), &[], &mut out);
    out
}

/// The long options a user can type on a subcommand (the hidden ones — `export --json`,
/// kept to refuse it with a clear message — excluded).
fn flags(cmd: &clap::Command) -> Vec<String> {
    cmd.get_arguments()
        .filter(|a| !a.is_hide_set())
        .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
        .collect()
}

#[test]
fn version_prints_the_package_version() {
    for flag in ["--version", "-V"] {
        assert_eq!(
            ok_stdout(&[flag]),
            format!("nanoservo {}\n", env!("CARGO_PKG_VERSION"))
        );
    }
}

/// `nanoservo SUB --help` is that subcommand's own help: its usage line, every flag with its
/// doc line; `nanoservo help SUB` prints the same text. The seven leaves are all there.
#[test]
fn every_subcommand_help_lists_each_flag_with_its_doc() {
    let leaves = leaves();
    let names: Vec<String> = leaves.iter().map(|(p, _)| p.join(" ")).collect();
    assert_eq!(
        names,
        [
            "design notch",
            "analyze c2d",
            "reproduce",
            "run",
            "export",
            "sweep",
            "completions"
        ]
    );
    for (path, cmd) in &leaves {
        let p: Vec<&str> = path.iter().map(String::as_str).collect();
        let help = ok_stdout(&[p.as_slice(), &["--help"]].concat());
        assert!(
            help.contains(&format!("Usage: nanoservo {}", path.join(" "))),
            "{path:?}: {help}"
        );
        for arg in cmd.get_arguments().filter(|a| !a.is_hide_set()) {
            if let Some(long) = arg.get_long() {
                assert!(help.contains(&format!("--{long}")), "{path:?} --{long}");
            }
            // the first words of the doc comment are in the help
            let doc = arg
                .get_help()
                .expect("every argument has a doc comment")
                .to_string();
            let start: String = doc.chars().take(30).collect();
            assert!(
                help.contains(&start),
                "{path:?} {:?}: {start}",
                arg.get_id()
            );
        }
        for hidden in cmd.get_arguments().filter(|a| a.is_hide_set()) {
            let long = format!("--{}", hidden.get_long().unwrap_or_default());
            assert!(
                !help.contains(&format!("{long} ")),
                "{path:?}: {long} shown"
            );
        }
        assert_eq!(
            ok_stdout(&[&["help"], p.as_slice()].concat()),
            help,
            "{path:?}"
        );
    }
    // the top-level help names every command and keeps the exit codes and --set paragraphs
    let top = ok_stdout(&["--help"]);
    for (path, _) in &leaves {
        assert!(top.contains(&format!("\n  {} ", path[0])), "{}", path[0]);
    }
    assert!(top.contains("Exit codes: 0 success; 1 failure; 2 bad arguments"));
    assert!(top.contains("--set PATH=VALUE (repeatable)"));
    assert_eq!(ok_stdout(&["help"]), top);
    // units in the docs: the sample rate's, the frequencies'
    let notch = ok_stdout(&["design", "notch", "--help"]);
    assert!(notch.contains("Sample rate, Hz") && notch.contains("centre frequency f0, Hz"));
}

/// `completions SHELL` prints a non-empty script naming every subcommand and a flag of each
/// level, for every shell clap_complete supports.
#[test]
fn completions_mention_every_subcommand() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = ok_stdout(&["completions", shell]);
        assert!(script.len() > 1000, "{shell}: {} bytes", script.len());
        for (path, cmd) in leaves() {
            for name in &path {
                assert!(script.contains(name.as_str()), "{shell}: {name}");
            }
            for f in flags(&cmd) {
                // fish and powershell write the long name without its dashes
                assert!(script.contains(f.trim_start_matches('-')), "{shell}: {f}");
            }
        }
    }
}

/// A usage error from clap is one line (no usage block, no tip paragraph) with exit 2, names
/// what is wrong in clap's words and where to look.
#[test]
fn clap_usage_errors_are_one_line_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&[], "'nanoservo' needs a subcommand (one of: design, analyze, reproduce"),
        (&["design"], "'nanoservo design' needs a subcommand (one of: notch"),
        (&["desing", "notch"], "unknown command 'desing'; a similar subcommand exists: 'design'"),
        (
            &["run", "f.toml", "--jsno"],
            "unexpected argument '--jsno'; a similar argument exists: '--json' (try 'nanoservo run --help')",
        ),
        (
            &["design", "notch", "--fs", "x", "--f0", "1", "--zeta-num", "0", "--zeta-den", "1"],
            "invalid value 'x' for --fs: expected a number (try 'nanoservo design notch --help')",
        ),
        (
            &["design", "notch", "--fs", "2000"],
            "missing --f0 <HZ>, --zeta-num <ZETA>, --zeta-den <ZETA> (try 'nanoservo design notch --help')",
        ),
        (
            &["analyze", "c2d", "--fs", "2000", "--method", "foh", "--modal", "1:0.1:10", "--freqs", "1"],
            "--method: unknown method 'foh' (possible values: zoh, matched, tustin)",
        ),
        (&["reproduce", "afc-diso", "--out"], "--out needs a value"),
        (&["run", "f.toml", "--float", "f16"], "--float: unknown type 'f16' (possible values: f64, f32)"),
        (&["completions", "tcsh"], "unknown shell 'tcsh'"),
        (
            &["design", "notch", "--fs", "1", "--fs", "2"],
            "option --fs given more than once",
        ),
    ];
    for (args, expected) in cases {
        let err = usage_error(args);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

/// Issue 14: `--json` means JSON on every command, or the command refuses it — never accepted
/// silently: `export` (c-module too), `completions`, `--help`, `help SUB`, `--version`, before
/// or after the command.
#[test]
fn json_is_refused_where_it_does_not_apply() {
    let f = format!(
        "{}/../../scenarios/afc_diso.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let dir = std::env::temp_dir().join(format!("nanoservo-cli-help-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["export", &f, "--format", "c", "--json"],
            "--json does not apply to `export`",
        ),
        (
            &["--json", "export", &f, "--format", "rust"],
            "--json does not apply to `export`",
        ),
        (
            &[
                "export", &f, "--format", "c-module", "--prefix", "afc", "--out", d, "--json",
            ],
            "--json does not apply to `export`",
        ),
        (
            &["completions", "bash", "--json"],
            "unexpected argument '--json'",
        ),
        (
            &["--json", "completions", "bash"],
            "--json does not apply to `completions`",
        ),
        (&["--help", "--json"], "--json does not apply to --help"),
        (&["--json", "--help"], "--json does not apply to --help"),
        (
            &["run", &f, "--help", "--json"],
            "--json does not apply to --help",
        ),
        (
            &["--version", "--json"],
            "--json does not apply to --help or --version",
        ),
        (&["help", "run", "--json"], "--json"),
    ];
    for (args, expected) in cases {
        let err = usage_error(args);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    assert!(!dir.exists(), "export --json wrote the module");
}

/// Every flag of every subcommand is in the README's command-line section, on the line of its
/// subcommand (`| \`nanoservo design notch\` | … |`).
#[test]
fn readme_lists_every_flag_of_every_subcommand() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    let start = readme
        .find("\n## Command line")
        .expect("a `## Command line` section");
    let section = &readme[start + 1..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    for (path, cmd) in leaves() {
        let row_start = format!("| `nanoservo {}", path.join(" "));
        let row = section
            .lines()
            .find(|l| l.starts_with(&row_start))
            .unwrap_or_else(|| panic!("no README row {row_start}"));
        for f in flags(&cmd) {
            assert!(
                row.contains(&format!("`{f}")),
                "README row {row_start}: {f} missing"
            );
        }
    }
    for general in ["--help", "help SUB", "--version", "completions"] {
        assert!(section.contains(general), "README: {general}");
    }
}
