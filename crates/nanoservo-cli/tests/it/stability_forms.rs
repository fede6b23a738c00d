//! Issue 14 §1: the closed-loop stability verdict and the largest pole do not depend on the
//! form the plant is written in (`modal`, `tf`, `zpk`, `ss`).
//!
//! The stages are in `tests/data/stability/`, written by `reference.py` there, each physics
//! in every form (and the issue's mix: a `tf` coarse plant beside a `zpk` fine one). The
//! reference values below are that script's output: the closed loop assembled from each
//! plant **as written** (companion forms and all), discretized by `mpmath.expm`, its
//! eigenvalues by `mpmath.eig` in 50-digit arithmetic — an independent implementation that
//! shares no code with nanoservo (run `python3 reference.py --no-write` to reprint them).
//! They are cross-checked here against the `modal` form of the same physics too.

use afc_core::frequency::FnResponse;
use afc_core::Complex;
use diso_plant::miso::closed_loop_ss;
use diso_plant::stability::{ArgumentError, ClosedLoopStability, PoleCount};
use diso_plant::{c2d, DiscreteSs, Tf};
use nanoservo_cli::run_report;
use sim_harness::run::{self, FloatType, LoopReport, RunReport};
use sim_harness::scenario_file as sf;
use sim_harness::sweep::{sweep, Spacing, SweepSpec};
use std::path::{Path, PathBuf};

const FORMS: [&str; 4] = ["modal", "tf", "zpk", "ss"];

/// Tolerance on the largest pole magnitude across forms and against the reference (the
/// issue's requirement). The measured spread is far smaller (see the assertions' messages).
const POLE_TOLERANCE: f64 = 1e-6;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/stability")
}

fn source(name: &str) -> String {
    std::fs::read_to_string(data().join(format!("{name}.toml"))).unwrap()
}

fn report(name: &str) -> RunReport {
    let src = source(name);
    let s = sf::parse(&src, name, &data()).unwrap();
    run::run_scenario(&s, name, &src, FloatType::F64)
        .unwrap()
        .report
}

