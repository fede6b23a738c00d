//! Scenario files: a stage in none of the papers (`scenarios/piezo_two_mode.toml`, written
//! from the README alone) runs and gives sensible margins and residuals; bad files give one
//! located message, a non-zero exit and nothing in `--out`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use sim_harness::run::{run_scenario, FloatType};
use sim_harness::scenario_file::{parse, parse_file};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn two_mode() -> (sim_harness::scenario_file::Scenario, String) {
    parse_file(&scenarios_dir().join("piezo_two_mode.toml")).unwrap()
}

/// Margins of the new stage meet the usual design rules with and without the AFC bank
/// (GM ≥ 6 dB, PM ≥ 30°, max |S| ≤ 6 dB) and both closed loops are stable; θ auto is the
/// injection path's angle, so each channel's phase mismatch is 0 (< 1e-9 rad, i.e. it converges).
#[test]
fn new_stage_two_mode_piezo_has_sensible_margins() {
    let (s, src) = two_mode();
    let mut s0 = s.clone();
    s0.duration_s = 0.0;
    let out = run_scenario(&s0, "piezo_two_mode.toml", &src, FloatType::F64).unwrap();
    let r = &out.report;
    for l in [&r.base_loop, r.afc_loop.as_ref().unwrap()] {
        assert!(l.stable && l.closed_loop_max_pole_magnitude < 1.0, "{l:?}");
        assert!(
            l.gain_margin_db >= 6.0 && l.phase_margin_deg >= 30.0,
            "{l:?}"
        );
        assert!(l.max_sensitivity_db <= 6.0, "{l:?}");
    }
    assert_eq!(r.afc_banks.len(), 1);
    assert_eq!(r.afc_banks[0].harmonics_hz.len(), 3);
    assert_eq!(r.afc_banks[0].theta_source, "auto (injection path)");
}

/// After 2.5 s of learning (channel time constants ≈ 2/(λ|G|) ≈ 20-100 ms) each learned
/// harmonic of the error is ≥ 40 dB below the same run without AFC and below 1 nm (the noise
/// floor of one DFT bin is σ·√(2/N) ≈ 2e-5 µm); no stroke or command limit is reached.
#[test]
fn new_stage_two_mode_piezo_afc_removes_its_three_harmonics() {
    let (s, src) = two_mode();
    let with = run_scenario(&s, "f", &src, FloatType::F64)
        .unwrap()
        .report
        .simulation
        .unwrap();
    let mut s_off = s.clone();
    s_off.actuator.as_mut().unwrap().get_mut()[0].afc = None;
    assert_eq!(with.harmonic_residuals.len(), 3);
    for [f, a] in &with.harmonic_residuals {
        assert!(*a < 1e-3, "residual at {f} Hz = {a} µm");
    }
    // the same harmonics without AFC, over the same window (the report of the run without a
    // bank lists no harmonics, so evaluate them on its trace)
    let out_off = run_scenario(&s_off, "f", &src, FloatType::F64).unwrap();
    let without = out_off.report.simulation.unwrap();
    let tr = out_off.trace.unwrap();
    let n = tr.len();
    let e = &tr.e[0][n - n / 6..];
    for [f, a] in &with.harmonic_residuals {
        let a_off = sim_harness::metrics::harmonic_amplitude(e, *f, 10_000.0);
        assert!(
            20.0 * (a_off / a).log10() >= 40.0,
            "{f} Hz: {a_off} without, {a} with AFC"
        );
    }
    for a in &with.actuators {
        assert_eq!(a.within_stroke, Some(true));
        assert_eq!(a.saturated_fraction, 0.0);
    }
    assert!(with.error_rms < without.error_rms);
}

fn bad(src: &str) -> String {
    match parse(src, "bad.toml", Path::new(".")) {
        Err(e) => e.to_string(),
        Ok(s) => run_scenario(&s, "bad.toml", src, FloatType::F64)
            .err()
            .unwrap()
            .to_string(),
    }
}

const GOOD_HEAD: &str = "sample_rate_hz = 1000.0\n[[actuator]]\nname = \"a\"\n[actuator.plant]\nkind = \"modal\"\nmodes = [{ f0_hz = 100.0, zeta = 0.05, alpha = 1000.0 }]\n";

