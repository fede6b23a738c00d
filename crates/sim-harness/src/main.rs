//! The `nanoservo` command line: see the crate README (`nanoservo --help`).
//!
//! Output goes to stdout (tables, or JSON with `--json`); any error is ONE line on stderr,
//! `nanoservo: error: …`, with exit code 2 for bad arguments and 1 for other failures.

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
    match sim_harness::commands::run_args(args) {
        Ok(out) => {
            // A closed pipe (`nanoservo … | head`) is not an error worth a message.
            let mut stdout = std::io::stdout().lock();
            let _ = stdout.write_all(out.as_bytes());
            let _ = stdout.flush();
            ExitCode::SUCCESS
        }
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "nanoservo: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
