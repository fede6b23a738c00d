//! `nanoservo sweep`: stability boundaries checked independently, parallel = serial, design
//! errors as rows, bad paths as one-line errors.

use diso_plant::stability::{PoleCount, MARGINAL_BAND};
use papers::afc_diso::closed_loop::{Scheme, MU_MAX};
use papers::afc_diso::setup::Setup;
use sim_harness::metrics::first_instability;
use sim_harness::run::{self, FloatType};
use sim_harness::scenario_file::{self as sf, overrides};
use sim_harness::sweep::{sweep, Spacing, SweepReport, SweepSpec};
use std::path::{Path, PathBuf};
use std::process::Command;

const TWO_MODE: &str = include_str!("../../../../scenarios/piezo_two_mode.toml");
const AFC_DISO: &str = include_str!("../../../../scenarios/afc_diso.toml");

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// `piezo_two_mode.toml` without its AFC bank: a plain SISO loop `P C N`, whose loop gain
/// scales exactly with the controller's only numerator coefficient.
fn two_mode_without_afc() -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in TWO_MODE.lines() {
        if line.starts_with('[') {
            skip = line.starts_with("[actuator.afc]");
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(!out.contains("harmonics_hz") && out.contains("[reference]"));
    out
}

fn spec(param: &str, from: f64, to: f64, steps: usize) -> SweepSpec {
    SweepSpec {
        param: param.to_string(),
        from,
        to,
        steps,
        spacing: Spacing::Linear,
        simulate: false,
    }
}

/// Stability of `src` with `path = value` by `run::design` + the closed loop `run` uses
/// (independent of the sweep's own code path).
fn stable_at(src: &str, path: &str, value: f64) -> bool {
    let src = overrides::apply(src, "f", &[(path.to_string(), toml::Value::Float(value))]).unwrap();
    let s = sf::parse(&src, "f", &scenarios_dir()).unwrap();
    let d = run::design(&s, "f", &src).unwrap();
    d.closed_loop(d.has_afc()).unwrap().max_pole_magnitude() < 1.0
}

/// Where the eigenvalues alone place the closed-loop poles of `src` with `path = value`
/// (`"stable"`, `"marginal"`, `"unstable"` with the 1e-6 band; independent of the sweep's own
/// code path, which also needs the argument principle to agree).
fn verdict_at(src: &str, path: &str, value: f64) -> &'static str {
    let src = overrides::apply(src, "f", &[(path.to_string(), toml::Value::Float(value))]).unwrap();
    let s = sf::parse(&src, "f", &scenarios_dir()).unwrap();
    let d = run::design(&s, "f", &src).unwrap();
    let eig = d.closed_loop(d.has_afc()).unwrap().eigenvalues();
    PoleCount::of(&eig).stability().name()
}

/// Sweeping the loop gain (the integral controller's `k` of `C = k/(1 − z^-1)`, nominal
/// 0.57) upwards, the loop must become unstable where the gain has grown by the nominal gain
/// margin: at `0.57 · 10^(GM/20)`. The margin comes from `diso_plant::analysis::margins` on
/// the frequency response, the boundary from the closed-loop eigenvalues: two independent
/// computations, which agree to 0.1 %.
#[test]
fn loop_gain_boundary_is_the_gain_margin() {
    let src = two_mode_without_afc();
    let s = sf::parse(&src, "two_mode", &scenarios_dir()).unwrap();
    let mut s0 = s.clone();
    s0.duration_s = 0.0;
    let nominal = run::run_scenario(&s0, "two_mode", &src, FloatType::F64)
        .unwrap()
        .report;
    assert!(nominal.afc_loop.is_none());
    let gm = nominal.base_loop.gain_margin_db;
    assert!(gm.is_finite() && gm > 3.0, "{gm}");
    let k0 = 0.57;
    let expected = k0 * 10f64.powf(gm / 20.0);
    let r = sweep(
        &src,
        "two_mode",
        &scenarios_dir(),
        &[],
        &spec("actuator[0].controller.num[0]", k0, 4.0 * expected, 13),
        true,
    )
    .unwrap();
    assert_eq!(r.loop_name, "base");
    assert_eq!(r.rows[0].stable, Some(true));
    assert_eq!(r.rows[12].stable, Some(false));
    assert_eq!(r.boundaries.len(), 1, "{r:?}");
    let b = &r.boundaries[0];
    assert_eq!(b.becomes, "unstable");
    assert!(b.from < expected && expected < b.to, "{b:?} vs {expected}");
    let step = r.values[1] - r.values[0];
    assert!(b.tolerance <= 1e-3 * step * (1.0 + 1e-9), "{b:?}");
    assert!(
        (b.at - expected).abs() / expected < 1e-3,
        "boundary {} vs k0·10^(GM/20) = {expected} (GM {gm} dB)",
        b.at
    );
    // and the eigenvalues themselves, just outside the final bracket
    let p = "actuator[0].controller.num[0]";
    assert!(stable_at(&src, p, b.at - b.tolerance));
    assert!(!stable_at(&src, p, b.at + b.tolerance));
}

