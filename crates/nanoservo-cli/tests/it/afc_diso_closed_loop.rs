//! AFC-DISO Sections IV–V: the closed loop with AFC (Tables 5–8) against the paper, each with
//! a reasoned tolerance. The whole reproduction runs once (`OnceLock`) and is shared.

use papers::afc_diso::closed_loop::{self, ClosedLoopResults, SchemeResult, CRITERION_UM, N_TICKS};
use papers::afc_diso::setup::Setup;
use papers::afc_diso::{self, output, AfcDisoReport};
use std::sync::OnceLock;

fn all() -> &'static (AfcDisoReport, ClosedLoopResults) {
    static R: OnceLock<(AfcDisoReport, ClosedLoopResults)> = OnceLock::new();
    R.get_or_init(|| afc_diso::reproduce_with_traces().unwrap())
}

fn scheme(name: &str) -> &'static SchemeResult {
    all().1.schemes.iter().find(|s| s.name == name).unwrap()
}

/// Eq. (15) with the continuous plant (no ZOH half-sample delay) reproduces Table 5 to about
/// 3° rms (papers README; the ZOH plant gives about 14°). 5° leaves room for the two-decimal
/// controller coefficients but rejects the ZOH reading and any sign error (which is ≫ 20°).
#[test]
fn table5_theta_eq15_within_5_deg_rms() {
    let r = &all().0;
    assert!(
        r.theta_table5_rms_error_deg < 5.0,
        "{}",
        r.theta_table5_rms_error_deg
    );
    assert!(r.closed_loop.theta_table5_rms_error_zoh_deg > 10.0);
}

/// Paper: GM 15.92 dB with the previous AFC. The base-loop GM already differs by 1.4 dB from
/// the paper (17.39 vs 16.02, rounding of the printed controllers), so 2 dB is the same
/// tolerance as for the base loop; the AFC itself moves the GM by < 0.1 dB at 566 Hz.
#[test]
fn gain_margin_with_previous_afc_within_2db_of_15_92() {
    let gm = all().0.gain_margin_previous_afc_db;
    assert!((gm - 15.92).abs() < 2.0, "{gm}");
}

/// Section V / Fig. 11: both AFC schemes bring every harmonic 10–210 Hz below the 0.3 µm
/// criterion once converged; without AFC the 10 Hz harmonic is well above it (> 3×).
/// "Proposed" here is our redesign (Table 6 θ/λ injected before the notches converge with
/// time constants of 100–500 s and are not converged in 60 s, tested below).
#[test]
fn afc_schemes_drive_every_harmonic_below_0_3um_without_afc_10hz_well_above() {
    assert!(scheme("none").harmonics_um[0] > 3.0 * CRITERION_UM);
    for name in ["previous", "proposed_redesigned"] {
        let s = scheme(name);
        assert!(s.max_residual_harmonic_um < CRITERION_UM, "{name}: {s:?}");
        assert!(s.convergence_time_s.is_some(), "{name}");
    }
}

/// Table 6 as printed, injected before the notches: stable (all closed-loop poles inside the
/// unit circle), and learning: the residual harmonics are below the no-AFC ones, but not yet
/// below 0.3 µm after 60 s (documented, not hidden).
#[test]
fn table6_before_notch_is_stable_but_slow() {
    let p = scheme("proposed");
    let n = scheme("none");
    assert!(p.closed_loop_max_pole_magnitude < 1.0);
    assert!(p.harmonics_um[0] < 0.2 * n.harmonics_um[0]);
    assert!(p.max_residual_harmonic_um < n.max_residual_harmonic_um);
}

/// **Regression, not validation**: Table 6 at the controller inputs is unstable at 30, 50 and
/// 210 Hz — a list the paper does not print; it was taken from this program's own output
/// (papers README), so the test guards against a change, it does not check the paper.
#[test]
fn regression_table6_at_controller_inputs_unstable_at_30_50_210hz() {
    let c = &all().1;
    assert_eq!(c.controller_input_unstable_hz, vec![30.0, 50.0, 210.0]);
    assert!(c.controller_input_max_pole > 1.0);
}

/// Table 7: σ(y_up) proposed ≤ 0.7 × previous (paper −45%; the issue asks ≥ 30 % less) and
/// σ(y_tp) within 2 % (paper 0 %: both track the same square wave). Checked for the redesign
/// (converged); Table 6 as printed also cuts σ(y_up), but its σ(y_tp) still carries the
/// unconverged harmonics.
#[test]
fn table7_sigma_up_reduced_by_30pct_and_sigma_tp_within_2pct() {
    let prev = scheme("previous").sigma_um;
    let prop = scheme("proposed_redesigned").sigma_um;
    assert!(prop.up <= 0.7 * prev.up, "{prop:?} vs {prev:?}");
    assert!(
        (prop.tp / prev.tp - 1.0).abs() < 0.02,
        "{prop:?} vs {prev:?}"
    );
    assert!(scheme("proposed").sigma_um.up <= 0.7 * prev.up);
}

/// Table 8 / Fig. 14: the previous scheme loses closed-loop stability (eigenvalues including
/// the AFC states) at a smaller added mass than the proposed one (Table 6 and redesign).
#[test]
fn previous_scheme_goes_unstable_at_smaller_added_mass_than_proposed() {
    let prev = scheme("previous").instability_mass_ratio.unwrap();
    for name in ["proposed", "proposed_redesigned"] {
        let prop = scheme(name).instability_mass_ratio.unwrap_or(f64::INFINITY);
        assert!(prev < prop, "{name}: {prev} vs {prop}");
    }
}

