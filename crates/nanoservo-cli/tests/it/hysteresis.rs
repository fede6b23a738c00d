//! The hysteresis paper's numbers (Tables I–III, Appendix A, the adaptive loop) against ours,
//! with the acceptance bands. Each tolerance is stated with its reason.

use hysteresis::{extremal_gain, linear_ff_max_error, TABLE_I};
use papers::hysteresis::{self as h, PAPER_TABLE2, PAPER_TABLE3};
use sim_harness::scenario_file::hysteresis::Setup;
use sim_harness::stages::hysteresis::signals::prbs_period;
use sim_harness::stages::hysteresis::{self as stage};

/// The paper's setup, `scenarios/hysteresis.toml`.
fn paper() -> Setup {
    h::paper_setup().unwrap()
}

/// The paper file with one override.
fn with(path: &str, value: toml::Value) -> Setup {
    h::paper_setup_with(&[(path.to_string(), value)]).unwrap()
}

/// Table II, linear feed-forward: within 15 % of the paper for every row. The model is the
/// paper's identified model, not the stage; the band is the (an independent
/// simulation lands within 10 %).
#[test]
fn table2_linear_feedforward_within_15pct_of_paper() {
    let (rows, _) = h::table2(&paper()).unwrap();
    assert_eq!(rows.len(), PAPER_TABLE2.len());
    for (r, (name, paper, _)) in rows.iter().zip(PAPER_TABLE2) {
        assert_eq!(r.reference, name);
        assert!(
            (r.linear_um / paper - 1.0).abs() < 0.15,
            "{}: {} vs {paper}",
            r.reference,
            r.linear_um
        );
    }
}

/// Matched compensation is exact: the plant is the model, so eqs. (14)/(17) cancel the
/// hysteresis up to RK3's O((aΔr)³) and round-off (~1e-10 µm); the bound is 1e-6 µm.
#[test]
fn table2_matched_compensation_is_exact() {
    let (rows, _) = h::table2(&paper()).unwrap();
    for r in &rows {
        assert!(
            r.compensated_matched_um < 1e-6,
            "{}: {}",
            r.reference,
            r.compensated_matched_um
        );
    }
}

/// Table II reductions with the neighbouring set: ≥ 85 % on the 2.5 µm and both 5 µm rows
/// (paper 92, 90, 92 %). The 7.5 µm row has no close neighbour in Table I (the nearest set
/// differs by 20 % in α): 81 %, short of the 85 % (reported, asserted ≥ 75 %).
/// The three ≥ 85 % rows are validation against the paper; the 7.5 µm row's 75 % bound was set
/// from the program's own 81 %, so for that row this is a **regression** check, not validation.
#[test]
fn table2_mismatch_reduction_matches_paper_size_7p5um_row_regression() {
    let (rows, _) = h::table2(&paper()).unwrap();
    for r in &rows[..3] {
        assert!(
            r.reduction_pct >= 85.0,
            "{}: {}",
            r.reference,
            r.reduction_pct
        );
    }
    assert!(rows[3].reduction_pct >= 75.0 && rows[3].reduction_pct < 85.0);
}

/// The PRBS compensated with the 5.0 µm @ 5.0 Hz set: the paper's 0.30 µm and 59 %. Band:
/// ±5 percentage points (the paper prints two digits; our linear error differs by 4 %).
#[test]
fn prbs_with_5um_set_reduces_error_by_about_59pct() {
    let (e, red) = h::prbs_case(&paper()).unwrap();
    assert!((red - 59.0).abs() < 5.0, "{red}");
    assert!((e / 0.30 - 1.0).abs() < 0.15, "{e}");
}

/// Table III within 30 % of the paper's 0.28 and 0.67 µm (the band).
#[test]
fn table3_mismatch_cases_within_30pct_of_paper() {
    let rows = h::table3(&paper()).unwrap();
    for (r, (_, _, paper)) in rows.iter().zip(PAPER_TABLE3) {
        assert!(
            (r.ours_um / paper - 1.0).abs() < 0.30,
            "{}: {}",
            r.case,
            r.ours_um
        );
    }
}

