//! `nanoservo reproduce dcf` (DCF paper, Sections III–IV) against the paper and the issue's
//! acceptance criteria, with reasoned tolerances.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use papers::dcf::{self, DcfResults};
use std::sync::OnceLock;

fn results() -> &'static DcfResults {
    static R: OnceLock<DcfResults> = OnceLock::new();
    R.get_or_init(|| dcf::compute().unwrap().0)
}

/// The JSON contract: exactly these keys exist (others may be added), `steps[]` objects carry
/// the listed fields, and every value is computed (finite numbers).
#[test]
fn json_has_the_issue_keys() {
    let out = dcf::run(&[], None).unwrap();
    let j = &out.json;
    for k in [
        "state_feedback_poles_hz",
        "dsa_phase_margin_deg",
        "dsa_crossover_hz",
        "lm_phase_margin_deg",
        "gamma_phase_margin_deg",
        "tyr_peak",
        "u2_peak_15um_v",
        "steps",
        "shock_peak_error_um",
    ] {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    let steps = j["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 5);
    for s in steps {
        for k in [
            "step_um",
            "settle_ms",
            "j",
            "single_stage_settle_ms",
            "single_stage_j",
            "j_payload",
        ] {
            assert!(
                s.get(k).is_some_and(|v| v.is_f64() || v.is_u64()),
                "steps[].{k}: {s}"
            );
        }
    }
    for k in ["dsa", "single_stage"] {
        assert!(j["shock_peak_error_um"][k].as_f64().unwrap() > 0.0);
    }
    assert!(out.text.contains("Table 1"));
}

/// "A−BF poles at 30 Hz and 60 Hz (±1 Hz)": one natural frequency per pole pair.
#[test]
fn state_feedback_poles_are_30_and_60_hz() {
    let p = &results().state_feedback_poles_hz;
    assert_eq!(p.len(), 2);
    assert!(
        (p[0] - 30.0).abs() < 1.0 && (p[1] - 60.0).abs() < 1.0,
        "{p:?}"
    );
    assert!(results().bezout_max_residual < 1e-9);
}

/// DSA PM 54° at 146 Hz (±3°, ±5 Hz), LM PM 13° (±3°), Γ PM 102° (±3°).
#[test]
fn margins_match_section_3b() {
    let r = results();
    assert!((r.dsa_phase_margin_deg - 54.0).abs() < 3.0);
    assert!((r.dsa_crossover_hz.unwrap() - 146.0).abs() < 5.0);
    assert!((r.lm_phase_margin_deg - 13.0).abs() < 3.0);
    assert!((r.lm_crossover_hz.unwrap() - 84.0).abs() < 5.0);
    assert!((r.gamma_phase_margin_deg - 102.0).abs() < 3.0);
    assert!(
        r.dsa_gain_margin_above_crossover_db.is_none(),
        "paper: GM = inf"
    );
}

/// ‖T_yr‖∞ ≤ 1.067 (eq. (36)) with γ = 0.5; the simulated 15 µm step keeps |u₂| ≤ 5 V
/// (eq. (37)) and agrees with the ideal LTI peak within 5% (the sampled loop differs from the
/// continuous design by the hold and the Tustin warping, PM 49° vs 54°).
#[test]
fn tyr_and_u2_constraints_hold() {
    let r = results();
    assert!(r.tyr_peak <= 1.067);
    assert!(r.u2_peak_15um_v <= 5.0);
    assert!((r.u2_peak_15um_v / r.u2_peak_15um_design_v - 1.0).abs() < 0.05);
}

/// Table 1: for every step the DSA's J is below the single-stage J, and within the same order
/// as the paper's experimental J (ratio in [1/3, 3]: the experiment adds sensor quantization
/// noise and friction the model lacks). Settling times are reported, not asserted beyond
/// being finite (for steps ≥ 50 µm they hinge on a ~1 µm overshoot).
#[test]
fn table1_dsa_cost_is_below_single_stage_and_same_order_as_paper() {
    for s in &results().steps {
        assert!(s.j < s.single_stage_j, "{s:?}");
        let ratio = s.j / s.paper_j;
        assert!((1.0 / 3.0..=3.0).contains(&ratio), "{s:?}");
        assert!(s.settle_ms.is_some() && s.single_stage_settle_ms.is_some());
        assert!(s.u1_peak_v <= 1.0 && s.u2_peak_v <= 5.0);
    }
}

/// Payload: J changes by a few percent, the same sign as the paper's (+0 … +1.8%); with our
/// assumed m₀ = 5 kg (k₁ −17%) the change stays below +15%.
#[test]
fn payload_changes_cost_by_a_few_percent() {
    for s in &results().steps {
        let change = s.j_payload / s.j - 1.0;
        assert!((-0.01..0.15).contains(&change), "{s:?}");
    }
}

/// Shock: the peak error with the PA is at least 3× smaller than with the LM alone.
#[test]
fn shock_peak_error_is_3x_smaller_with_the_pa() {
    let s = &results().shock_peak_error_um;
    assert!(s.single_stage >= 3.0 * s.dsa, "{s:?}");
}

/// 1000 µm: the target is reached, u₁ saturates during the PTOS phase, the PA does not
/// saturate, and the hand-over happens once (no chattering).
#[test]
fn long_step_reaches_target_with_saturated_ptos() {
    let l = &results().step_1000um;
    assert!(l.final_error_um < 1e-3);
    assert!(l.ptos_u1_saturated_fraction > 0.0);
    assert!(l.u2_peak_v < 5.0);
    assert_eq!(l.mode_switches, 1);
    assert!(l.settle_ms.is_some());
}

/// `--out DIR` writes the CSV traces with the contract header and the five SVG figures.
#[test]
fn out_dir_gets_csv_and_svg() {
    let dir = std::env::temp_dir().join(format!("nanoservo-dcf-{}", std::process::id()));
    let (_, traces) = dcf::compute().unwrap();
    let files = dcf::write_outputs(&dir, &traces).unwrap();
    for fig in [
        "fig04_tyd_gamma",
        "fig05_open_loops",
        "fig06_closed_loops",
        "fig09_shock",
        "fig10_step_1000um",
    ] {
        let p = dir.join(format!("{fig}.svg"));
        let s = std::fs::read_to_string(&p).unwrap();
        assert!(s.starts_with("<svg") && s.contains("polyline"), "{fig}");
    }
    let csv = std::fs::read_to_string(dir.join("step_15um_dsa.csv")).unwrap();
    assert_eq!(csv.lines().next().unwrap(), "t,r,y,y1,y2,u1,u2");
    assert!(files.len() > 10);
    let _ = std::fs::remove_dir_all(&dir);
}

fn nanoservo(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap()
}

/// `nanoservo run scenarios/dcf.toml --json` designs the paper's stage through the same path
/// as the reproduction (same margins, bit for bit) and simulates the file's 15 µm step: it
/// settles, stays within the PA stroke and the input limits, switches mode at most once, and
/// its J equals the reproduction's 15 µm Table 1 row (same design, plant, step, duration).
#[test]
fn run_dcf_toml_json_matches_the_reproduction() {
    let out = nanoservo(&["run", "scenarios/dcf.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = results();
    let d = &j["design"];
    assert_eq!(
        d["dsa_phase_margin_deg"].as_f64().unwrap(),
        r.dsa_phase_margin_deg
    );
    assert_eq!(d["gamma_search"].as_f64(), r.gamma_search);
    assert_eq!(d["tyr_peak"].as_f64().unwrap(), r.tyr_peak);
    assert!(d["stable"].as_bool().unwrap());
    // the slowest closed-loop pole is the LM state-feedback pair s² + k₁F₁[1] s + k₁F₁[0]
    // (−165 ± 95j rad/s): |z| = exp(−165 T) = 0.96753; ZOH/Tustin move it by < 1e-3
    let pole = d["sampled_closed_loop_max_pole"].as_f64().unwrap();
    let lm_re = -0.5 * ::dcf::design::PAPER_K1 * ::dcf::design::PAPER_F1[1];
    assert!((pole - (lm_re * dcf::TS).exp()).abs() < 1e-3, "{pole}");
    let s = &j["simulation"];
    let row = r.steps.iter().find(|s| s.step_um == 15.0).unwrap();
    assert_eq!(s["j"].as_f64().unwrap(), row.j);
    assert_eq!(s["settle_ms"].as_f64(), row.settle_ms);
    assert_eq!(s["u2_peak_v"].as_f64().unwrap(), row.u2_peak_v);
    assert!(s["pa_within_stroke"].as_bool().unwrap());
    assert!(s["u1_peak_v"].as_f64().unwrap() <= 1.0);
    assert!(s["mode_switches"].as_u64().unwrap() <= 1);
    assert!(s["final_error_um"].as_f64().unwrap() < 0.01);
}

/// `run` with an override: γ = 0 removes the PA's share of the step (Q₂ = 0), so the 15 µm
/// step is slower (larger J) and the PA moves less; a reference override changes the step.
#[test]
fn overrides_change_the_run_results() {
    use papers::paper_files;
    let run = |ov: &[(&str, toml::Value)]| {
        let ov: Vec<(String, toml::Value)> =
            ov.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
        let (s, src) = paper_files::load("dcf.toml", &ov).unwrap();
        sim_harness::sections::run(&s, "scenarios/dcf.toml", &src)
            .unwrap()
            .unwrap()
            .json
    };
    let base = run(&[]);
    let g0 = run(&[("dual_stage.two_dof.gamma", toml::Value::Float(0.0))]);
    let j = |v: &serde_json::Value| v["simulation"]["j"].as_f64().unwrap();
    assert!(j(&g0) > 1.2 * j(&base), "{} vs {}", j(&g0), j(&base));
    assert!(
        g0["design"]["tyr_peak"].as_f64().unwrap() < base["design"]["tyr_peak"].as_f64().unwrap()
    );
    let pa = |v: &serde_json::Value| v["simulation"]["pa_peak_um"].as_f64().unwrap();
    assert!(pa(&g0) < pa(&base), "{} vs {}", pa(&g0), pa(&base));
    let small = run(&[("reference.offset", toml::Value::Float(5.0))]);
    let row = results().steps.iter().find(|s| s.step_um == 5.0).unwrap();
    assert_eq!(j(&small), row.j);
}

/// A violated rule is one located line: `β = 1.5` is reported at its key with the rule.
#[test]
fn invalid_beta_is_reported_at_its_line() {
    let (s, src) = papers::paper_files::load(
        "dcf.toml",
        &[("dual_stage.two_dof.beta".into(), toml::Value::Float(1.5))],
    )
    .unwrap();
    let e = sim_harness::sections::run(&s, "scenarios/dcf.toml", &src)
        .unwrap()
        .unwrap_err();
    let line = src.lines().position(|l| l.starts_with("beta")).unwrap() + 1;
    assert_eq!(e.at.map(|a| a.0), Some(line), "{e}");
    assert!(e.message.contains("0 <= beta <= 1"), "{e}");
}

/// `export --format json` round-trips into the run-time struct: the parsed coefficients are
/// the design's bit for bit and build the same controller; C and Rust carry every table with
/// the realization stated at the top.
#[test]
fn export_json_round_trips_into_the_runtime_controller() {
    use sim_harness::sections::dual_stage::{DualStageExport, REALIZATION};
    let out = nanoservo(&["export", "scenarios/dcf.toml", "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e: DualStageExport = serde_json::from_slice(&out.stdout).unwrap();
    let d = dcf::load_design(&[]).unwrap();
    assert_eq!(e.raw, d.raw);
    assert_eq!((e.enter_um, e.leave_um), (15.0, 20.0));
    assert_eq!(e.sample_rate_hz, 5000.0);
    let a = ::dcf::DsaController::<f64>::new(&e.raw, e.enter_um, e.leave_um).unwrap();
    let b = d.controller(dcf::Stage::Dual).unwrap();
    assert_eq!(a, b);
    assert!((e.ptos_linear_region_um - 416.7).abs() < 0.1);
    for (fmt, marker) in [
        ("c", "static const float dcf_phi[12][12]"),
        ("rust", "pub const DCF_PHI: [[f32; 12]; 12]"),
    ] {
        let out = nanoservo(&["export", "scenarios/dcf.toml", "--format", fmt]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains(marker) && text.contains(REALIZATION), "{fmt}");
        assert!(text.contains("dcf_ptos") || text.contains("DCF_PTOS"));
    }
}
