//! Golden snapshot of `nanoservo reproduce all --json` (issue 14 §5): every figure the paper
//! reproductions report is compared with `tests/data/reproduce_all.json`, so a change to any
//! reproduced number is a visible diff, not only a band test. The test fails listing every
//! key that moved beyond its tolerance (and every key added or removed). After an intended
//! change, rewrite the snapshot with `NANOSERVO_BLESS=1 cargo test --release -p nanoservo-cli
//! --test golden_reproduce` and commit the diff.
//!
//! Tolerances ([`TOLERANCES`], the first pattern contained in the key's path wins): the
//! figures are deterministic on one platform (no threads share state, fixed seeds), so the
//! tolerances cover only cross-platform differences of libm (`sin`, `cos`, `exp`, `pow` may
//! differ by 1 ulp) and of FMA contraction, amplified by what computes the figure.

use std::path::Path;
use std::process::Command;

/// `(pattern in the key path, relative, absolute)`; the first match applies.
const TOLERANCES: &[(&str, f64, f64)] = &[
    // closed-loop poles (`…max_pole…`): eigenvalues of balanced matrices, backward stable to
    // ~n·ε‖A‖
    ("pole", 1e-9, 1e-12),
    // simulated traces' statistics (RMS, max, residual DFT bins, σ, reductions in %, J):
    // 1e5–1e6 ticks of recursive filters accumulate 1-ulp libm differences to ~N·ε ≈ 1e-10
    // relative; 1e-7 leaves three decades of margin
    ("rms", 1e-7, 1e-12),
    ("max", 1e-7, 1e-12),
    ("residual", 1e-7, 1e-12),
    ("sigma", 1e-7, 1e-12),
    ("harmonic", 1e-7, 1e-12),
    ("reduction", 1e-7, 1e-9),
    ("error", 1e-7, 1e-12),
    // crossings found by bisection and boundaries refined by bisection: the bracket's
    // midpoint moves by up to the stopping width when a sample at the edge flips
    ("_hz", 1e-6, 1e-9),
    ("mass", 1e-6, 1e-9),
    ("boundary", 1e-6, 1e-9),
    // everything else: closed forms, designs, eigenvalues of balanced matrices (backward
    // stable to ~n·ε‖A‖): 1e-9 relative
    ("", 1e-9, 1e-12),
];

fn tolerance(path: &str) -> (f64, f64) {
    let p = path.to_ascii_lowercase();
    TOLERANCES
        .iter()
        .find(|(pat, _, _)| p.contains(pat))
        .map_or((1e-9, 1e-12), |&(_, r, a)| (r, a))
}

fn leaves(v: &serde_json::Value, path: String, out: &mut Vec<(String, serde_json::Value)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                leaves(x, format!("{path}.{k}"), out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{path}[{i}]"), out);
            }
        }
        _ => out.push((path, v.clone())),
    }
}

#[test]
fn reproduce_all_json_matches_the_golden_snapshot() {
    let out = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(["reproduce", "all", "--json"])
        .output()
        .expect("the nanoservo binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let now: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/reproduce_all.json");
    if std::env::var("NANOSERVO_BLESS").is_ok_and(|v| v == "1") {
        let text = serde_json::to_string_pretty(&now).expect("serializes") + "\n";
        std::fs::write(&file, text).expect("snapshot written");
        return;
    }
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&file)
            .expect("tests/data/reproduce_all.json (NANOSERVO_BLESS=1 writes it)"),
    )
    .expect("the snapshot is JSON");
    let (mut a, mut b) = (Vec::new(), Vec::new());
    leaves(&golden, String::new(), &mut a);
    leaves(&now, String::new(), &mut b);
    let now_map: std::collections::BTreeMap<_, _> = b.into_iter().collect();
    let mut moved = Vec::new();
    let mut golden_keys = std::collections::BTreeSet::new();
    for (path, g) in &a {
        golden_keys.insert(path.clone());
        let Some(n) = now_map.get(path) else {
            moved.push(format!("{path}: removed (was {g})"));
            continue;
        };
        match (g.as_f64(), n.as_f64()) {
            (Some(x), Some(y)) => {
                let (rel, abs) = tolerance(path);
                if (x - y).abs() > abs + rel * x.abs().max(y.abs()) {
                    moved.push(format!(
                        "{path}: {x} -> {y} (tolerance {rel:e} rel + {abs:e})"
                    ));
                }
            }
            _ if g != n => moved.push(format!("{path}: {g} -> {n}")),
            _ => {}
        }
    }
    for path in now_map.keys().filter(|k| !golden_keys.contains(*k)) {
        moved.push(format!("{path}: added"));
    }
    assert!(
        moved.is_empty(),
        "{} keys moved (NANOSERVO_BLESS=1 to accept):\n{}",
        moved.len(),
        moved.join("\n")
    );
    // the comparison can fail: a figure moved by 1e-6 relative is reported
    let (p, x) = a
        .iter()
        .find_map(|(p, v)| v.as_f64().filter(|x| *x != 0.0).map(|x| (p, x)))
        .expect("a non-zero figure");
    let (rel, abs) = tolerance(p);
    assert!((x * 1e-3).abs() > abs + rel * x.abs(), "{p}");
}