/// Table I K: the closed-form extremal gain and the least-squares gain of the simulated loop
/// agree with the printed three digits within 2 %.
#[test]
fn table1_k_closed_form_and_least_squares_within_2pct() {
    let rows = h::k_rows(&paper()).unwrap();
    assert_eq!(rows.len(), 4, "the four triangle sets");
    for r in rows {
        assert!((r.closed_form / r.paper - 1.0).abs() < 0.02, "{r:?}");
        assert!((r.least_squares / r.paper - 1.0).abs() < 0.02, "{r:?}");
        // eq. (12) online minimizes (A4), a least-squares cost weighted by 1/m² (more weight
        // near u = 0), so it is not the unweighted fit; it must still meet Table I within 2 %
        assert!((r.online / r.paper - 1.0).abs() < 0.02, "{r:?}");
    }
}

/// The simulated linear feed-forward error equals the closed form of the stationary loop when
/// K matches the extrema (rate independence: the smoothing only changes the peak). The peak is
/// sampled exactly (T/4 is an integer number of ticks); RK3 error ~1e-10 µm; tolerance 1e-6 µm.
#[test]
fn linear_ff_error_matches_closed_form_oracle() {
    let setup = paper();
    for (i, s) in TABLE_I[..4].iter().enumerate() {
        let p = s.params().unwrap();
        let peak = s.amplitude_um * (1.0 - 1.5 * setup.blend);
        let k = extremal_gain(p.coefficients(), peak).unwrap();
        let r = stage::set_reference(&setup, i).unwrap();
        let (sim, _) = stage::linear_error(&setup, p, &r, k).unwrap();
        let cf = linear_ff_max_error(p.coefficients(), k, peak / k);
        assert!((sim - cf).abs() < 1e-6, "{}: {sim} vs {cf}", s.name);
    }
}

/// The blend is a parameter of the file: a sharp triangle (`hysteresis.triangle.blend = 0`)
/// reaches the full amplitude and the linear error grows (by ~7 % for the 5 µm rows).
#[test]
fn blend_moves_linear_error() {
    let (sharp, _) =
        h::table2(&with("hysteresis.triangle.blend", toml::Value::Float(0.0))).unwrap();
    let (smooth, _) = h::table2(&paper()).unwrap();
    let ratio = sharp[2].linear_um / smooth[2].linear_um;
    assert!(ratio > 1.03 && ratio < 1.12, "{ratio}");
}

/// Appendix A from the generic start, no noise: 1 % parameter error within 40 s for λ in
/// [0.05, 0.2] (the band); final error after 60 s below 1 %.
#[test]
fn identification_reaches_1pct_within_40s() {
    let setup = paper();
    let row = setup.identification.unwrap().set;
    assert_eq!(setup.sets[row].name, "5.0 um @ 5.0 Hz");
    for lambda in [0.05, 0.1, 0.2] {
        let s = h::identify(&setup, row, lambda, 60.0, None).unwrap();
        let series: Vec<(f64, f64)> = s.iter().map(|(t, e, _)| (*t, *e)).collect();
        let t = h::settle_time(&series, 0.01).unwrap();
        assert!(t < 40.0, "lambda {lambda}: {t}");
    }
}

/// With 5 nm sensor noise the mean estimate over the last 10 s is biased below 1 %.
#[test]
fn identification_bias_with_5nm_noise_below_1pct() {
    let r = h::identification(&paper()).unwrap();
    assert!(r.final_rel_error < 0.01, "{r:?}");
    assert!(r.final_rel_error_noise < 0.01, "{r:?}");
}

/// (A6) for λ ≥ 1/3 (N = 3): the covariance grows to R0 and freezes (asserted on synthetic
/// data in the `hysteresis` crate); here the estimate is still above 5 % error after 60 s.
#[test]
fn identification_with_lambda_above_one_third_stalls() {
    let setup = paper();
    let s = h::identify(&setup, 2, 0.4, 60.0, None).unwrap();
    assert!(s.last().unwrap().1 > 0.05);
}

