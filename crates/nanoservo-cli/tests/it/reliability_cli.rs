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

/// `run FILE --out X` of an `[[actuator]]` scenario where X is a file: exit 1 (an output
/// error, as every other `--out`), one line naming X, X untouched.
#[test]
fn run_out_naming_a_file_exits_1_with_one_line_naming_it() {
    let f = scratch("run-file").join("not-a-dir");
    std::fs::write(&f, "keep").unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/piezo_two_mode.toml");
    let err = one_error_line(
        &nanoservo(&[
            "run",
            scenario.to_str().unwrap(),
            "--out",
            f.to_str().unwrap(),
        ]),
        1,
    );
    assert!(
        err.contains("not-a-dir") && err.contains("not a folder"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "keep");
}

/// A write that fails part-way (here `afc-diso/previous.csv` is a directory) must leave the
/// folder as it was: `reproduce --out` writes into a staging folder and moves the files in
/// only when all of them can go there (`report::staging`).
#[test]
fn failed_write_leaves_out_folder_unchanged() {
    let d = scratch("blocked");
    std::fs::create_dir_all(d.join("afc-diso").join("previous.csv")).unwrap();
    let err = one_error_line(
        &nanoservo(&["reproduce", "afc-diso", "--out", d.to_str().unwrap()]),
        1,
    );
    assert!(err.contains("previous.csv"), "{err}");
    let names = |dir: &Path| -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect()
    };
    assert_eq!(names(&d), ["afc-diso"], "half-written: {:?}", names(&d));
    let paper = d.join("afc-diso");
    assert_eq!(
        names(&paper),
        ["previous.csv"],
        "half-written: {:?}",
        names(&paper)
    );
}

/// `reproduce NAME --out DIR` writes `DIR/NAME/` and nothing beside it (no `index.html`: that
/// is `reproduce all`'s); run again into the same DIR it refills the folder, keeping a file of
/// the user's.
#[test]
fn reproduce_name_writes_its_own_folder_and_refills_it() {
    let d = scratch("one");
    let dir = d.to_str().unwrap();
    let ok = |o: Output| assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    ok(nanoservo(&["reproduce", "dcf", "--out", dir]));
    std::fs::write(d.join("dcf").join("mine.txt"), "kept").unwrap();
    ok(nanoservo(&["reproduce", "dcf", "--out", dir]));
    let names = |dir: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&d), ["dcf"]);
    let files = names(&d.join("dcf"));
    assert!(
        files.iter().any(|f| f == "fig04_tyd_gamma.svg"),
        "{files:?}"
    );
    assert!(files.iter().any(|f| f == "step_15um_dsa.csv"), "{files:?}");
    assert_eq!(
        std::fs::read_to_string(d.join("dcf").join("mine.txt")).unwrap(),
        "kept"
    );
}

/// Found by the `cli_args` fuzz target: an argument containing a newline was echoed raw, so
/// the error took two lines. `UsageError`'s `Display` escapes control characters.
#[test]
fn argument_with_newline_gives_one_escaped_line() {
    let err = one_error_line(&nanoservo(&["fro\nb"]), 2);
    assert!(err.contains("fro\\nb"), "{err}");
}
