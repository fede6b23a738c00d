//! Writes the library crates' paper constants from the paper files (`scenarios/*.toml`):
//! `cargo run -p papers --bin sourcegen`. Prints each file it rewrote; an unchanged file is
//! left untouched. The `sourcegen_*` tests (`crates/nanoservo-cli/tests/it/`) fail while a file
//! is out of date.

use std::process::ExitCode;

fn main() -> ExitCode {
    let files = match papers::sourcegen::generated_files() {
        Ok(files) => files,
        Err(e) => {
            eprintln!("sourcegen: error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let root = papers::sourcegen::workspace_root();
    for (rel, text) in files {
        let path = root.join(rel);
        if std::fs::read_to_string(&path).is_ok_and(|old| old == text) {
            continue;
        }
        if let Err(e) = std::fs::write(&path, &text) {
            eprintln!("sourcegen: error: cannot write {rel}: {e}");
            return ExitCode::FAILURE;
        }
        println!("sourcegen: wrote {rel}");
    }
    ExitCode::SUCCESS
}
