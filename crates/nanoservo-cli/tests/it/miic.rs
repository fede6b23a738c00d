//! Issue 6 acceptance tests: the MIIC paper reproduction (`nanoservo reproduce miic`).
//! The whole reproduction runs once (about 2 s in release) and is shared by the tests.

use papers::miic::{self, Results};
use sim_harness::progress::Progress;
use sim_harness::stages::coupled::{self as stage, Config};
use std::sync::OnceLock;

fn results() -> &'static Results {
    static R: OnceLock<Results> = OnceLock::new();
    R.get_or_init(|| miic::reproduce().unwrap())
}

fn rms(case: &miic::Case, c: Config, axis: usize) -> f64 {
    case.run(c).unwrap().last.rms_nm(axis)
}

/// Fig. 7: 40.3 Hz; the issue's bound is 5 % (ours is eq. (24)–(25) with exact ZOH, the
/// paper's a measured loop). Phase margin ≈ 60° (issue, independent computation).
#[test]
fn fig7_closed_loop_bandwidth_within_5_percent_of_paper() {
    let r = results();
    assert!((r.bandwidth_hz - miic::PAPER_BANDWIDTH_HZ).abs() < 0.05 * miic::PAPER_BANDWIDTH_HZ);
    assert!((r.phase_margin_deg - 60.0).abs() < 5.0);
}

/// Fig. 6: the 60-tap DFDC designed from the noisy two-run PRBS experiment matches the true
/// decoupler `z^{-M/2} D` within 4 dB over 1–500 Hz (issue 6), both axes.
#[test]
fn fig6_dfdc_fir_matches_true_decoupler_within_4_db() {
    let r = results();
    for e in r.dfdc.max_error_db {
        assert!(e < 4.0, "{e} dB");
    }
}

/// Table 1: where the cross-coupling matters (25, 50 Hz) C4 < C3; C3 is not better than
/// C2 by more than the noise at 50 Hz (the paper's "C3 exceeds C2 above 25 Hz"); the causal
/// FIR (z^{-M/2} D, 3 ms late) is worse than the period-preview one.
#[test]
fn table1_dfdc_removes_cross_coupling_at_25_and_50_hz() {
    let r = results();
    for case in r.table1.iter().filter(|c| c.key != "1hz") {
        let (c3, c4) = (rms(case, Config::C3, 0), rms(case, Config::C4, 0));
        assert!(c4 < c3, "{}: C4 {c4} vs C3 {c3}", case.key);
        assert!(rms(case, Config::C4Causal, 0) > c4, "{}", case.key);
    }
    let c50 = r.table1.iter().find(|c| c.key == "50hz").unwrap();
    assert!(rms(c50, Config::C3, 0) > rms(c50, Config::C2, 0));
}

/// **Calibration, not validation**: the coupling preset's κ was *fitted* to this row — it is
/// the geometric-mean fit of the simulated C1 RMS at 25 and 50 Hz to Table 1 (39.479,
/// 50.024 nm) — so agreement here checks that the fit is reproduced, not the model. The fit
/// property holds to 5 % (κ rounded to 2 digits: 0.6 %; noise of 2 nm adds < 0.1 % to a 45 nm
/// rms in quadrature).
#[test]
fn calibration_table1_c1_coupling_fit_geometric_mean() {
    let r = results();
    let ratio = |key: &str, paper: f64| {
        rms(
            r.table1.iter().find(|c| c.key == key).unwrap(),
            Config::C1,
            0,
        ) / paper
    };
    let gm = (ratio("25hz", miic::PAPER_TABLE1[0][1].0)
        * ratio("50hz", miic::PAPER_TABLE1[0][2].0))
    .sqrt();
    assert!((gm - 1.0).abs() < 0.05, "{gm}");
}

/// Issue 6 ordering at the fastest periods, both axes: C3 < C2, C4 ≤ C3, and C4 < C3 on the
/// raster x axis (where the coupling matters). For the star MIIC already learns the coupling
/// on every harmonic (both axes have energy on all of them), so C4 and C3 agree to noise
/// level; C4 ≤ C3 is checked with 2 % slack (common noise realization in both runs; the
/// residual FIR mismatch of < 1 dB acts on a coupling that is itself < 10 % of the error).
#[test]
fn fastest_periods_order_c4_le_c3_lt_c2() {
    let r = results();
    for (cases, name, strict_x) in [(&r.raster, "raster", true), (&r.star, "star", false)] {
        let case = cases.last().unwrap();
        for axis in 0..2 {
            let (c2, c3, c4) = (
                rms(case, Config::C2, axis),
                rms(case, Config::C3, axis),
                rms(case, Config::C4, axis),
            );
            assert!(c3 < c2, "{name} {axis}: C3 {c3} C2 {c2}");
            assert!(c4 <= 1.02 * c3, "{name} {axis}: C4 {c4} C3 {c3}");
            if strict_x && axis == 0 {
                assert!(c4 < 0.5 * c3, "{name} x: C4 {c4} C3 {c3}");
            }
        }
    }
}

