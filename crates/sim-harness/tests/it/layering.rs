//! The module layering inside `sim-harness` (issue 15 §1: imports point down only). Between
//! crates cargo keeps every edge pointing down (`scenario-file`, `report` ← `sim-harness` ←
//! `papers` ← `nanoservo-cli`); inside this crate this test does: it reads the sources and
//! fails if a module names a module above it — in a `use`, a path or a doc link alike
//! (`crate::X` anywhere in the file).
//!
//! The layers, bottom up: the paper-independent stages (`stages`), `run`/`export` of a
//! section (`sections`). The simulations of `run` and `sweep`
//! return data; their text and files are the command line's (`nanoservo-cli`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// `(files under src/ whose path starts with this, modules they must not name)`.
const RULES: &[(&str, &[&str])] = &[
    ("stages", &["sections", "sweep"]),
    ("sections", &["sweep"]),
    ("run", &["sections", "sweep", "stages"]),
    ("sweep", &["sections"]),
];

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules a source names as `crate::X` or inside `crate::{X, Y::…}`.
fn crate_modules(src: &str) -> BTreeSet<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut found = BTreeSet::new();
    for (at, _) in src.match_indices("crate::") {
        let rest = &src[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // top-level names of the group: after `{` and after each `,` at depth 0
            let mut depth = 0;
            let mut start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && !c.is_whitespace() => {
                        found.insert(ident(&group[i..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            found.insert(ident(rest));
        }
    }
    found.remove("");
    found
}

/// The scanner sees plain paths, grouped imports (nested groups included) and doc links.
#[test]
fn crate_modules_finds_paths_groups_and_doc_links() {
    let src = "use crate::sim::Trace;\nuse crate::{report::{num, Table}, scenarios};\n\
               //! see [`crate::commands::X`]\nlet _ = crate::svg::Figure::new();";
    let names: Vec<String> = crate_modules(src).into_iter().collect();
    assert_eq!(names, ["commands", "report", "scenarios", "sim", "svg"]);
}

/// No module names a module above it (the table [`RULES`]).
#[test]
fn modules_import_only_downwards() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut violations = Vec::new();
    for (layer, forbidden) in RULES {
        let in_layer: Vec<&PathBuf> = files
            .iter()
            .filter(|f| {
                let rel = f.strip_prefix(&src).unwrap();
                rel.iter().next().is_some_and(|first| {
                    let first = first.to_string_lossy();
                    first == *layer || first == format!("{layer}.rs")
                })
            })
            .collect();
        assert!(!in_layer.is_empty(), "no source file of layer `{layer}`");
        for f in in_layer {
            let named = crate_modules(&std::fs::read_to_string(f).unwrap());
            for m in forbidden.iter().filter(|m| named.contains(**m)) {
                violations.push(format!(
                    "{} names crate::{m}",
                    f.strip_prefix(&src).unwrap().display()
                ));
            }
        }
    }
    assert!(violations.is_empty(), "{violations:#?}");
}