/// The upper piezo's 225 Hz mode lowered (as an added mass would: `f0 ∝ 1/√m`) away from
/// its 225 Hz notch (Table 4a), on the AFC-DISO file (loop with the Table 6 banks), sweeping
/// downwards: the loop becomes unstable near 191 Hz, and the design confirms the boundary on
/// both sides of its bracket. The file as is is marginal (its 170 Hz channel leaves a pole at
/// |z| = 0.99999926, within 1e-6 of the circle; `tests/data/stability/reference.py` agrees).
#[test]
fn modal_frequency_boundary_on_afc_diso_is_confirmed_by_design() {
    let p = "actuator[1].plant.modes[1].f0_hz";
    let r = sweep(
        AFC_DISO,
        "afc_diso.toml",
        &scenarios_dir(),
        &[],
        &spec(p, 225.0, 150.0, 11),
        true,
    )
    .unwrap();
    assert_eq!(r.loop_name, "afc");
    assert_eq!(r.rows[0].stability, Some("marginal"));
    assert_eq!(r.rows[10].stability, Some("unstable"));
    assert!(!r.boundaries.is_empty(), "{r:?}");
    let first = r
        .boundaries
        .iter()
        .find(|b| b.becomes == "unstable")
        .unwrap();
    assert!((first.at - 191.3).abs() < 1.0, "{first:?}");
    for b in &r.boundaries {
        let step = (b.to - b.from).abs();
        assert!(b.tolerance <= 1e-3 * step * (1.0 + 1e-9), "{b:?}");
        assert!(
            (b.at - b.from).abs() < step && (b.at - b.to).abs() < step,
            "{b:?}"
        );
        // one tolerance beyond the bracket on each side, in the sweep's direction
        let dir = (b.to - b.from).signum();
        let from = r.rows.iter().find(|row| row.value == b.from).unwrap();
        assert_eq!(
            Some(verdict_at(AFC_DISO, p, b.at - dir * b.tolerance)),
            from.stability,
            "{b:?}"
        );
        assert_eq!(
            verdict_at(AFC_DISO, p, b.at + dir * b.tolerance),
            b.becomes,
            "{b:?}"
        );
    }
}

fn json(r: &SweepReport) -> String {
    serde_json::to_string(r).unwrap()
}

