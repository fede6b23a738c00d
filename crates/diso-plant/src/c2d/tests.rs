use super::*;
use crate::continuous::ContinuousResponse;
use crate::presets::afc_diso::{lower_piezo, upper_piezo, TS};
use afc_core::frequency::poly_z_inv;
use afc_core::FrequencyResponse;
use core::f64::consts::{PI, TAU};

fn rel(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// Independent reference: the analytic step-invariant ZOH of `α/(s² + 2ζωs + ω²)`, ζ < 1.
///
/// Step response `y(t) = (α/ω²)[1 − e^{−σt}(cos ω_d t + (σ/ω_d) sin ω_d t)]`, σ = ζω,
/// ω_d = ω√(1−ζ²). With `r = e^{−σT}`, `c = cos ω_d T`, `s = sin ω_d T`,
/// `H(z) = (1 − z^-1) Z{y(kT)}` = `(b1 z^-1 + b2 z^-2)/(1 − 2rc z^-1 + r² z^-2)` with
/// `b1 = (α/ω²)(1 − rc − (σ/ω_d) r s)`, `b2 = (α/ω²)(r² − rc + (σ/ω_d) r s)`.
fn closed_form_zoh(m: &Mode, ts: f64) -> ([f64; 3], [f64; 3]) {
    let sigma = m.zeta * m.omega;
    let wd = m.omega * (1.0 - m.zeta * m.zeta).sqrt();
    let (r, c, s) = ((-sigma * ts).exp(), (wd * ts).cos(), (wd * ts).sin());
    let g0 = m.alpha / (m.omega * m.omega);
    let q = sigma / wd * r * s;
    (
        [0.0, g0 * (1.0 - r * c - q), g0 * (r * r - r * c + q)],
        [1.0, -2.0 * r * c, r * r],
    )
}

fn closed_form_response(g: &ModalSum, ts: f64, wt: f64) -> Complex<f64> {
    g.modes()
        .iter()
        .map(|m| {
            let (b, a) = closed_form_zoh(m, ts);
            poly_z_inv(&b, wt) / poly_z_inv(&a, wt)
        })
        .sum()
}

/// (a) At 1 Hz the ZOH model equals the continuous one delayed by half a sample.
///
/// `G_d(e^{jωT}) = Σ_k G(j(ω + kω_s)) · (1 − e^{−jωT})/(j(ω + kω_s)T)`. The k = 0 term is
/// `G(jω) e^{−jωT/2} · sin(ωT/2)/(ωT/2)`, relative deviation `(ωT)²/24 ≈ 4.1e-7` at 1 Hz
/// (ωT = π·10⁻³). The aliased terms k ≠ 0: `|G(jkω_s)| ≈ Σα/(kω_s)² = 1.85e-3/k²` against
/// `|G(0)| = 0.047`, times the factor `ω/(ω + kω_s)`; the ±k pair cancels to first order, so
/// their sum is `≲ 2·0.039·(ω/ω_s)²·Σ1/k² ≈ 3e-8`. Hence `|G_d − G e^{−jωT/2}| / |G| < 1e-6`
/// (we assert 1e-6), whereas the delay alone is `ωT/2 = 1.6e-3` (asserted to be seen in the
/// phase to 1e-6 rad).
#[test]
fn zoh_lower_piezo_matches_continuous_at_1hz_up_to_half_sample_delay() {
    let p = lower_piezo();
    let pd = p.c2d_zoh(TS).unwrap();
    let f = 1.0;
    let wt = TAU * f * TS;
    let g = p.response_hz(f);
    let gd = pd.freq_response(wt);
    let delayed = g * Complex::from_polar(1.0, -wt / 2.0);
    let err = rel(gd, delayed);
    assert!(
        err < 1e-6,
        "relative error vs half-sample-delayed G: {err:e}"
    );
    // without the delay compensation the mismatch is ≈ ωT/2
    let raw = rel(gd, g);
    assert!(
        (raw - wt / 2.0).abs() < 1e-5,
        "raw mismatch {raw:e}, ωT/2 = {:e}",
        wt / 2.0
    );
    let phase_lag = (g / gd).arg();
    assert!((phase_lag - wt / 2.0).abs() < 1e-6);
}

/// (b) Matrix-exponential ZOH vs the analytic step-invariant formula at 200 frequencies
/// from 0.5 Hz to just below Nyquist, both plants, 1e-9 relative to the sum of the modal
/// magnitudes (the modal sum cancels near anti-resonances, so |Σ| alone could be tiny).
#[test]
fn zoh_modal_matches_closed_form_step_invariant_below_nyquist() {
    for g in [lower_piezo(), upper_piezo()] {
        let gd = g.c2d_zoh(TS).unwrap();
        let generic = zoh(&g.to_state_space(), TS).unwrap();
        let per_mode = g.c2d_zoh_modes(TS).unwrap();
        for i in 0..200 {
            let wt = PI * (0.0005 + 0.9985 * i as f64 / 199.0);
            let want = closed_form_response(&g, TS, wt);
            let scale: f64 = g
                .modes()
                .iter()
                .map(|m| {
                    let (b, a) = closed_form_zoh(m, TS);
                    (poly_z_inv(&b, wt) / poly_z_inv(&a, wt)).norm()
                })
                .sum();
            let got = gd.freq_response(wt);
            assert!(
                (got - want).norm() <= 1e-9 * scale,
                "wt = {wt}: {got} vs {want}"
            );
            assert!((generic.freq_response(wt) - want).norm() <= 1e-9 * scale);
            let pm: Complex<f64> = per_mode.iter().map(|h| h.freq_response(wt)).sum();
            assert!((pm - want).norm() <= 1e-9 * scale);
            // and the plain relative error wherever |Σ| is not cancelled
            if want.norm() > 0.1 * scale {
                assert!(rel(got, want) < 1e-9);
            }
        }
    }
}

#[test]
fn zoh_mode_tf_coefficients_match_closed_form() {
    for m in lower_piezo().modes().iter().chain(upper_piezo().modes()) {
        let h = zoh_mode_tf(m, TS).unwrap();
        let (b, a) = closed_form_zoh(m, TS);
        let g0 = m.dc_gain().abs();
        for (x, y) in h.num().iter().zip(&b) {
            assert!((x - y).abs() < 1e-11 * g0, "{:?} vs {:?}", h.num(), b);
        }
        for (x, y) in h.den().iter().zip(&a) {
            assert!((x - y).abs() < 1e-12, "{:?} vs {:?}", h.den(), a);
        }
    }
}

#[test]
fn zoh_of_double_integrator_and_oscillator_match_closed_forms() {
    let t = 0.01;
    // double integrator: A_d = [[1, T], [0, 1]], B_d = [T²/2, T]
    let g = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let gd = zoh(&g, t).unwrap();
    let want_a = DMatrix::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]);
    let want_b = DMatrix::from_column_slice(2, 1, &[t * t / 2.0, t]);
    assert!((gd.a() - want_a).norm() < 1e-15);
    assert!((gd.b() - want_b).norm() < 1e-15);
    // undamped oscillator with ωT = 2.5 (large norm, exercises scaling and squaring):
    // e^{AT} = [[cos, sin], [−sin, cos]], B_d = [(1 − cos)/ω, sin/ω]
    let w = 250.0;
    let g = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]),
        DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let gd = zoh(&g, t).unwrap();
    let (c, s) = ((w * t).cos(), (w * t).sin());
    let want_a = DMatrix::from_row_slice(2, 2, &[c, s, -s, c]);
    let want_b = DMatrix::from_column_slice(2, 1, &[(1.0 - c) / w, s / w]);
    assert!((gd.a() - want_a).norm() < 1e-13);
    assert!((gd.b() - want_b).norm() < 1e-15);
}

