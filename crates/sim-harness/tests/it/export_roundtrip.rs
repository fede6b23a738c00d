//! `nanoservo export`: the C header compiled with the machine's `gcc` runs the same biquad
//! cascade as the Rust run-time code (f32, agreement to 1e-6), the Rust module compiles, and
//! the JSON loads back into the same run-time structs (`afc-core`'s `serde` feature).
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use afc_core::{Biquad, Df2tState};
use sim_harness::export::{render, Convention, Exported, Format};
use sim_harness::run::design;
use sim_harness::scenario_file::parse_file;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/piezo_two_mode.toml")
}

fn exported() -> Exported {
    let p = scenario();
    let (s, src) = parse_file(&p).unwrap();
    Exported::from_design(&design(&s, "piezo_two_mode.toml", &src).unwrap())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nanoservo-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Input shared by C and Rust: integer arithmetic, exact in both (|x| ≤ 1).
fn input(k: u32) -> f32 {
    ((k * 7919) % 2001) as f32 / 1000.0 - 1.0
}

const N: u32 = 4000;

/// The C program: controller gain + sections, then the notch cascade, transposed DF2 with the
/// same association as `Biquad::process_unchecked`; `--convention` selects how the header's a1, a2 are read.
fn c_program(cmsis: bool) -> String {
    let sign = if cmsis { "-" } else { "" };
    format!(
        r#"#include <stdio.h>
#include "coeffs.h"
static float run(const float (*sos)[5], int n, float *s, float x) {{
    for (int i = 0; i < n; i++) {{
        float b0 = sos[i][0], b1 = sos[i][1], b2 = sos[i][2];
        float a1 = {sign}sos[i][3], a2 = {sign}sos[i][4];
        float y = s[2*i] + b0 * x;
        s[2*i] = (s[2*i+1] + b1 * x) - a1 * y;
        s[2*i+1] = b2 * x - a2 * y;
        x = y;
    }}
    return x;
}}
int main(void) {{
    float sc[2*PIEZO_CONTROLLER_SOS_LEN] = {{0}}, sn[2*PIEZO_NOTCH_SOS_LEN] = {{0}};
    for (unsigned k = 0; k < {N}u; k++) {{
        float x = (float)((k * 7919u) % 2001u) / 1000.0f - 1.0f;
        float v = run(piezo_controller_sos, PIEZO_CONTROLLER_SOS_LEN, sc, x);
        float y = run(piezo_notch_sos, PIEZO_NOTCH_SOS_LEN, sn, v);
        printf("%.9e\n", (double)y);
    }}
    return 0;
}}
"#
    )
}

/// Rust reference: the design's sections cast to f32 (`Biquad::cast`, the nearest f32 as in
/// the header, the controller's gain folded into its first section), run with the run-time
/// `Biquad::process`.
fn rust_reference(e: &Exported) -> Vec<f32> {
    let a = &e.actuators[0];
    let ctl: Vec<Biquad<f32>> = a
        .controller
        .sections()
        .iter()
        .map(|s| s.cast().unwrap())
        .collect();
    let notch: Vec<Biquad<f32>> = a.notches.iter().map(|s| s.cast().unwrap()).collect();
    let mut sc = vec![Df2tState::<f32>::default(); ctl.len()];
    let mut sn = vec![Df2tState::<f32>::default(); notch.len()];
    (0..N)
        .map(|k| {
            let mut x = input(k);
            for (b, s) in ctl.iter().zip(sc.iter_mut()) {
                x = b.process(s, x);
            }
            let mut y = x;
            for (b, s) in notch.iter().zip(sn.iter_mut()) {
                y = b.process(s, y);
            }
            y
        })
        .collect()
}

/// gcc compiles the exported header into a program whose output equals the Rust run-time's to
/// 1e-6 relative (with the same f32 coefficients and the same operation order the two are
/// expected bit-identical; 1e-6 leaves room for a different libc printf rounding at the 9th
/// digit), for both sign conventions. Skips with a note when gcc is absent (fails under `CI`).
#[test]
fn exported_c_header_runs_the_same_cascade_as_rust() {
    if Command::new("gcc").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs gcc for the C round-trip"
        );
        eprintln!("note: gcc not found; C round-trip skipped");
        return;
    }
    let e = exported();
    let reference = rust_reference(&e);
    for (conv, cmsis) in [(Convention::Papers, false), (Convention::Cmsis, true)] {
        let d = tmp(if cmsis { "cmsis" } else { "papers" });
        std::fs::write(
            d.join("coeffs.h"),
            render(&e, "piezo-two-mode", Format::C, conv).unwrap(),
        )
        .unwrap();
        std::fs::write(d.join("main.c"), c_program(cmsis)).unwrap();
        let st = Command::new("gcc")
            .current_dir(&d)
            .args([
                "-std=c99",
                "-O2",
                "-ffp-contract=off",
                "-Wall",
                "-Wextra",
                "-o",
                "prog",
                "main.c",
            ])
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "gcc: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        let out = Command::new(d.join("prog")).output().unwrap();
        let text = String::from_utf8(out.stdout).unwrap();
        let c: Vec<f32> = text.lines().map(|l| l.parse::<f32>().unwrap()).collect();
        assert_eq!(c.len(), reference.len());
        let mut worst = 0.0_f32;
        for (k, (a, b)) in c.iter().zip(&reference).enumerate() {
            let rel = (a - b).abs() / b.abs().max(1.0);
            worst = worst.max(rel);
            assert!(rel <= 1e-6, "{conv:?} k = {k}: C {a} vs Rust {b}");
        }
        eprintln!("{conv:?}: max relative C-vs-Rust difference {worst:e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The JSON export deserializes into the same run-time structs (`Iir`, `Biquad`, `AfcChannel`,
/// `Saturation`, equal field by field, `serde_json` writes shortest round-trip floats), and
/// the restored controller filters a signal bit-identically to the designed one.
#[test]
fn exported_json_loads_back_into_the_same_runtime_structs() {
    let e = exported();
    let json = render(&e, "piezo-two-mode", Format::Json, Convention::Papers).unwrap();
    let back: Exported = serde_json::from_str(&json).unwrap();
    assert_eq!(back, e);
    let (a, b) = (&e.actuators[0], &back.actuators[0]);
    let (mut sa, mut sb) = (afc_core::IirState::default(), afc_core::IirState::default());
    for k in 0..1000 {
        let x = f64::from(input(k));
        assert_eq!(
            a.controller.process(&mut sa, x).to_bits(),
            b.controller.process(&mut sb, x).to_bits()
        );
    }
    assert!(render(&e, "x", Format::Json, Convention::Cmsis).is_err());
    // the sign convention is at the top of every format
    for f in [Format::C, Format::Rust] {
        let t = render(&e, "x", f, Convention::Cmsis).unwrap();
        assert!(t.lines().take(3).any(|l| l.contains("-a1")), "{t}");
    }
}

/// `rustc -D warnings` on `dir/coeffs.rs` as a library (metadata only).
fn rustc_metadata(rustc: &str, dir: &Path) -> std::process::Output {
    Command::new(rustc)
        .current_dir(dir)
        .args([
            "--crate-type",
            "lib",
            "--edition",
            "2021",
            "-D",
            "warnings",
            "--emit",
            "metadata",
            "coeffs.rs",
        ])
        .output()
        .unwrap()
}

/// The Rust export is a module that compiles (`rustc --crate-type lib`), skipped without rustc.
#[test]
fn exported_rust_module_compiles() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    if Command::new(&rustc).arg("--version").output().is_err() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs rustc for this test"
        );
        eprintln!("note: rustc not found; skipped");
        return;
    }
    let d = tmp("rust");
    let e = exported();
    std::fs::write(
        d.join("coeffs.rs"),
        render(&e, "piezo-two-mode", Format::Rust, Convention::Papers).unwrap(),
    )
    .unwrap();
    let st = rustc_metadata(&rustc, &d);
    assert!(
        st.status.success(),
        "rustc: {}",
        String::from_utf8_lossy(&st.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Every scenario file in `scenarios/` (the `[[actuator]]` files and the three paper sections)
/// exports a C header that `gcc -std=c99 -pedantic -Werror` accepts and a Rust module that
/// `rustc -D warnings` accepts, in both sign conventions (an empty table, e.g. the shared bank
/// of a per-actuator scheme, is a length and no array in both). Skips what is not installed.
#[test]
fn every_scenario_file_exports_c_and_rust_that_compile() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let have = |cmd: &str| Command::new(cmd).arg("--version").output().is_ok();
    let (have_gcc, have_rustc) = (have("gcc"), have(&rustc));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    let d = tmp("every");
    for f in &files {
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        for conv in [Convention::Papers, Convention::Cmsis] {
            let c = sim_harness::sections::export_file(f, Format::C, conv).unwrap();
            let r = sim_harness::sections::export_file(f, Format::Rust, conv).unwrap();
            assert!(
                c.contains("Sign convention") && r.contains("Sign convention"),
                "{stem}"
            );
            if have_gcc {
                std::fs::write(d.join("coeffs.h"), &c).unwrap();
                std::fs::write(
                    d.join("main.c"),
                    "#include \"coeffs.h\"\nint main(void) { return (int)(NANOSERVO_SAMPLE_RATE_HZ < 0.0f); }\n",
                )
                .unwrap();
                let st = Command::new("gcc")
                    .current_dir(&d)
                    .args([
                        "-std=c99",
                        "-pedantic",
                        "-Wall",
                        "-Werror",
                        "-Wno-unused-const-variable",
                        "-fsyntax-only",
                        "main.c",
                    ])
                    .output()
                    .unwrap();
                assert!(
                    st.status.success(),
                    "{stem} {conv:?} gcc: {}",
                    String::from_utf8_lossy(&st.stderr)
                );
            }
            if have_rustc {
                std::fs::write(d.join("coeffs.rs"), &r).unwrap();
                let st = rustc_metadata(&rustc, &d);
                assert!(
                    st.status.success(),
                    "{stem} {conv:?} rustc: {}",
                    String::from_utf8_lossy(&st.stderr)
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}
