//! The `nanoservo` command line: see the crate README (`nanoservo --help`).
//!
//! Output goes to stdout (tables, or JSON with `--json`); any error is ONE line on stderr,
//! `nanoservo: error: …`, with exit code 2 for bad arguments and 1 for other failures;
//! warnings are lines `nanoservo: warning: …` on stderr, and `run` exits with 3 when the
//! design's stability verdict is unstable (see `nanoservo --help`).

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = Vec::new();
    for a in std::env::args_os().skip(1) {
        match a.into_string() {
            Ok(s) => args.push(s),
            Err(bad) => {
                let _ = writeln!(
                    std::io::stderr(),
                    "nanoservo: error: argument {bad:?} is not valid UTF-8"
                );
                return ExitCode::from(2);
            }
        }
    }
    match nanoservo_cli::commands::run_args_outcome(args) {
        Ok(out) => {
            let mut stderr = std::io::stderr().lock();
            for w in &out.warnings {
                let _ = writeln!(stderr, "nanoservo: warning: {}", w.replace('\n', " "));
            }
            drop(stderr);
            // A closed pipe (`nanoservo … | head`) is not an error worth a message.
            let mut stdout = std::io::stdout().lock();
            let _ = stdout.write_all(out.stdout.as_bytes());
            let _ = stdout.flush();
            ExitCode::from(out.exit_code)
        }
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "nanoservo: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