#[test]
fn zoh_preserves_dc_gain_and_is_stable() {
    for g in [lower_piezo(), upper_piezo()] {
        let gd = g.c2d_zoh(TS).unwrap();
        assert!((gd.freq_response(0.0).re - g.dc_gain()).abs() < 1e-12 * g.dc_gain().abs());
        assert!(gd.max_pole_magnitude() < 1.0);
        gd.check_stable().unwrap();
    }
}

#[test]
fn c2d_rejects_non_positive_or_non_finite_sample_time() {
    let g = lower_piezo();
    let zpk = Zpk::new(vec![], vec![Complex::new(-1.0, 0.0)], 1.0).unwrap();
    let tf = Tf::new(vec![1.0], vec![1.0, 1.0]).unwrap();
    for ts in [0.0, -1e-3] {
        let e = Err(PlantError::NonPositiveSampleTime { ts });
        assert_eq!(g.c2d_zoh(ts).map(|_| ()), e);
        assert_eq!(zoh(&g.to_state_space(), ts).map(|_| ()), e);
        assert_eq!(matched(&zpk, ts).map(|_| ()), e);
        assert_eq!(tustin(&tf.to_state_space(), ts, None).map(|_| ()), e);
        assert_eq!(tustin_tf(&tf, ts, None).map(|_| ()), e);
    }
    assert!(matches!(
        zoh(&g.to_state_space(), f64::NAN),
        Err(PlantError::NonFinite { what: "ts", .. })
    ));
}