/// `(largest |z|, its frequency in Hz, verdict)` of one loop, from `reference.py`.
type Expected = (f64, f64, &'static str);

/// One stage: its file stem, the reference of the base loop and of the loop with the banks.
struct Stage {
    stem: &'static str,
    base: Expected,
    afc: Expected,
}

/// `reference.py`'s table (50-digit eigenvalues of the plant as written, rounded to 15
/// digits; the frequency of a real pole is 0). Every form of a stage has the same values to
/// ≤ 1e-16 there.
const STAGES: [Stage; 4] = [
    Stage {
        stem: "dual5k",
        base: (0.999_518_093_719_108, 0.0, "stable"),
        afc: (0.999_523_638_738_509, 0.0, "stable"),
    },
    Stage {
        stem: "piezo3",
        base: (0.997_881_671_789_608, 449.949_372_152, "stable"),
        afc: (0.999_971_009_772_356, 24.609_689_307_4, "stable"),
    },
    Stage {
        stem: "span",
        base: (0.998_038_178_401_162, 0.0, "stable"),
        afc: (0.999_744_213_652_545, 4.824_303_569_6, "stable"),
    },
    Stage {
        stem: "marginal",
        base: (0.989_997_266_972_166, 799.839_983_997, "stable"),
        afc: (1.0, 60.0, "marginal"),
    },
];

fn check(file: &str, loop_name: &str, l: &LoopReport, want: Expected, modal: &LoopReport) {
    let (mag, hz, verdict) = want;
    let at = format!("{file} {loop_name}");
    assert_eq!(l.stability, verdict, "{at}: {:?}", l.stability_check);
    assert!(l.stability_check.agree, "{at}: {:?}", l.stability_check);
    assert_eq!(l.stable, verdict == "stable", "{at}");
    let err = (l.closed_loop_max_pole_magnitude - mag).abs();
    assert!(
        err <= POLE_TOLERANCE,
        "{at}: |z| {} vs {mag}",
        l.closed_loop_max_pole_magnitude
    );
    let spread = (l.closed_loop_max_pole_magnitude - modal.closed_loop_max_pole_magnitude).abs();
    assert!(
        spread <= POLE_TOLERANCE,
        "{at}: {spread:e} from the modal form"
    );
    assert_eq!(l.stability, modal.stability, "{at}");
    // the frequency of the largest pole: to 0.01 Hz (a real pole: exactly 0 up to rounding
    // of the angle of a pole whose imaginary part is rounding)
    assert!(
        (l.closed_loop_max_pole_hz - hz).abs() < 1e-2,
        "{at}: {} Hz vs {hz}",
        l.closed_loop_max_pole_hz
    );
}

/// Every stage in every form (coarse/fine plants with `tf` coefficients up to 7e11, a
/// three-mode piezo whose `tf` has coefficients up to 1e24, a plant in m/V with gains 1e-8 …
/// 1e3 in one loop, a marginal loop): the same verdict, both criteria agreeing, and the same
/// largest pole to 1e-6 as the 50-digit reference and as the `modal` form.
#[test]
fn every_plant_form_gives_the_reference_largest_pole_and_verdict() {
    for stage in &STAGES {
        let modal = report(&format!("{}_modal", stage.stem));
        let modal_afc = modal.afc_loop.clone().unwrap();
        for form in FORMS {
            let file = format!("{}_{form}", stage.stem);
            let r = report(&file);
            check(&file, "base", &r.base_loop, stage.base, &modal.base_loop);
            let afc = r.afc_loop.as_ref().unwrap();
            check(&file, "afc", afc, stage.afc, &modal_afc);
        }
    }
}

/// The `span` plant as a `tf` with `num` and `den` both scaled by 1e-3 (coefficients from
/// 1e-3 to 1.4e11; the same transfer function): the same figures as the `modal` form.
#[test]
fn a_tf_with_coefficients_from_1e_minus_3_to_1e11_gives_the_same_figures() {
    let modal = report("span_modal");
    let r = report("span_tf_scaled");
    check(
        "span_tf_scaled",
        "base",
        &r.base_loop,
        STAGES[2].base,
        &modal.base_loop,
    );
    let afc = r.afc_loop.as_ref().unwrap();
    check(
        "span_tf_scaled",
        "afc",
        afc,
        STAGES[2].afc,
        modal.afc_loop.as_ref().unwrap(),
    );
}

/// Issue 14's symptom: a 5 kHz two-actuator stage whose coarse plant is a `tf` (two modes in
/// rad/s, coefficients up to 7e11) and fine plant a `zpk`. It reported |z| = 419, unstable;
/// here it gives the modal form's (and the reference's) 0.999518 base / 0.999524 with AFC.
#[test]
fn issue14_tf_coarse_zpk_fine_stage_is_stable() {
    let modal = report("dual5k_modal");
    let r = report("dual5k_issue");
    check(
        "dual5k_issue",
        "base",
        &r.base_loop,
        STAGES[0].base,
        &modal.base_loop,
    );
    let afc = r.afc_loop.as_ref().unwrap();
    check(
        "dual5k_issue",
        "afc",
        afc,
        STAGES[0].afc,
        modal.afc_loop.as_ref().unwrap(),
    );
}

/// The stages exercise the fault: the pre-issue-14 path — the companion realization of the
/// `tf` discretized as is, the closed-loop eigenvalues taken without balancing — is far
/// from the reference on `dual5k_tf`, so the tests above would fail on it.
#[test]
fn the_unbalanced_companion_realization_is_wrong_on_the_dual_stage() {
    let src = source("dual5k_tf");
    let s = sf::parse(&src, "dual5k_tf", &data()).unwrap();
    let d = run::design(&s, "dual5k_tf", &src).unwrap();
    let doc: toml::Value = toml::from_str(&src).unwrap();
    let coeffs = |v: &toml::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    let naive: Vec<DiscreteSs> = doc["actuator"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            let p = &a["plant"];
            let g = Tf::new(coeffs(&p["num"]), coeffs(&p["den"])).unwrap();
            c2d::zoh(&g.to_state_space(), d.ts()).unwrap()
        })
        .collect();
    let cl = closed_loop_ss(&*d.controller, &naive, true).unwrap();
    let unbalanced = cl
        .a()
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    println!("unbalanced companion: largest |z| = {unbalanced}");
    let err = (unbalanced - STAGES[0].afc.0).abs();
    assert!(err > 1e-3, "unbalanced companion: |z| = {unbalanced}");
    // ... while the report's own figure, from the same design, is right
    let good = d.stability(true).unwrap().max_pole_magnitude();
    assert!((good - STAGES[0].afc.0).abs() < POLE_TOLERANCE, "{good}");
}

/// A pole within 1e-6 of the unit circle is `marginal`, with its frequency, in the JSON and
/// in the table — not a bare `NO` beside a healthy phase margin.
#[test]
fn marginal_loop_is_reported_as_marginal_with_its_frequency() {
    for form in FORMS {
        let r = report(&format!("marginal_{form}"));
        let afc = r.afc_loop.as_ref().unwrap();
        assert_eq!(afc.stability, "marginal", "{form}");
        assert!(!afc.stable);
        assert!(
            afc.phase_margin_deg > 30.0,
            "{form}: {}",
            afc.phase_margin_deg
        );
        let text = run_report::render(&r);
        assert!(text.contains("marginal (60.0 Hz)"), "{form}:\n{text}");
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["afc_loop"]["stability"], "marginal");
        let hz = json["afc_loop"]["closed_loop_max_pole_hz"]
            .as_f64()
            .unwrap();
        assert!((hz - 60.0).abs() < 1e-6, "{form}: {hz}");
    }
}