/// MIIC converges (RMS change < 5 % between iterations, both axes) within 10 iterations with
/// 2 nm noise, in every learning run.
#[test]
fn miic_converges_within_10_iterations_with_noise() {
    let n = results().miic_iterations().expect("a run did not converge");
    assert!(n <= 10, "{n}");
}

/// MIIC acts on the closed loop: iteration 0 (u_ff = α r, α = 1) is exactly the
/// feedback-only run (same noise realization).
#[test]
fn miic_iteration_0_is_the_feedback_only_loop() {
    let r = results();
    for case in r.raster.iter().chain(&r.star) {
        let c2 = case.run(Config::C2).unwrap().history[0];
        let c3 = case.run(Config::C3).unwrap().history[0];
        assert_eq!(c2, c3, "{}", case.key);
    }
}

/// With an odd number of raster lines the y harmonics land on x harmonics that carry
/// reference energy, and MIIC's x axis learns the coupling away too (documented decision
/// for `lines = 4` in scenarios/miic.toml): C3 within 30 % of C4 on the x axis at 0.112 s.
/// The 5-line raster is the paper file with one override.
#[test]
fn raster_with_odd_line_count_lets_miic_learn_the_coupling() {
    let r = results();
    let (s, src) = papers::paper_files::load(
        "miic.toml",
        &[("reference.lines".into(), toml::Value::Integer(5))],
    )
    .unwrap();
    let sw = s
        .coupled
        .as_ref()
        .unwrap()
        .get_ref()
        .paper
        .as_ref()
        .unwrap();
    // Table 2's raster has no template of its own: it is the top-level [reference]
    assert!(sw.get_ref().raster.get_ref().reference.is_none());
    let reference = s.reference.as_ref().unwrap();
    assert_eq!(reference.get_ref().lines, Some(5));
    let setup = stage::Setup::from_scenario(&s, "miic.toml", &src).unwrap();
    assert_eq!(setup, r.setup);
    let traj = stage::trajectory(&setup, reference, Some(0.112), None, "miic.toml", &src).unwrap();
    let hidden = Progress::hidden();
    let run = |c| stage::run_config(&setup, &traj, c, Some(&r.dfdc.design), 7, &hidden).unwrap();
    let (c3, c4) = (run(Config::C3), run(Config::C4));
    let (a, b) = (c3.last.rms_nm(0), c4.last.rms_nm(0));
    assert!(a < 1.3 * b, "C3 {a} C4 {b}");
}

/// The JSON object has exactly the issue's keys and shapes.
#[test]
fn json_has_the_issue_keys() {
    let j = miic::to_json(results());
    assert!(j["bandwidth_hz"].is_f64() && j["dfdc_max_error_db"].is_f64());
    assert!(j["miic_iterations"].is_u64());
    for f in ["1hz", "25hz", "50hz"] {
        for c in ["c1", "c2", "c3", "c4"] {
            assert!(
                j["table1"][f][c]["rms_nm"].is_f64() && j["table1"][f][c]["max_nm"].is_f64(),
                "{f} {c}"
            );
        }
    }
    for (t, periods) in [
        ("raster", ["0.7", "0.28", "0.14", "0.112"]),
        ("star", ["1", "0.1", "0.04", "0.03"]),
    ] {
        for p in periods {
            for a in ["x", "y"] {
                for c in ["c1", "c2", "c3", "c4"] {
                    assert!(j[t][p][a][c]["rms_nm"].is_f64(), "{t} {p} {a} {c}");
                    assert!(j[t][p][a][c]["max_nm"].is_f64(), "{t} {p} {a} {c}");
                }
            }
        }
    }
}