#[test]
fn matched_dc_gain_equals_continuous_dc_gain() {
    // G(s) = 3 (s + 50) / ((s² + 2·0.1·300 s + 300²)(s + 1000)), relative degree 2
    let wn: f64 = 300.0;
    let wd = wn * (1.0f64 - 0.01).sqrt();
    let g = Zpk::new(
        vec![Complex::new(-50.0, 0.0)],
        vec![
            Complex::new(-0.1 * wn, wd),
            Complex::new(-0.1 * wn, -wd),
            Complex::new(-1000.0, 0.0),
        ],
        3.0e5,
    )
    .unwrap();
    let h = matched(&g, TS).unwrap();
    let g0 = g.response_jw(0.0).re;
    assert!((h.freq_response(0.0).re - g0).abs() < 1e-13 * g0.abs());
    // poles at e^{pT}
    let mut got: Vec<f64> = h.poles().iter().map(|z| z.norm()).collect();
    got.sort_by(f64::total_cmp);
    let mut want = vec![
        (-1000.0 * TS).exp(),
        (-0.1 * wn * TS).exp(),
        (-0.1 * wn * TS).exp(),
    ];
    want.sort_by(f64::total_cmp);
    for (a, b) in got.iter().zip(&want) {
        assert!((a - b).abs() < 1e-12);
    }
    // the two zeros at infinity went to z = −1
    let at_minus_one = h
        .zeros()
        .iter()
        .filter(|z| (**z + 1.0).norm() < 1e-6)
        .count();
    assert_eq!(at_minus_one, 2);
}

#[test]
fn matched_with_integrator_matches_low_frequency_gain() {
    // G(s) = 10/(s (s + 10)): s·G(s) → 1 as s → 0; H_d·T/(1 − z^-1) → 1 as z → 1
    let g = Zpk::new(
        vec![],
        vec![Complex::new(0.0, 0.0), Complex::new(-10.0, 0.0)],
        10.0,
    )
    .unwrap();
    let h = matched(&g, 0.001).unwrap();
    let wt = 1e-6;
    let z_inv = Complex::from_polar(1.0, -wt);
    let lf = h.freq_response(wt) * (1.0 - z_inv) / 0.001;
    let w = wt / 0.001;
    let want = g.response_jw(w) * Complex::new(0.0, w); // s·G(s) at s = jω, ≈ 1 − jω/10
    assert!((lf - want).norm() < 1e-5, "{lf} vs {want}");
    assert!((lf.re - 1.0).abs() < 1e-6);
}

#[test]
fn matched_rejects_pole_at_or_above_nyquist() {
    let w = TAU * 1000.0; // exactly Nyquist at 2 kHz
    let g = Zpk::new(
        vec![],
        vec![Complex::new(-10.0, w), Complex::new(-10.0, -w)],
        1.0,
    )
    .unwrap();
    assert!(matches!(
        matched(&g, TS),
        Err(PlantError::AboveNyquist { nyquist_hz, .. }) if nyquist_hz == 1000.0
    ));
    // a fast *real* pole is fine
    let g = Zpk::new(vec![], vec![Complex::new(-1e5, 0.0)], 1e5).unwrap();
    assert!(matched(&g, TS).is_ok());
}

#[test]
fn tustin_preserves_dc_gain() {
    let p = upper_piezo();
    let tf = p.to_tf().unwrap();
    let h = tustin_tf(&tf, TS, None).unwrap();
    let ss = tustin(&p.to_state_space(), TS, None).unwrap();
    let g0 = p.dc_gain();
    assert!((h.freq_response(0.0).re - g0).abs() < 1e-9 * g0.abs());
    assert!((ss.freq_response(0.0).re - g0).abs() < 1e-12 * g0.abs());
}

#[test]
fn tustin_prewarped_frequency_maps_exactly() {
    let p = lower_piezo();
    let f = 387.0;
    let wt = TAU * f * TS;
    let ss = tustin(&p.to_state_space(), TS, Some(f)).unwrap();
    let tf = tustin_tf(&p.to_tf().unwrap(), TS, Some(f)).unwrap();
    let g = p.response_hz(f);
    assert!(rel(ss.freq_response(wt), g) < 1e-10);
    assert!(rel(tf.freq_response(wt), g) < 1e-7);
    // without pre-warping the resonance is shifted, so the response there differs
    let plain = tustin(&p.to_state_space(), TS, None).unwrap();
    assert!(rel(plain.freq_response(wt), g) > 1e-2);
    // and in general G_d(e^{jωT}) = G(j (2/T) tan(ωT/2))
    let w_map = 2.0 / TS * (wt / 2.0).tan();
    assert!(rel(plain.freq_response(wt), p.response_jw(w_map)) < 1e-10);
}

#[test]
fn tustin_rejects_prewarp_at_nyquist_and_non_positive() {
    let tf = Tf::new(vec![1.0], vec![1.0, 1.0]).unwrap();
    assert!(matches!(
        tustin_tf(&tf, TS, Some(1000.0)),
        Err(PlantError::AboveNyquist { .. })
    ));
    assert!(matches!(
        tustin(&tf.to_state_space(), TS, Some(0.0)),
        Err(PlantError::NonPositiveFrequency { .. })
    ));
}