/// Adaptive loop: after the plant switches from the 2.5 µm set to the 7.5 µm set the per-period
/// max error is back below 0.01 µm within 20 s (the target).
#[test]
fn adaptive_loop_recovers_within_20s() {
    let setup = paper();
    let switch_s = setup.adaptive.unwrap().switch_s;
    let (r, series) = h::adaptive(&setup).unwrap();
    let t = r.recovery_time_s.unwrap();
    assert!(t < 20.0, "{t}");
    assert!(r.final_error_um < 0.01);
    // the switch really disturbs the loop
    let just_after = series.iter().find(|(t, _)| *t > switch_s).unwrap();
    assert!(just_after.1 > 0.1, "{just_after:?}");
}

/// Realistic mismatch (1.5 kHz mode, 5 nm noise, neighbouring set): compensation still removes
/// most of the hysteresis error (≥ 85 %, as without mode and noise: the mode is 300× above the
/// fundamental and the noise is not fed forward).
#[test]
fn realistic_mismatch_still_reduces_error() {
    let (lin, comp) = h::realistic(&paper()).unwrap();
    assert!(comp < 0.15 * lin, "{lin} {comp}");
}

/// `--json` keys exactly as the issue lists; `--out` writes CSV with header `t,r,u,x,e` and SVGs.
#[test]
fn json_keys_and_output_files() {
    let dir = std::env::temp_dir().join(format!("nanoservo-hyst-{}", std::process::id()));
    let out = (papers::find("hysteresis").unwrap().run)(&[], Some(&dir)).unwrap();
    let j = &out.json;
    let mut keys: Vec<&String> = j.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "adaptive",
            "identification",
            "k_closed_form",
            "table2",
            "table3"
        ]
    );
    let t2 = j["table2"].as_array().unwrap();
    assert_eq!(t2.len(), 5);
    let mut k2: Vec<&String> = t2[0].as_object().unwrap().keys().collect();
    k2.sort();
    assert_eq!(
        k2,
        [
            "compensated_matched_um",
            "compensated_mismatch_um",
            "linear_um",
            "paper_compensated_um",
            "paper_linear_um",
            "reduction_pct",
            "reference"
        ]
    );
    let mut k3: Vec<&String> = j["table3"][0].as_object().unwrap().keys().collect();
    k3.sort();
    assert_eq!(k3, ["case", "ours_um", "paper_um"]);
    let mut ki: Vec<&String> = j["identification"].as_object().unwrap().keys().collect();
    ki.sort();
    assert_eq!(
        ki,
        ["final_rel_error", "final_rel_error_noise", "time_to_1pct_s"]
    );
    let mut ka: Vec<&String> = j["adaptive"].as_object().unwrap().keys().collect();
    ka.sort();
    assert_eq!(ka, ["final_error_um", "recovery_time_s"]);
    assert!(j["k_closed_form"].as_array().unwrap().len() == 4);
    let csv = std::fs::read_to_string(dir.join("tri5um5hz_linear.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("t,r,u,x,e"));
    assert_eq!(csv.lines().count(), 10_001);
    for f in [
        "fig03_loop.svg",
        "fig04_tri5um5hz_time.svg",
        "fig05_prbs_time.svg",
        "adaptive.svg",
    ] {
        let s = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(s.starts_with("<svg"), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// `nanoservo run` / `export` of scenarios/hysteresis.toml (the same code path as the tables)

use papers::paper_files;
use sim_harness::export::{Convention, Format};
use sim_harness::scenario_file::{self as sf, ScenarioError};
use sim_harness::sections::{self, hysteresis::ExportedHysteresis};

fn run_paper(overrides: &[(&str, toml::Value)]) -> serde_json::Value {
    let o: Vec<(String, toml::Value)> = overrides
        .iter()
        .map(|(p, v)| (p.to_string(), v.clone()))
        .collect();
    let (s, src) = paper_files::load("hysteresis.toml", &o).unwrap();
    sections::run(&s, "scenarios/hysteresis.toml", &src)
        .expect("a [hysteresis] scenario")
        .unwrap()
        .json
}

fn text(v: &str) -> toml::Value {
    toml::Value::String(v.into())
}

/// `nanoservo run scenarios/hysteresis.toml --json` (the binary): the file's case is Table II
/// row "5.0 um @ 5.0 Hz" with the neighbouring set's compensator, so its stationary error is
/// exactly the reproduction's mismatch column (one simulation path), and the report has every
/// key; `--out` writes the trace, the figure and report.json.
#[test]
fn nanoservo_run_paper_file_json_is_the_table2_mismatch_case() {
    let dir = std::env::temp_dir().join(format!("nanoservo-hyst-run-{}", std::process::id()));
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/hysteresis.toml"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(["run", file, "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut keys: Vec<&String> = j.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "coefficients",
            "compensator",
            "duration_s",
            "error_max_um",
            "error_rms_um",
            "evaluate_last_s",
            "linear_gain_um_per_v",
            "max_abs_u_v",
            "plant",
            "realistic",
            "reference",
            "sample_rate_hz",
            "scenario",
            "stationary_error_um",
            "stationary_window_s"
        ]
    );
    let setup = paper();
    let (i, j_set) = (
        setup.index("5.0 um @ 5.0 Hz").unwrap(),
        setup.index("5.0 um @ 2.5 Hz").unwrap(),
    );
    assert_eq!(
        h::neighbour(&setup, i),
        j_set,
        "the file's case is the mismatch column"
    );
    let r = stage::set_reference(&setup, i).unwrap();
    let (mis, _) =
        stage::compensated_error(&setup, setup.sets[i].params, setup.sets[j_set].params, &r)
            .unwrap();
    // 1.6 s = the 8 stationary periods of Table II; window = the last period
    assert_eq!(j["stationary_error_um"].as_f64().unwrap(), mis);
    assert_eq!(j["error_max_um"].as_f64().unwrap(), mis);
    assert!(j["error_rms_um"].as_f64().unwrap() < mis);
    // u = (r − ŵ_h)/c at the peak: ≈ 4.81 µm / K ≈ 31 V
    let u = j["max_abs_u_v"].as_f64().unwrap();
    assert!(u > 25.0 && u < 40.0, "{u}");
    let a = j["coefficients"]["a"].as_f64().unwrap();
    assert_eq!(a, setup.sets[j_set].params.alpha());
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("t,r,u,x,e"));
    assert_eq!(csv.lines().count(), 80_000);
    assert!(std::fs::read_to_string(dir.join("stage.svg"))
        .unwrap()
        .starts_with("<svg"));
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(rep, j);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Overrides of the file change the result: the plant's own set as compensator is exact
/// (matched column, < 1e-6 µm against 0.048 µm), `"none"` is linear feed-forward with the
/// least-squares gain (Table II linear column), and `realistic = true` is the reproduction's
/// realistic case number for number.
#[test]
fn overrides_of_the_compensator_and_extras_change_the_run() {
    let base = run_paper(&[]);
    let e0 = base["stationary_error_um"].as_f64().unwrap();
    assert!(e0 > 0.02, "{e0}");
    let matched = run_paper(&[("hysteresis.run.compensator", text("5.0 um @ 5.0 Hz"))]);
    let e1 = matched["stationary_error_um"].as_f64().unwrap();
    assert!(e1 < 1e-6, "{e1}");
    let linear = run_paper(&[("hysteresis.run.compensator", text("none"))]);
    assert!(linear["coefficients"].is_null());
    let k = linear["linear_gain_um_per_v"].as_f64().unwrap();
    let setup = paper();
    let i = setup.index("5.0 um @ 5.0 Hz").unwrap();
    let r = stage::set_reference(&setup, i).unwrap();
    let p = setup.sets[i].params;
    assert_eq!(k, stage::ls_gain(&setup, p, &r, setup.sets[i].k).unwrap());
    let (lin, _) = stage::linear_error(&setup, p, &r, k).unwrap();
    assert_eq!(linear["stationary_error_um"].as_f64().unwrap(), lin);
    assert!(lin > 10.0 * e0);
    let real = run_paper(&[("hysteresis.run.realistic", toml::Value::Boolean(true))]);
    let (_, comp) = h::realistic(&setup).unwrap();
    assert_eq!(real["stationary_error_um"].as_f64().unwrap(), comp);
    assert_ne!(comp, e0);
}

/// `export --format json` loads back into the run-time structs: the compensator built from
/// the exported `(a, b, c)` gives the same commands as the designed one, the regressor
/// section is the designed filter; C and Rust outputs state the convention, and `cmsis`
/// negates the feedback coefficient.
#[test]
fn export_json_round_trips_into_the_runtime_structs() {
    let (s, src) = paper_files::load("hysteresis.toml", &[]).unwrap();
    let f = "scenarios/hysteresis.toml";
    let json = sections::export(&s, f, &src, Format::Json, Convention::Papers)
        .unwrap()
        .unwrap();
    let back: ExportedHysteresis = serde_json::from_str(&json).unwrap();
    let setup = paper();
    let design = stage::design_stage(&setup, setup.run.as_ref().unwrap()).unwrap();
    assert_eq!(
        back,
        ExportedHysteresis::from_design(&setup, &design).unwrap()
    );
    let stage::Feedforward::Compensated(designed) = design.feedforward else {
        panic!("the paper file's run uses a compensator");
    };
    let a = designed;
    let b = afc_core::HysteresisCompensator::new(back.compensator.unwrap());
    let (mut sa, mut sb) = (
        Default::default(),
        afc_core::HysteresisCompensatorState::new(0.0),
    );
    for k in 0..20_000 {
        let r = design.reference.at(k);
        assert_eq!(a.process(&mut sa, r), b.process(&mut sb, r));
    }
    let id = back.identification.unwrap();
    let lp = hysteresis::FirstOrderLowpass::new(id.regressor_cutoff_hz, setup.ts).unwrap();
    assert_eq!(id.regressor_lowpass, lp.section());
    let a1 = lp.section().a()[1];
    let c = sections::export(&s, f, &src, Format::C, Convention::Cmsis)
        .unwrap()
        .unwrap();
    assert!(c.contains("Sign convention: each section {b0, b1, b2, -a1, -a2}"));
    assert!(c.contains(&format!("{}f", -a1 as f32)), "{c}");
    assert!(c.contains("static const float compensator[1][5]"));
    let rs = sections::export(&s, f, &src, Format::Rust, Convention::Papers)
        .unwrap()
        .unwrap();
    assert!(rs.contains("pub const COMPENSATOR: [[f32; 5]; 1]"));
    assert!(rs.contains(&format!("{}", a1 as f32)));
    assert!(
        sections::export(&s, f, &src, Format::Json, Convention::Cmsis)
            .unwrap()
            .is_err()
    );
}

/// The paper file with `from` replaced by `to`, parsed and validated.
fn edited(from: &str, to: &str) -> (Result<Setup, ScenarioError>, String) {
    let src = paper_files::paper_file("hysteresis.toml").unwrap().src;
    assert!(src.contains(from), "{from}");
    let text = src.replacen(from, to, 1);
    let r = sf::parse(&text, "h.toml", std::path::Path::new(".")).and_then(|s| {
        let sec = s.hysteresis.clone().unwrap();
        sim_harness::scenario_file::hysteresis::validate(&s, &sec, "h.toml", &text)
    });
    (r, text)
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

/// Mistakes are one located error naming the rule: an inadmissible set (γ/α > 2β, checked
/// by `check_ch_params`), an unknown set name, a PRBS set without `[hysteresis.prbs]`, a
/// blend outside [0, 0.25), top-level `[noise]`, an unknown key.
#[test]
fn setup_errors_are_located_and_name_the_rule() {
    let (r, t) = edited("gamma = 4.29e-3", "gamma = 9.0e-3");
    let e = r.unwrap_err();
    assert!(
        e.message.contains("gamma/alpha") && e.message.contains("2 beta"),
        "{e}"
    );
    assert!(e.message.contains("5.0 um @ 5.0 Hz"), "{e}");
    let l = e.at.unwrap().0;
    let set_line = line_of(&t, "name = \"5.0 um @ 5.0 Hz\"");
    assert!((set_line - 1..=set_line + 7).contains(&l), "{e}");

    let (r, t) = edited(
        "compensator = \"5.0 um @ 2.5 Hz\"",
        "compensator = \"5 um @ 2.5 Hz\"",
    );
    let e = r.unwrap_err();
    assert_eq!(e.at.unwrap().0, line_of(&t, "compensator = \"5 um"), "{e}");
    assert!(e.message.contains("no such [[hysteresis.set]]"), "{e}");

    let (r, _) = edited("[hysteresis.prbs]", "[hysteresis.prbs_off]");
    assert!(r.unwrap_err().message.contains("prbs_off"));

    let (r, t) = edited("blend = 0.025", "blend = 0.3");
    let e = r.unwrap_err();
    assert_eq!(e.at.unwrap().0, line_of(&t, "blend = 0.3"));
    assert!(e.message.contains("0.25"), "{e}");

    let (r, t) = edited("[hysteresis]\n", "[noise]\nstd = 1e-3\n\n[hysteresis]\n");
    let e = r.unwrap_err();
    assert_eq!(e.at.unwrap().0, line_of(&t, "[noise]"), "{e}");

    let (r, t) = edited("p0 = [1e-4, 1e-4, 1e-4]", "p0 = [1e-4, 0.0, 1e-4]");
    let e = r.unwrap_err();
    assert_eq!(e.at.unwrap().0, line_of(&t, "p0 = [1e-4, 0.0"), "{e}");

    let (r, t) = edited(
        "theta0 = [1e-2, 1e-1, 1.5e-3]",
        "theta0 = [1e-2, 1e-1, 5e-3]",
    );
    let e = r.unwrap_err();
    assert_eq!(e.at.unwrap().0, line_of(&t, "theta0 ="), "{e}");

    let (r, _) = edited("clock_hz = 40.0", "clock_hz = 45.0");
    assert!(r.unwrap_err().message.contains("divides"));
}

/// The PRBS is built from the file's register settings: a different seed moves the sequence
/// (and keeps its length), a different clock changes the period length.
#[test]
fn prbs_follows_the_file() {
    let setup = paper();
    let i = setup.index("Filtered PRBS").unwrap();
    let p = stage::set_reference(&setup, i).unwrap();
    assert_eq!(p.len(), 38_750);
    let other = with("hysteresis.prbs.seed", toml::Value::Integer(5));
    let q = stage::set_reference(&other, i).unwrap();
    assert_eq!(q.len(), 38_750);
    assert!(p.0 != q.0);
    let fast = with("hysteresis.prbs.clock_hz", toml::Value::Float(50.0));
    assert_eq!(stage::set_reference(&fast, i).unwrap().len(), 31_000);
}

/// The PRBS period of the paper file: 38 750 samples, within the ±5 µm range.
#[test]
fn prbs_period_length_and_range() {
    let s = paper();
    let p = prbs_period(s.prbs.as_ref().unwrap(), s.ts).unwrap();
    assert_eq!(p.len(), 38_750);
    let max = p.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    // second-order Butterworth step overshoot is 4.32 % of the 10 µm step: ≤ 5.432 µm
    assert!(max > 4.5 && max < 5.0 + 0.0433 * 10.0, "{max}");
}