/// `reference.py`'s boundary of the fine plant's gain (the same number in every form: the
/// modal `alpha`, the `tf` `num[0]`, the `zpk` `gain`, the `ss` `c[0][0]`) at which the
/// largest pole of the loop with the banks reaches |z| = 1 (30-digit log-bisection; the
/// same 113784419.071 for all four files).
const DUAL5K_BOUNDARY: f64 = 113_784_419.071;

/// A sweep of the fine plant's gain finds the same boundary whatever the form, at the
/// reference's value.
#[test]
fn sweep_finds_the_same_boundary_in_every_form() {
    let paths = [
        ("modal", "actuator[1].plant.modes[0].alpha"),
        ("tf", "actuator[1].plant.num[0]"),
        ("zpk", "actuator[1].plant.gain"),
        ("ss", "actuator[1].plant.c[0][0]"),
    ];
    let mut found = Vec::new();
    for (form, path) in paths {
        let file = format!("dual5k_{form}");
        let spec = SweepSpec {
            param: path.to_string(),
            from: 1e7,
            to: 1e9,
            steps: 9,
            spacing: Spacing::Log,
            simulate: false,
        };
        let r = sweep(&source(&file), &file, &data(), &[], &spec, false).unwrap();
        assert!(r.rows.iter().all(|row| row.error.is_none()), "{form}");
        assert_eq!(r.rows[0].stability, Some("stable"), "{form}");
        assert_eq!(r.boundaries.len(), 1, "{form}: {:?}", r.boundaries);
        let b = &r.boundaries[0];
        assert_eq!(b.becomes, "unstable", "{form}");
        let rel = (b.at - DUAL5K_BOUNDARY).abs() / DUAL5K_BOUNDARY;
        // the final bracket is 1e-3 of the grid step (the step around 1.1e8 is 1e8 → 1.78e8:
        // 7.8e4 wide, 6.8e-4 relative), and the sweep's change is where the verdict leaves
        // "stable" (|z| = 1 − 1e-6), the reference's where |z| = 1: 1e-3 covers both
        assert!(rel < 1e-3, "{form}: {} vs {DUAL5K_BOUNDARY}", b.at);
        assert!(
            b.tolerance < 1e-3 * DUAL5K_BOUNDARY,
            "{form}: {}",
            b.tolerance
        );
        found.push(b.at);
    }
    let (lo, hi) = found
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &x| (l.min(x), h.max(x)));
    // the forms' largest poles agree to ~1e-12, so their bisections take the same steps
    assert!(hi / lo - 1.0 < 1e-9, "{found:?}");
}

/// When the two criteria disagree (or the argument principle cannot count), the report says
/// so: `"unresolved"`, not stable, `agree: false`, `UNRESOLVED` in the table and a warning
/// naming both counts — it never picks one.
#[test]
fn disagreeing_criteria_are_reported_as_unresolved() {
    let eig = [Complex::new(0.5, 0.2), Complex::new(0.9, 0.0)];
    let l = |z: f64| Complex::new(0.3, 0.0) / (Complex::from_polar(1.0, z) - 0.9);
    let loop_of =
        |cl: &ClosedLoopStability| run::loop_report(&FnResponse(l), 1000.0, [1.0, 400.0], cl);
    let counted = PoleCount {
        beyond_inner: 1,
        beyond_outer: 1,
    };
    let disputed = loop_of(&ClosedLoopStability::new(&eig, Ok(counted)));
    assert_eq!(disputed.stability, "unresolved");
    assert!(!disputed.stable && !disputed.stability_check.agree);
    assert_eq!(disputed.stability_check.eigenvalues.stability, "stable");
    let ap = disputed.stability_check.argument_principle.unwrap();
    assert_eq!((ap.stability, ap.beyond_outer), ("unstable", 1));
    assert_eq!(run_report::stability_cell(&disputed), "UNRESOLVED");
    let note = run_report::stability_note(&disputed).unwrap();
    assert!(
        note.starts_with("WARNING: stability unresolved")
            && note.contains("eigenvalues say stable (0 poles")
            && note.contains("argument principle says unstable (1 poles"),
        "{note}"
    );
    let failed = loop_of(&ClosedLoopStability::new(
        &eig,
        Err(ArgumentError::TooManyEvaluations),
    ));
    assert_eq!(failed.stability, "unresolved");
    assert!(failed.stability_check.argument_principle.is_none());
    let why = failed
        .stability_check
        .argument_principle_error
        .clone()
        .unwrap();
    assert!(why.contains("evaluations"), "{why}");
    assert!(run_report::stability_note(&failed).unwrap().contains(&why));
    let agreed = loop_of(&ClosedLoopStability::new(&eig, Ok(PoleCount::of(&eig))));
    assert_eq!((agreed.stability, agreed.stable), ("stable", true));
    assert!(run_report::stability_note(&agreed).is_none());
}