/// Each kind of mistake gives one line `file:line:col: what was expected` pointing at the
/// offending line.
#[test]
fn bad_scenario_files_give_one_located_message() {
    // a typo in a key (line 7)
    let m = bad(&format!("{GOOD_HEAD}stroek = 3.0\n"));
    assert!(
        m.starts_with("bad.toml:7:") && m.contains("unknown field `stroek`"),
        "{m}"
    );
    // a string where a number is expected (line 1)
    let m = bad("sample_rate_hz = \"fast\"\n");
    assert!(
        m.starts_with("bad.toml:1:") && m.contains("invalid type"),
        "{m}"
    );
    // syntax error (line 2)
    let m = bad("name = \"x\"\nsample_rate_hz = = 3\n");
    assert!(m.starts_with("bad.toml:2:"), "{m}");
    // an incomplete notch: located at its table (line 7)
    let m = bad(&format!("{GOOD_HEAD}[[actuator.notch]]\nf0_hz = 50.0\n"));
    assert!(
        m.starts_with("bad.toml:7:") && m.contains("zeta_num"),
        "{m}"
    );
    // a notch above Nyquist: at its f0_hz (line 8)
    let m = bad(&format!(
        "{GOOD_HEAD}[[actuator.notch]]\nf0_hz = 600.0\nzeta_num = 0.1\nzeta_den = 0.5\n"
    ));
    assert!(m.starts_with("bad.toml:8:9:") && m.contains("notch"), "{m}");
    // theta count mismatch
    let m = bad(&format!(
        "{GOOD_HEAD}[actuator.afc]\nharmonics_hz = [10.0, 20.0]\nlambda = 0.1\ntheta_deg = [1.0]\n"
    ));
    assert!(
        m.starts_with("bad.toml:7:") && m.contains("theta_deg has 1 values for 2"),
        "{m}"
    );
    // a negative added mass, located at its value (line 7)
    let m = bad(&format!("{GOOD_HEAD}added_mass_ratio = -0.5\n"));
    assert!(m.starts_with("bad.toml:7:20:") && m.contains("-0.5"), "{m}");
    // added mass on a plant that has no modes to load
    let m = bad(&GOOD_HEAD.replace(
        "kind = \"modal\"\nmodes = [{ f0_hz = 100.0, zeta = 0.05, alpha = 1000.0 }]\n",
        "kind = \"tf\"\nnum = [1.0]\nden = [1.0, 1.0]\nadded_mass_ratio = 0.1\n",
    ));
    assert!(
        m.starts_with("bad.toml:4:") && m.contains("added_mass_ratio"),
        "{m}"
    );
    // missing sample rate
    let m = bad(&GOOD_HEAD.replace("sample_rate_hz = 1000.0\n", ""));
    assert!(m.contains("missing field `sample_rate_hz`"), "{m}");
    assert!(!m.contains('\n'));
}

/// Damping and limit errors point at the offending value's line and column, not at their
/// section's header, and name the value as the file does (`zeta_den`, `modes[0].zeta`); a
/// value that is neither a number nor an array of numbers is described by the shape expected,
/// not by serde's `untagged enum` wording.
#[test]
fn damping_and_limit_errors_point_at_the_offending_value() {
    let head = "sample_rate_hz = 1000.0\n[[actuator]]\nname = \"a\"\n";
    let plant = "[actuator.plant]\nkind = \"modal\"\nmodes = [{ f0_hz = 100.0, zeta = 0.05, alpha = 1000.0 }]\n";
    let cases = [
        (
            format!("{head}{}", plant.replace("zeta = 0.05", "zeta = -0.05")),
            "bad.toml:6:34: plant: damping ratio modes[0].zeta = -0.05 must be > 0",
        ),
        (
            format!("{head}{plant}[[actuator.notch]]\nf0_hz = 50.0\nzeta_num = 0.1\nzeta_den = -0.5\n"),
            "bad.toml:10:12: notch: damping ratio zeta_den = -0.5 must be > 0",
        ),
        (
            format!("{head}{plant}[[actuator.notch]]\nf0_hz = 50.0\nzeta_num = 0.0\nzeta_den = 0.5\n"),
            "bad.toml:9:12: notch: damping ratio zeta_num = 0 must be > 0",
        ),
        (
            format!("{head}command_limit = [1.0, -1.0]\n{plant}"),
            "bad.toml:4:17: command_limit of `a`: range [1, -1] is invalid: min must be <= max",
        ),
        (
            format!("{head}command_limit_from_stroke = true\n{plant}"),
            "bad.toml:4:29: actuator `a`: command_limit_from_stroke needs `stroke`",
        ),
        (
            format!("{head}command_limit = [-1.0, 1.0]\ncommand_limit_from_stroke = true\nstroke = 1.0\n{plant}"),
            "bad.toml:5:29: actuator `a`: give command_limit or command_limit_from_stroke, not both",
        ),
        (
            format!("{head}stroke = -3.0\n{plant}"),
            "bad.toml:4:10: actuator `a`: stroke = -3 must be a finite travel > 0 (peak to peak, output units)",
        ),
        (
            format!("{head}stroke = 0.0\ncommand_limit_from_stroke = true\n{plant}"),
            "bad.toml:4:10: actuator `a`: stroke = 0 must be a finite travel > 0 (peak to peak, output units)",
        ),
        (
            format!("{head}{plant}[actuator.afc]\nharmonics_hz = [10.0]\nlambda = \"x\"\n"),
            "bad.toml:9:10: expected a number (the same for every channel) or an array of numbers (one per harmonic)",
        ),
        (
            format!("{head}{plant}[actuator.afc]\nharmonics_hz = [10.0]\nlambda = 0.1\ntheta_deg = 3.0\n"),
            "bad.toml:10:13: expected \"auto\" or an array of degrees (one per harmonic)",
        ),
    ];
    for (src, expected) in cases {
        assert_eq!(bad(&src), expected, "{src}");
    }
}

