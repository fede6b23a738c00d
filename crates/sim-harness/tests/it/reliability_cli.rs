//! Item 7 of the reliability issue, the command-line half (the scenario-file half belongs to
//! the `nanoservo run` parser and its tests): a bad flag or `--out` gives one clear line on
//! stderr and a non-zero exit, and nothing is written to the output folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nanoservo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .output()
        .unwrap()
}

/// A fresh empty directory under the target dir (removed first if left by an earlier run).
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("reliability_cli_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn one_error_line(out: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("nanoservo: error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.stdout.is_empty());
    err
}

#[test]
fn unknown_reproduction_with_out_exits_2_and_creates_nothing() {
    let d = scratch("unknown").join("out");
    let err = one_error_line(
        &nanoservo(&["reproduce", "nope", "--out", d.to_str().unwrap()]),
        2,
    );
    assert!(
        err.contains("unknown reproduction 'nope'") && err.contains("afc-diso"),
        "{err}"
    );
    assert!(!d.exists(), "--out created for a rejected command");
}

#[test]
fn out_without_value_exits_2_with_one_line() {
    let err = one_error_line(&nanoservo(&["reproduce", "afc-diso", "--out"]), 2);
    assert!(err.contains("--out needs a value"), "{err}");
}

#[test]
fn unknown_flag_after_out_exits_2_and_creates_nothing() {
    let d = scratch("flag").join("out");
    let err = one_error_line(
        &nanoservo(&[
            "reproduce",
            "afc-diso",
            "--out",
            d.to_str().unwrap(),
            "--frob",
        ]),
        2,
    );
    assert!(err.contains("--frob"), "{err}");
    assert!(!d.exists());
}

#[test]
fn out_naming_a_file_exits_1_with_one_line_naming_it() {
    let d = scratch("file");
    let f = d.join("not-a-dir");
    std::fs::write(&f, "keep").unwrap();
    let err = one_error_line(
        &nanoservo(&["reproduce", "afc-diso", "--out", f.to_str().unwrap()]),
        1,
    );
    assert!(err.contains("not-a-dir"), "{err}");
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "keep");
}

/// A write that fails part-way (here `previous.csv` is a directory) must leave the folder as it
/// was: `reproduce --out` writes into a staging folder and moves the files in only when all of
/// them can go there (`sim_harness::staging`).
#[test]
fn failed_write_leaves_out_folder_unchanged() {
    let d = scratch("blocked");
    std::fs::create_dir(d.join("previous.csv")).unwrap();
    let err = one_error_line(
        &nanoservo(&["reproduce", "afc-diso", "--out", d.to_str().unwrap()]),
        1,
    );
    assert!(err.contains("previous.csv"), "{err}");
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(names, ["previous.csv"], "half-written: {names:?}");
}

/// Found by the `cli_args` fuzz target: an argument containing a newline was echoed raw, so
/// the error took two lines. `UsageError`'s `Display` escapes control characters.
#[test]
fn argument_with_newline_gives_one_escaped_line() {
    let err = one_error_line(&nanoservo(&["fro\nb"]), 2);
    assert!(err.contains("fro\\nb"), "{err}");
}