/// λ of the upper bank from −1e-3 to 1e-2: the values ≤ 0 are design errors (rows with the
/// message and no numbers), the rest are analysed; the parallel sweep gives exactly the
/// serial result, boundaries included.
#[test]
fn design_errors_are_rows_and_parallel_equals_serial() {
    let sp = spec("actuator[1].afc.lambda", -1e-3, 1e-2, 12);
    let run_it = |parallel| {
        sweep(
            AFC_DISO,
            "afc_diso.toml",
            &scenarios_dir(),
            &[],
            &sp,
            parallel,
        )
        .unwrap()
    };
    let par = run_it(true);
    let ser = run_it(false);
    assert_eq!(json(&par), json(&ser));
    assert_eq!(par, ser);
    assert_eq!(par.values.len(), 12);
    for row in &par.rows {
        if row.value <= 0.0 {
            let e = row.error.as_deref().unwrap_or("");
            assert!(e.contains("afc"), "{row:?}");
            assert!(row.stable.is_none() && row.max_sensitivity_db.is_none());
        } else {
            assert!(row.error.is_none(), "{row:?}");
            assert!(row.stable.is_some() && row.max_pole_magnitude.is_some());
        }
    }
    // the JSON contract
    let j: serde_json::Value = serde_json::from_str(&json(&par)).unwrap();
    for k in ["param", "values", "rows", "boundaries"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    for k in [
        "value",
        "stable",
        "gain_margin_db",
        "phase_margin_deg",
        "max_sensitivity_db",
        "max_pole_magnitude",
        "error_rms",
        "error",
    ] {
        assert!(j["rows"][0].get(k).is_some(), "{k}");
    }
}

/// `--simulate` fills `error_rms` from the same simulation `run` does.
#[test]
fn simulate_adds_the_error_rms_of_run() {
    let sets = [("duration_s".to_string(), toml::Value::Float(0.3))];
    let mut sp = spec("actuator[0].afc.lambda", 0.25, 0.5, 2);
    sp.simulate = true;
    let r = sweep(TWO_MODE, "two_mode", &scenarios_dir(), &sets, &sp, true).unwrap();
    let src = overrides::apply(TWO_MODE, "two_mode", &sets).unwrap();
    let s = sf::parse(&src, "two_mode", &scenarios_dir()).unwrap();
    let direct = run::run_scenario(&s, "two_mode", &src, FloatType::F64)
        .unwrap()
        .report;
    let rms = direct.simulation.unwrap().error_rms;
    assert_eq!(r.rows[1].error_rms, Some(rms));
    assert!(r.rows[0].error_rms.is_some_and(f64::is_finite));
    sp.simulate = false;
    let r = sweep(TWO_MODE, "two_mode", &scenarios_dir(), &sets, &sp, true).unwrap();
    assert!(r.rows.iter().all(|x| x.error_rms.is_none()));
}

fn nanoservo(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the nanoservo binary runs")
}

/// Bad paths, grids and files: exit code 2 and one line on stderr, nothing on stdout.
#[test]
fn bad_sweeps_are_one_line_errors() {
    let f = "../../scenarios/piezo_two_mode.toml";
    let cases: &[&[&str]] = &[
        &[
            "sweep",
            f,
            "--param",
            "actuator[0].plant.modes[7].f0_hz",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &[
            "sweep",
            f,
            "--param",
            "actuator[0].plantx.gain",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &[
            "sweep",
            f,
            "--param",
            "actuator[0].name",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &[
            "sweep",
            f,
            "--param",
            "actuator[0].afc.harmonics_hz",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &[
            "sweep",
            f,
            "--param",
            "sample_rate_hz",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "1",
        ],
        &[
            "sweep",
            f,
            "--param",
            "sample_rate_hz",
            "--from",
            "-1",
            "--to",
            "2",
            "--steps",
            "3",
            "--log",
        ],
        &[
            "sweep",
            f,
            "--param",
            "sample_rate_hz",
            "--from",
            "1",
            "--to",
            "2",
        ],
        &[
            "sweep",
            f,
            "--param",
            "sample_rate_hz",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
            "--set",
            "nokey",
        ],
        &[
            "sweep",
            "nonexistent.toml",
            "--param",
            "x",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &["run", f, "--simulate"],
        &["run", f, "--set", "actuator[3].name=x"],
    ];
    for args in cases {
        let out = nanoservo(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("nanoservo: error: "), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// The command line end to end: JSON on stdout, nothing on stderr (not a terminal: no bar,
/// no escape code), `--out` files.
#[test]
fn sweep_command_json_and_files() {
    let dir = std::env::temp_dir().join(format!("nanoservo-sweep-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = nanoservo(&[
        "sweep",
        "../../scenarios/piezo_two_mode.toml",
        "--param",
        "actuator[0].plant.modes[0].f0_hz",
        "--from",
        "700",
        "--to",
        "900",
        "--steps",
        "5",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{:?}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["param"], "actuator[0].plant.modes[0].f0_hz");
    assert_eq!(j["values"].as_array().map(Vec::len), Some(5));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.starts_with("value,stable,"));
    let svg = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("max |S|"));
    let _ = std::fs::remove_dir_all(&dir);
    // the table form
    let out = nanoservo(&[
        "sweep",
        "../../scenarios/piezo_two_mode.toml",
        "--param",
        "actuator[0].afc.lambda",
        "--from",
        "0.001",
        "--to",
        "10",
        "--steps",
        "5",
        "--log",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("sweep of `actuator[0].afc.lambda` over 5 values"),
        "{text}"
    );
    assert!(text.contains("stability boundaries"), "{text}");
}

/// The AFC-DISO paper's robustness test through the scenario file: sweeping the upper piezo's
/// added mass `actuator[1].plant.added_mass_ratio` (μ, created by `--set`-style override) with
/// each `afc_scheme` must find the first instability where `reproduce afc-diso` finds it
/// (its own code: `Setup::instability_mass_ratio`, grid 0.05 + bisection to 1e-4, on the
/// mass-loaded ModalSum it builds itself), moved by the marginal band: the sweep's
/// instability is `|z| > 1 + 1e-6`. Tolerance: the bisection's 1e-5 plus the sweep's
/// bisection tolerance (1e-3 of its 0.1 grid step).
#[test]
fn added_mass_boundary_equals_the_reproductions_instability_mass_ratio() {
    let report = papers::afc_diso::run(&[], None).unwrap();
    let schemes = report.json["closed_loop"]["schemes"]
        .as_array()
        .unwrap()
        .clone();
    let mu_of = |name: &str| {
        schemes
            .iter()
            .find(|s| s["name"] == name)
            .and_then(|s| s["instability_mass_ratio"].as_f64())
            .unwrap()
    };
    for (scheme, name, scheme_of) in [
        ("none", "none", Scheme::None),
        ("shared", "previous", Scheme::Previous),
        ("per_actuator", "proposed", Scheme::Proposed),
    ] {
        let sets = [
            ("afc_scheme".to_string(), toml::Value::String(scheme.into())),
            (
                "actuator[1].plant.added_mass_ratio".to_string(),
                toml::Value::Float(0.0),
            ),
        ];
        let r = sweep(
            AFC_DISO,
            "afc_diso.toml",
            &scenarios_dir(),
            &sets,
            &spec("actuator[1].plant.added_mass_ratio", 0.0, 1.5, 16),
            true,
        )
        .unwrap();
        // without added mass: stable, but the proposed scheme is marginal (the 170 Hz
        // channel's pole at |z| = 0.99999926)
        let nominal = if scheme == "per_actuator" {
            "marginal"
        } else {
            "stable"
        };
        assert_eq!(
            r.rows[0].stability,
            Some(nominal),
            "{scheme}: without added mass"
        );
        let first = r
            .boundaries
            .iter()
            .find(|b| b.becomes == "unstable")
            .unwrap_or_else(|| panic!("{scheme}: no instability up to μ = 1.5"));
        // the sweep's "unstable" starts at |z| = 1 + 1e-6 (the marginal band), the
        // reproduction's instability at |z| = 1: the same bisection on the reproduction's own
        // closed loop with the band gives where the sweep must be
        let setup = Setup::paper().unwrap();
        let ctl = setup.controller(scheme_of).unwrap();
        let beyond_band = first_instability(
            |mu| setup.closed_loop_max_pole(&ctl, mu).unwrap() > 1.0 + MARGINAL_BAND,
            0.0,
            MU_MAX,
            30,
            1e-5,
        )
        .unwrap();
        assert!(
            (first.at - beyond_band).abs() <= 1e-5 + first.tolerance,
            "{scheme}: sweep {} vs reproduction (with the band) {beyond_band}",
            first.at
        );
        // and that is the reproduction's figure moved by the band only (its slowest pole
        // crossing the circle: < 3e-3 in μ for the proposed scheme's 190 Hz channel)
        let want = mu_of(name);
        assert!(
            beyond_band >= want - 1e-4 && beyond_band - want < 3e-3,
            "{scheme}: with the band {beyond_band} vs reproduction {want}"
        );
    }
}