/// `reproduce NAME --set` with a value the reproduction's own design refuses: the error is at
/// the line of that key in the paper's file (the override edits the file's text in place),
/// not at a line of a rewritten text, and the exit code is 2, as for `run FILE --set`.
#[test]
fn reproduce_with_a_bad_set_value_points_at_the_paper_files_line_of_that_key() {
    let line_of = |file: &str, key: &str| {
        let text = std::fs::read_to_string(scenarios_dir().join(file)).unwrap();
        1 + text
            .lines()
            .position(|l| l.trim_start().starts_with(key))
            .unwrap()
    };
    for (name, file, set, key, words) in [
        (
            "afc-diso",
            "afc_diso.toml",
            "sample_rate_hz=-5",
            "sample_rate_hz",
            "> 0 Hz",
        ),
        (
            "dcf",
            "dcf.toml",
            "dual_stage.pa.k2=-1",
            "k2 =",
            "pa.k2 = -1",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
            .args(["reproduce", name, "--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let at = format!("scenarios/{file}:{}:", line_of(file, key));
        // exit 2, as `nanoservo run FILE --set` with a bad value: the reproduction's error is
        // the scenario's own (ReproductionError::Scenario), so the CLI knows it is the user's
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&at) && err.contains(words),
            "{set}: {err:?} lacks {at:?}"
        );
    }
}

/// A `--set` (here through [`overrides::rewrite`], as `run`/`export`/`sweep` do) never moves
/// an error to a line of the rewritten text: an error at the overridden value (or below it)
/// names the override, any other is at its line in the user's own text.
#[test]
fn errors_with_overrides_name_the_override_or_the_users_line() {
    use sim_harness::scenario_file::overrides::{parse_value, rewrite};
    let src = format!(
        "# a comment the rewrite drops\n{GOOD_HEAD}[[actuator.notch]]\nf0_hz = 50.0\nzeta_num = 0.1\nzeta_den = -0.5\n"
    );
    let located = |sets: &[(&str, &str)]| {
        let sets: Vec<(String, toml::Value)> = sets
            .iter()
            .map(|(p, v)| (p.to_string(), parse_value(v)))
            .collect();
        let text = rewrite(&src, "user.toml", &sets, "--set").unwrap();
        let e = match parse(&text.text, "user.toml", Path::new(".")) {
            Err(e) => e,
            Ok(s) => run_scenario(&s, "user.toml", &text.text, FloatType::F64)
                .err()
                .unwrap(),
        };
        text.relocate(e).to_string()
    };
    // the file's own mistake, with an unrelated override: the user's line 11
    assert_eq!(
        located(&[("duration_s", "0")]),
        "user.toml:11:12: notch: damping ratio zeta_den = -0.5 must be > 0"
    );
    assert_eq!(
        located(&[("actuator[0].plant.modes[0].zeta", "-1")]),
        "user.toml: --set 'actuator[0].plant.modes[0].zeta=-1': plant: damping ratio modes[0].zeta = -1 must be > 0"
    );
    assert_eq!(
        located(&[
            ("actuator[0].notch[0].zeta_den", "0.5"),
            ("actuator[0].stroke", "\"far\"")
        ]),
        "user.toml: --set 'actuator[0].stroke=\"far\"': invalid type: string \"far\", expected f64"
    );
    // an error at a table holding an override is at that table's line in the user's file
    assert_eq!(
        located(&[
            ("actuator[0].notch[0].zeta_den", "0.5"),
            ("actuator[0].notch[0].b", "[1, 0, 0]")
        ]),
        "user.toml:8:1: notch: expected either f0_hz, zeta_num and zeta_den, or b and a"
    );
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nanoservo-sf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `nanoservo run BAD.toml --out DIR`: exit code 2, one line on stderr naming file and line,
/// DIR not created. `run GOOD.toml --out DIR --json`: exit 0, JSON on stdout, and DIR holds
/// the trace, the figures and the report.
#[test]
fn cli_run_bad_file_writes_nothing_and_good_file_writes_outputs() {
    let d = tmp("bad");
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("bad.toml");
    std::fs::write(
        &f,
        format!("{GOOD_HEAD}[[actuator.notch]]\nb = [1.0, 0.0]\n"),
    )
    .unwrap();
    let out_dir = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args([
            "run",
            f.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("bad.toml:8:"), "{err}");
    assert!(!out_dir.exists());

    let out_dir = tmp("good");
    let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args([
            "run",
            scenarios_dir()
                .join("piezo_two_mode.toml")
                .to_str()
                .unwrap(),
            "--json",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["base_loop"]["stable"].as_bool().unwrap());
    for name in [
        "trace.csv",
        "error.svg",
        "outputs.svg",
        "sensitivity.svg",
        "report.json",
    ] {
        assert!(out_dir.join(name).is_file(), "{name} missing");
    }
    let csv = std::fs::read_to_string(out_dir.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("t_s,r,e,y_piezo,u_piezo"));
    assert_eq!(csv.lines().count(), 1 + 30_000);
    let _ = std::fs::remove_dir_all(&out_dir);
    let _ = std::fs::remove_dir_all(&d);
}

/// One mode `α/(s² + 2ζω0 s + ω0²)` written as modal, tf, zpk and ss gives the same loop:
/// all four are exact ZOH discretizations of the same plant (modal mode by mode, the others via
/// the matrix exponential), so margins agree to 1e-6 dB/deg (floating-point conditioning of
/// the polynomial forms, far below any design meaning) and the simulations to 1e-6 relative.
#[test]
fn plant_forms_modal_tf_zpk_ss_describe_the_same_loop() {
    let (f0, zeta, alpha) = (100.0_f64, 0.05_f64, 1000.0_f64);
    let w = 2.0 * std::f64::consts::PI * f0;
    let (re, im) = (-zeta * w, w * (1.0 - zeta * zeta).sqrt());
    let plants = [
        format!("kind = \"modal\"\nmodes = [{{ f0_hz = {f0}, zeta = {zeta}, alpha = {alpha} }}]"),
        format!(
            "kind = \"tf\"\nnum = [{alpha}]\nden = [1.0, {}, {}]",
            2.0 * zeta * w,
            w * w
        ),
        format!(
            "kind = \"zpk\"\npoles = [[{re}, {im}], [{re}, {}]]\ngain = {alpha}",
            -im
        ),
        format!(
            "kind = \"ss\"\na = [[0.0, 1.0], [{}, {}]]\nb = [[0.0], [1.0]]\nc = [[{alpha}, 0.0]]",
            -w * w,
            -2.0 * zeta * w
        ),
    ];
    let csv_dir = std::env::temp_dir().join(format!("nanoservo-sf-csv-{}", std::process::id()));
    std::fs::create_dir_all(&csv_dir).unwrap();
    let samples: Vec<f64> = (0..500)
        .map(|k| if (k / 50) % 2 == 0 { 0.5 } else { -0.5 })
        .collect();
    let csv: String = std::iter::once("r".to_string())
        .chain(samples.iter().map(|x| x.to_string()))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(csv_dir.join("r.csv"), csv).unwrap();
    let mut reports = Vec::new();
    for p in &plants {
        let src = format!(
            "sample_rate_hz = 2000.0\nduration_s = 0.25\n[[actuator]]\nname = \"a\"\n[actuator.plant]\n{p}\n\
             [actuator.controller]\nnum = [2.0]\nden = [1.0, -1.0]\n[reference]\nkind = \"csv\"\npath = \"r.csv\"\n"
        );
        let s = parse(&src, "forms.toml", &csv_dir).unwrap();
        let out = run_scenario(&s, "forms.toml", &src, FloatType::F64).unwrap();
        let tr = out.trace.unwrap();
        assert!(tr.r[0] == samples, "CSV reference not reproduced");
        reports.push((out.report.base_loop, tr.y[0].clone()));
    }
    let (l0, y0) = &reports[0];
    assert!(l0.stable);
    for (l, y) in &reports[1..] {
        assert!(
            (l.gain_margin_db - l0.gain_margin_db).abs() < 1e-6,
            "{l:?} vs {l0:?}"
        );
        assert!(
            (l.phase_margin_deg - l0.phase_margin_deg).abs() < 1e-6,
            "{l:?} vs {l0:?}"
        );
        assert!(
            (l.closed_loop_max_pole_magnitude - l0.closed_loop_max_pole_magnitude).abs() < 1e-9
        );
        let scale = y0.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let d = y
            .iter()
            .zip(y0)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d <= 1e-6 * scale, "trajectories differ by {d}");
    }
    let _ = std::fs::remove_dir_all(&csv_dir);
}

/// `export` argument errors are one line with exit code 2.
#[test]
fn cli_export_bad_format_is_a_usage_error() {
    let f = scenarios_dir().join("piezo_two_mode.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(["export", f.to_str().unwrap(), "--format", "fortran"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1);
    assert!(err.contains("unknown format 'fortran'"), "{err}");
    let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args([
            "export",
            f.to_str().unwrap(),
            "--format",
            "c",
            "--convention",
            "cmsis",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8(o.stdout).unwrap().contains("-a1"));
}

/// Issue 14 §2: a direct feedthrough is rejected at its value, in every form (it was used by
/// the analysis and ignored by the simulation); `d = 0` is the plant without it.
#[test]
fn direct_feedthrough_is_rejected_in_every_form() {
    let head = "sample_rate_hz = 1000.0\n[[actuator]]\nname = \"a\"\n[actuator.plant]\n";
    let why = "is not supported: the sampled loop measures y(k) before it computes u(k), so u(k) \
               cannot reach that y(k); give a strictly proper plant (D = 0)";
    let cases = [
        (
            "kind = \"ss\"\na = [[-10.0]]\nb = [[1.0]]\nc = [[1.0]]\nd = [[0.5]]\n",
            format!("bad.toml:9:5: plant: direct feedthrough D = 0.5 (`d`) {why}"),
        ),
        (
            "kind = \"tf\"\nnum = [2.0, 1.0]\nden = [1.0, 10.0]\n",
            format!(
                "bad.toml:6:7: plant: direct feedthrough D = 2 (a numerator of the \
                 denominator's degree) {why}"
            ),
        ),
        (
            "kind = \"zpk\"\nzeros = [[-1.0, 0.0]]\npoles = [[-10.0, 0.0]]\ngain = 3.0\n",
            format!("bad.toml:6:9: plant: direct feedthrough D = 3 (as many zeros as poles) {why}"),
        ),
    ];
    for (plant, expected) in cases {
        assert_eq!(bad(&format!("{head}{plant}")), expected);
    }
    let ok =
        format!("{head}kind = \"ss\"\na = [[-10.0]]\nb = [[1.0]]\nc = [[100.0]]\nd = [[0.0]]\n");
    let s = parse(&ok, "ok.toml", Path::new(".")).unwrap();
    assert!(run_scenario(&s, "ok.toml", &ok, FloatType::F64).is_ok());
}

/// Issue 14 §2: no schema field is ignored silently. Over the `[[actuator]]` schema, each
/// field path set to a new value (on `piezo_two_mode.toml`, 0.3 s) either changes `run`'s JSON
/// report or is rejected with an error; keys of another plant form or reference kind are
/// errors. (The paper sections' own schemas are not in this table.)
#[test]
fn every_schema_field_changes_the_output_or_is_rejected() {
    use sim_harness::scenario_file::overrides::{parse_value, rewrite};
    let src = std::fs::read_to_string(scenarios_dir().join("piezo_two_mode.toml")).unwrap();
    let report = |extra: &[(&str, &str)]| -> Result<serde_json::Value, String> {
        let mut sets = vec![("duration_s", "0.3"), ("evaluate_last_s", "0.1")];
        sets.extend_from_slice(extra);
        let sets: Vec<(String, toml::Value)> = sets
            .iter()
            .map(|(p, v)| (p.to_string(), parse_value(v)))
            .collect();
        let text = rewrite(&src, "f.toml", &sets, "--set").map_err(|e| e.to_string())?;
        let s = parse(&text.text, "f.toml", Path::new(".")).map_err(|e| e.to_string())?;
        run_scenario(&s, "f.toml", &text.text, FloatType::F64)
            .map(|o| serde_json::to_value(&o.report).unwrap())
            .map_err(|e| e.to_string())
    };
    let base = report(&[]).unwrap();
    let a = "actuator[0]";
    let fields: Vec<(String, &str)> = [
        ("name", "\"other\""),
        ("sample_rate_hz", "20000.0"),
        ("duration_s", "0.35"),
        ("evaluate_last_s", "0.05"),
        ("afc_scheme", "\"none\""),
        ("analysis", "{ sensitivity_band_hz = [10.0, 200.0] }"),
        (
            "disturbance",
            "[{ frequency_hz = 50.0, amplitude = 0.1, phase_deg = 30.0 }]",
        ),
        ("noise.std", "0.01"),
        ("noise.seed", "8"),
        ("reference.kind", "\"sine\""),
        ("reference.amplitude", "4.0"),
        ("reference.frequency_hz", "25.0"),
        ("reference.offset", "1.0"),
        ("reference.blend", "0.2"),
        ("reference.hold_samples", "3"),
        ("reference.seed", "3"),
        ("reference.path", "\"r.csv\""),
        ("reference.column", "1"),
        ("reference.period_s", "1.0"),
        ("reference.amplitude_x", "1.0"),
        ("reference.lines", "3"),
        ("reference.points", "5"),
    ]
    .iter()
    .map(|(p, v)| (p.to_string(), *v))
    .chain(
        [
            ("name", "\"other\""),
            ("stroke", "1.0"),
            ("command_limit", "[-1.0, 1.0]"),
            ("command_limit_from_stroke", "true"),
            ("plant.kind", "\"tf\""),
            ("plant.modes[0].f0_hz", "900.0"),
            ("plant.modes[0].zeta", "0.05"),
            ("plant.modes[0].alpha", "3e6"),
            ("plant.added_mass_ratio", "0.2"),
            ("plant.num", "[1.0]"),
            ("plant.den", "[1.0, 1.0]"),
            ("plant.zeros", "[[-1.0, 0.0]]"),
            ("plant.poles", "[[-1.0, 0.0]]"),
            ("plant.gain", "1.0"),
            ("plant.a", "[[-1.0]]"),
            ("plant.b", "[[1.0]]"),
            ("plant.c", "[[1.0]]"),
            ("plant.d", "[[0.0]]"),
            ("controller.num", "[0.3]"),
            ("controller.den", "[1.0, -0.99]"),
            ("notch[0].f0_hz", "850.0"),
            ("notch[0].zeta_num", "0.05"),
            ("notch[0].zeta_den", "0.4"),
            ("notch[0].b", "[1.0, 0.0, 0.0]"),
            ("notch[0].a", "[1.0, 0.0, 0.0]"),
            ("afc.harmonics_hz", "[20.0, 60.0]"),
            ("afc.lambda", "0.25"),
            ("afc.theta_deg", "[10.0, 20.0, 30.0]"),
            // a period holding every harmonic gives the automatic period's oscillators; one
            // that does not hold 60 Hz (1.8 cycles) is rejected
            ("afc.period_samples", "300"),
        ]
        .iter()
        .map(|(p, v)| (format!("{a}.{p}"), *v)),
    )
    .collect();
    let mut ignored = Vec::new();
    for (path, value) in &fields {
        match report(&[(path, value)]) {
            Err(_) => {}
            Ok(r) if r != base => {}
            Ok(_) => ignored.push(format!("{path} = {value}")),
        }
    }
    assert!(ignored.is_empty(), "fields without effect: {ignored:?}");
    // the two rejections this audit added, at the offending key
    let e = report(&[("actuator[0].plant.num", "[1.0]")]).unwrap_err();
    assert!(
        e.contains("plant of kind \"modal\": `num` applies to kind = \"tf\""),
        "{e}"
    );
    let e = report(&[("reference.hold_samples", "3")]).unwrap_err();
    assert!(
        e.contains("reference of kind \"triangle\": `hold_samples` does not apply to it"),
        "{e}"
    );
}