/// Eq. (22) from a simulated stepped-sine sweep (AFC off) equals the analytic |S| within 1 dB
/// over 20–500 Hz. The simulation is the same LTI system, and each 1-s window holds whole
/// periods (no leakage) after a 1-s settle (slowest pole 0.9948^2000 ≈ 3e-5), so the
/// agreement is far tighter than 1 dB; 1 dB is the bar.
#[test]
fn sine_sweep_sensitivity_within_1db_of_analytic_20_500hz() {
    let c = &all().1;
    let band: Vec<_> = c
        .sweep
        .iter()
        .filter(|x| (20.0..=500.0).contains(&x.0))
        .collect();
    assert!(band.len() >= 40);
    for (f, est, ana) in band {
        assert!((est - ana).abs() < 1.0, "{f} Hz: {est} vs {ana}");
    }
}

/// CSV contract: the header exactly, one row per tick.
#[test]
fn csv_header_and_row_count() {
    let tr = &all().1.traces[1];
    let text = output::csv(tr);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,r,e,y_lp,y_up,u_lp,u_up"));
    assert_eq!(lines.count(), N_TICKS);
    let row: Vec<f64> = text
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row.len(), 7);
    assert_eq!(row[0], 0.0005);
}

/// JSON contract keys are present and finite (or null where allowed).
#[test]
fn json_closed_loop_keys_present_and_finite() {
    let j = serde_json::to_value(&all().0).unwrap();
    let more = [
        "gain_margin_previous_afc_db",
        "theta_table5_rms_error_deg",
        "theta_table6_rms_error_deg",
    ];
    for k in crate::common::CONTRACT_KEYS.into_iter().chain(more) {
        assert!(j[k].as_f64().is_some_and(f64::is_finite), "{k}: {}", j[k]);
    }
    assert!(j["notches"].is_array());
    for s in ["none", "previous", "proposed"] {
        assert!(j["max_residual_harmonic_um"][s]
            .as_f64()
            .is_some_and(f64::is_finite));
        let v = &j["instability_mass_ratio"][s];
        assert!(v.is_null() || v.as_f64().is_some_and(f64::is_finite), "{s}");
    }
    for s in ["previous", "proposed"] {
        for a in ["lp", "up", "tp"] {
            assert!(j["sigma_um"][s][a].as_f64().is_some_and(f64::is_finite));
        }
        let v = &j["convergence_time_s"][s];
        assert!(v.is_null() || v.as_f64().is_some_and(f64::is_finite));
    }
}

/// `--out` writes the three contract CSVs and the seven figures.
#[test]
fn out_dir_gets_csv_and_svg() {
    let dir = std::env::temp_dir().join(format!("nanoservo-afc-out-{}", std::process::id()));
    let files = output::write(&dir, Setup::paper().unwrap(), &all().1).unwrap();
    for f in [
        "none.csv",
        "previous.csv",
        "proposed.csv",
        "fig05_base_loop.svg",
        "fig14_sensitivity_vs_mass.svg",
    ] {
        assert!(files.iter().any(|p| p.ends_with(f)), "{f}");
    }
    let svg = std::fs::read_to_string(dir.join("fig11_error.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("<polyline"));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = closed_loop::SCHEMES;
}

/// The paper's controllers (Tables 5 and 6, f64 and their f32 cast) give exactly the bits
/// recorded from the tick of commit 1fbe510: every command, AFC signal and clip flag of
/// 20 000 ticks of an error sequence with NaN/±inf samples and bursts that clip the commands,
/// digested (FNV-1a). The C port of the f32 controller is held to the same bits, so a change
/// of the arithmetic or of its order (e.g. a faster walk over the banks) fails here.
#[test]
fn paper_controllers_give_the_recorded_bits_in_f32_and_f64() {
    use closed_loop::Scheme;
    use sim_harness::run::SimController;
    fn digest<F: afc_core::Sample>(ctl: &SimController<F>) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325_u64;
        let mut clipped = 0u32;
        let mut word = |w: u64| {
            for b in w.to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        let mut st = ctl.new_state();
        for k in 0..20_000u32 {
            let t = f64::from(k);
            let e = match k % 997 {
                5 => f64::NAN,
                6 => f64::INFINITY,
                7 => f64::NEG_INFINITY,
                100..=120 => 80.0 * (t * 0.1).sin(),
                _ => 5.0 * (t * std::f64::consts::TAU / 200.0).sin() + 0.3 * (t * 0.77).cos(),
            };
            let out = ctl.process(&mut st, F::from(e).unwrap());
            clipped += u32::from(out.saturated.iter().any(|&s| s));
            for i in 0..2 {
                word(out.commands[i].to_f64().unwrap().to_bits());
                word(out.afc[i].to_f64().unwrap().to_bits());
                word(u64::from(out.saturated[i]));
            }
        }
        assert!(clipped > 0, "the bursts must reach the limits");
        h
    }
    let mut got = Vec::new();
    for scheme in [
        Scheme::Previous,
        Scheme::Proposed,
        Scheme::ProposedControllerInput,
        Scheme::ProposedRedesigned,
    ] {
        let ctl = closed_loop::controller(scheme).unwrap();
        let c32: SimController<f32> = ctl.cast().unwrap();
        got.push((scheme.name(), digest(&*ctl), digest(&c32)));
    }
    eprintln!("{got:#x?}");
    let recorded: [(&str, u64, u64); 4] = [
        ("previous", 0xda6217c4365d6a3c, 0x372784d9afb00e9b),
        ("proposed", 0xe9788a04d52d37f0, 0x4af876704fe295ca),
        (
            "proposed_controller_input",
            0xaf01310df4e3df5c,
            0x6f2ba6294eb4e1a3,
        ),
        (
            "proposed_redesigned",
            0x14371bacd744129b,
            0x395107b49ee219ff,
        ),
    ];
    assert_eq!(got, recorded);
}