/// `--out DIR` writes the figures and the convergence data.
#[test]
fn out_dir_gets_figures_and_convergence_csv() {
    let dir = std::env::temp_dir().join(format!("nanoservo-miic-{}", std::process::id()));
    let out = miic::run(&[], Some(&dir)).unwrap();
    assert!(out.text.contains("Table 1"));
    for f in [
        "fig05_plant.svg",
        "fig06_dfdc.svg",
        "fig07_closed_loop.svg",
        "fig09_table1_errors.svg",
        "fig10_raster_xy.svg",
        "fig15_star_y_error.svg",
        "convergence.svg",
    ] {
        let s = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(s.starts_with("<svg"), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    // 3 + 4 + 4 cases; Table 1 has 3 learning configs (C3, C4, C4 causal), others 2; 11 trials each
    assert_eq!(csv.lines().count(), 1 + 11 * (3 * 3 + 8 * 2));
    let _ = std::fs::remove_dir_all(&dir);
}

fn nanoservo(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn run_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["run", "scenarios/miic.toml", "--json"];
    args.extend_from_slice(extra);
    let (ok, out, err) = nanoservo(&args);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

/// `nanoservo run scenarios/miic.toml --json` designs the paper's stage (the same bandwidth
/// and DFDC as `reproduce miic`: one design path) and simulates its reference (the 0.112 s
/// raster): the paper's ordering C4 < C3 < C2 on x, MIIC converging. An override of the
/// coupling strength (`--set`) changes the result: 4× κ leaves C2's x error larger and the
/// design still stable.
#[test]
fn run_miic_file_json_and_override_changes_the_result() {
    let r = results();
    let j = run_json(&[]);
    assert_eq!(
        j["axes"]["x"]["bandwidth_hz"].as_f64(),
        Some(r.bandwidth_hz)
    );
    assert_eq!(
        j["dfdc"]["max_error_db"][0].as_f64(),
        Some(r.dfdc.max_error_db[0])
    );
    assert_eq!(j["closed_loop"]["stable"], true);
    let x = |j: &serde_json::Value, c: &str| {
        j["simulation"]["configs"][c]["x"]["rms_nm"]
            .as_f64()
            .unwrap()
    };
    assert!(
        x(&j, "c4") < x(&j, "c3") && x(&j, "c3") < x(&j, "c2"),
        "{j}"
    );
    assert!(
        j["simulation"]["configs"]["c4"]["converged_at"]
            .as_u64()
            .unwrap()
            <= 10
    );
    // same stage, same reference as Table 2 at 0.112 s (different noise realization): C4 x
    // within 20 % of the reproduction's
    let rep = r.raster.iter().find(|c| c.key == "0.112").unwrap();
    let c4 = rep.run(Config::C4).unwrap().last.rms_nm(0);
    assert!(
        (x(&j, "c4") / c4 - 1.0).abs() < 0.2,
        "{} vs {c4}",
        x(&j, "c4")
    );
    let strong = run_json(&["--set", "coupled.coupling=strong"]);
    assert_eq!(strong["coupling"], "strong");
    assert_eq!(strong["closed_loop"]["stable"], true);
    assert!(x(&strong, "c2") > x(&j, "c2"));
    assert_ne!(strong["dfdc"]["max_error_db"], j["dfdc"]["max_error_db"]);
    // a located error for a bad override
    let (ok, _, err) = nanoservo(&[
        "run",
        "scenarios/miic.toml",
        "--set",
        "coupled.dfdc.taps=61",
    ]);
    assert!(
        !ok && err.contains("scenarios/miic.toml:") && err.contains("taps = 61"),
        "{err}"
    );
}

/// `export --format json` of the paper file loads back into the export structs; the FIR taps
/// are exactly the designed ones (f64 round trip) and run in the run-time decoupler with the
/// exported preview delay like the design; the C header carries the same taps as f32.
#[test]
fn export_json_round_trips_fir_taps_and_controller() {
    use sim_harness::sections::coupled::ExportedCoupled;
    let r = results();
    let (ok, out, err) = nanoservo(&[
        "export",
        "scenarios/miic.toml",
        "--format",
        "json",
        "--set",
        "duration_s=0",
    ]);
    assert!(ok, "{err}");
    let e: ExportedCoupled = serde_json::from_str(&out).unwrap();
    assert_eq!(e.decoupler_x.taps, r.dfdc.design.taps_x);
    assert_eq!(e.decoupler_y.taps, r.dfdc.design.taps_y);
    assert_eq!(e.controller, r.setup.controller);
    assert!(e.feed_forward.is_empty()); // duration_s = 0: nothing learned
    let p = 1120; // the file's 0.112 s raster
    assert_eq!(e.decoupler_x.preview_delay_samples, Some(p - 30));
    let taps: [f64; 60] = e.decoupler_x.taps.clone().try_into().unwrap();
    let a = ilc::FirDecoupler::<f64, 60, 2000>::with_delay(taps, p - 30).unwrap();
    let b = ilc::FirDecoupler::<f64, 60, 2000>::period_preview(
        r.dfdc.design.taps_x.clone().try_into().unwrap(),
        p,
    )
    .unwrap();
    let (mut sa, mut sb) = (Box::default(), Box::default());
    for k in 0..3 * p {
        let v = (k as f64 * 0.01).sin();
        assert_eq!(a.process(&mut sa, v), b.process(&mut sb, v));
    }
    let (ok, c, err) = nanoservo(&[
        "export",
        "scenarios/miic.toml",
        "--format",
        "c",
        "--set",
        "duration_s=0",
    ]);
    assert!(ok, "{err}");
    assert!(c.contains("static const float dfdc_taps[2][60]"));
    assert!(c.contains(&format!("{:?}f", e.decoupler_x.taps[1] as f32)));
}
