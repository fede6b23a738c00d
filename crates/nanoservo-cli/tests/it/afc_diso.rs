//! The AFC-DISO reproduction (Sections II–III) against the paper, with reasoned tolerances.

use afc_core::FrequencyResponse;
use diso_plant::DiscreteSs;
use papers::afc_diso::{self, BaseLoop, FS_HZ, TS};

/// Tables 3b/4b print three significant digits; the coarsest printed digit is 0.01 (e.g.
/// `-1.64`), so a correct coefficient is within half of that: 0.005.
const TABLE_ROUNDING: f64 = 0.005;

#[test]
fn table3b_4b_notch_coefficients_match_paper() {
    let notches = afc_diso::notch_comparisons().unwrap();
    assert_eq!(notches.len(), 8);
    for n in &notches {
        if n.known_paper_typo.is_some() {
            continue;
        }
        assert!(n.max_abs_diff < TABLE_ROUNDING, "{}: {n:?}", n.name);
        // DC gain 1 (matched-z with the DC gain matched)
        let dc = n.ours.b.iter().sum::<f64>() / n.ours.a.iter().sum::<f64>();
        assert!((dc - 1.0).abs() < 1e-12);
    }
}

/// Stricter: every coefficient agrees with its printed value to one unit of the last printed
/// digit (half a unit of rounding, plus as much again for the paper's own arithmetic: the
/// largest seen is 0.53 units), except the one known misprint.
#[test]
fn table3b_4b_notches_agree_to_the_printed_digit_except_the_typo() {
    for n in afc_diso::notch_comparisons().unwrap() {
        if n.known_paper_typo.is_none() {
            assert!(n.max_diff_printed_units <= 1.0, "{n:?}");
        }
    }
}

/// Table 4b prints N_up2 n_a = 0.600; from Table 4a it is 0.596 (3.6 units of the printed
/// digit off). The other four coefficients of that row match to the printed digit, so the
/// outlier is a misprint of one digit, not a different design.
#[test]
fn table4b_n_up2_scale_factor_is_the_known_typo() {
    let notches = afc_diso::notch_comparisons().unwrap();
    let n = notches.iter().find(|n| n.name == "N_up2").unwrap();
    assert!(n.known_paper_typo.is_some());
    assert!((n.ours.b[0] - 0.596).abs() < 0.0005, "{n:?}");
    let unit = afc_diso::printed_unit(n.paper.b[0]);
    assert!((n.paper.b[0] - n.ours.b[0]).abs() > 3.0 * unit);
    for i in 1..3 {
        assert!((n.ours.b[i] - n.paper.b[i]).abs() <= afc_diso::printed_unit(n.paper.b[i]));
        assert!((n.ours.a[i] - n.paper.a[i]).abs() <= afc_diso::printed_unit(n.paper.a[i]));
    }
    // only this one is flagged
    assert_eq!(
        notches
            .iter()
            .filter(|n| n.known_paper_typo.is_some())
            .count(),
        1
    );
}

/// The closed loop of Section III is stable: every eigenvalue of the closed-loop state-space
/// realization is strictly inside the unit circle. With C_mlp realized minimally, no
/// eigenvalue sits at exactly z = 1 (the non-minimal realization would leave one there).
#[test]
fn section3_base_loop_is_closed_loop_stable() {
    let r = afc_diso::reproduce_base().unwrap();
    assert!(r.closed_loop_max_pole_magnitude < 1.0 - 1e-6, "{r:?}");
    let cl = BaseLoop::new().unwrap().closed_loop().unwrap();
    assert!(cl
        .eigenvalues()
        .iter()
        .all(|z| (z - afc_core::Complex::new(1.0, 0.0)).norm() > 1e-6));
}

/// Paper: GM 17.39 dB. An independent computation of the same loop gives ≈ 16.0 dB; the gap is
/// within what the two-decimal rounding of the printed controller coefficients and the unknown
/// details of the paper's own computation explain. 2 dB still rejects a wrong loop structure
/// (e.g. the notch sum, which is unstable, or a missing controller).
#[test]
fn section3_gain_margin_is_within_2db_of_paper() {
    let r = afc_diso::reproduce_base().unwrap();
    assert!((r.gain_margin_db - 17.39).abs() < 2.0, "{r:?}");
    assert!(r.phase_crossover_hz.is_some() && r.gain_crossover_hz.is_some());
    // a positive phase margin at the (single) gain crossover
    assert!(r.phase_margin_deg > 30.0, "{r:?}");
}

/// Paper: "the maximum gain of S_tp is less than 3 dB" over 100–500 Hz (the design spec).
#[test]
fn section3_sensitivity_peak_100_500hz_is_below_3db() {
    let r = afc_diso::reproduce_base().unwrap();
    assert!(r.max_sensitivity_db_100_500hz < 3.0, "{r:?}");
    assert!((100.0..=500.0).contains(&r.max_sensitivity_at_hz));
}

/// The state-space loop used for the eigenvalues and the part-wise frequency response used
/// for the margins are the same transfer function (the minimal C_mlp only drops a cancelled
/// factor), so they agree to rounding at any frequency away from z = 1.
#[test]
fn state_space_loop_matches_frequency_response_of_parts() {
    let l = BaseLoop::new().unwrap();
    let ss = l.to_state_space().unwrap();
    for f in [1.0, 30.0, 112.0, 225.0, 400.0, 566.0, 900.0] {
        let a = l.freq_response_hz(f, FS_HZ);
        let b = ss.freq_response_hz(f, FS_HZ);
        assert!(
            (a - b).norm() <= 1e-7 * a.norm().max(1.0),
            "{f} Hz: {a} vs {b}"
        );
    }
}

/// Decision: eqs. (7)–(10) print the notches as a sum; with the sum of the four sections the
/// closed loop is unstable, so the cascade is the only sensible reading.
#[test]
fn notches_as_printed_sum_make_the_loop_unstable() {
    let l = BaseLoop::new().unwrap();
    let branch = |b: &afc_diso::Branch| -> DiscreteSs {
        let mut sum: Option<DiscreteSs> = None;
        for n in &b.notches {
            let s = DiscreteSs::from_biquad(n, TS).unwrap();
            sum = Some(match sum {
                None => s,
                Some(acc) => acc.parallel(&s).unwrap(),
            });
        }
        b.controller_ss
            .series(&sum.unwrap())
            .unwrap()
            .series(&b.plant)
            .unwrap()
    };
    let cl = branch(&l.lower)
        .parallel(&branch(&l.upper))
        .unwrap()
        .unity_feedback()
        .unwrap();
    assert!(cl.max_pole_magnitude() > 1.0);
}

/// The JSON object keeps the contract keys as direct keys and the paper values apart.
#[test]
fn report_json_has_contract_keys_and_paper_object() {
    let out = (papers::find("afc-diso").unwrap().run)(&[], None).unwrap();
    let j = out.json;
    for k in crate::common::CONTRACT_KEYS {
        assert!(j[k].is_number(), "{k}: {}", j[k]);
        assert!(j["paper"].get(k).is_some(), "paper.{k}");
    }
    assert_eq!(j["paper"]["gain_margin_db"], 17.39);
    assert_eq!(j["notches"].as_array().unwrap().len(), 8);
    assert!(j["notches"][0]["ours"]["b"].is_array());
    assert!(j["notches"][0]["paper"]["a"].is_array());
    assert!(j["notches"][0]["max_abs_diff"].is_number());
}
