//! The AFC-DISO paper's controller `C_mlp(z)` and the failure mode it exposes:
//!
//! ```text
//! C_mlp(z) = (1.86 − 1.14z^-1 − 1.86z^-2 + 1.14z^-3) / (1 − 2.52z^-1 + 2.04z^-2 − 0.52z^-3)
//!          = (1+z^-1)(1.86−1.14z^-1)(1−z^-1) / [(1−z^-1)^2 (1−0.52z^-1)]
//! ```
//!
//! A canonical direct form II keeps `w = x / den`, i.e. it double-integrates the input; the
//! realized [`Iir`] cancels `(1 − z^-1)` and keeps one (observable) integrator.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use afc_core::{iir::IirState, FrequencyResponse, Iir};
use diso_plant::iir::{realize, IirDesign};

const NUM: [f64; 4] = [1.86, -1.14, -1.86, 1.14];
const DEN: [f64; 4] = [1.0, -2.52, 2.04, -0.52];

/// Peak input amplitude: 0.5 + 0.3 + 0.2 (sinusoids) + 1e-3 (noise).
const INPUT_AMPLITUDE: f64 = 1.001;

/// Bounded zero-mean test input: three sinusoids at 37, 113, 271 cycles per 1000 samples
/// (ωT >= 0.23 rad/sample) plus uniform noise of amplitude 1e-3 from a deterministic LCG.
struct Input {
    table: Vec<f64>,
    k: usize,
    lcg: u64,
}

impl Input {
    fn new() -> Self {
        let tau = core::f64::consts::TAU;
        let table = (0..1000)
            .map(|k| {
                let t = k as f64 / 1000.0;
                0.5 * (tau * 37.0 * t).sin()
                    + 0.3 * (tau * 113.0 * t + 1.0).sin()
                    + 0.2 * (tau * 271.0 * t + 2.0).sin()
            })
            .collect();
        Self {
            table,
            k: 0,
            lcg: 0x2545_F491_4F6C_DD1D,
        }
    }

    fn next(&mut self) -> f64 {
        self.lcg = self
            .lcg
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let u = (self.lcg >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
        let x = self.table[self.k % 1000] + 1e-3 * (2.0 * u - 1.0);
        self.k += 1;
        x
    }
}

/// The reference of what goes wrong: canonical direct form II of `NUM / DEN`,
/// `w[k] = x[k] − a1 w[k−1] − a2 w[k−2] − a3 w[k−3]`, `y[k] = Σ b_i w[k−i]`.
struct CanonicalDf2<F> {
    b: [F; 4],
    a: [F; 4],
    w: [F; 3],
}

impl<F: afc_core::Sample> CanonicalDf2<F> {
    fn new() -> Self {
        Self {
            b: NUM.map(|v| F::from(v).unwrap()),
            a: DEN.map(|v| F::from(v).unwrap()),
            w: [F::zero(); 3],
        }
    }

    fn process(&mut self, x: F) -> F {
        let [_, a1, a2, a3] = self.a;
        let [b0, b1, b2, b3] = self.b;
        let [w1, w2, w3] = self.w;
        let w = x - a1 * w1 - a2 * w2 - a3 * w3;
        self.w = [w, w1, w2];
        b0 * w + b1 * w1 + b2 * w2 + b3 * w3
    }

    fn max_abs(&self) -> F {
        self.w.iter().fold(F::zero(), |m, v| nan_max(m, v.abs()))
    }
}

fn nan_max<F: afc_core::Sample>(m: F, v: F) -> F {
    if v.is_nan() || v > m {
        v
    } else {
        m
    }
}

struct Run {
    iir_state_max: f64,
    df2_state_max: f64,
    early_output_mismatch: f64,
}

fn run<F: afc_core::Sample>(samples: usize) -> Run {
    let c: Iir<F, 4> = realize(&NUM, &DEN).unwrap();
    let mut state = IirState::default();
    let mut df2 = CanonicalDf2::<F>::new();
    let mut df2_f64 = CanonicalDf2::<f64>::new();
    let mut input = Input::new();
    let (mut iir_max, mut df2_max, mut early) = (F::zero(), F::zero(), 0.0_f64);
    for k in 0..samples {
        let x64 = input.next();
        let x = F::from(x64).unwrap();
        let y = c.process(&mut state, x).to_f64().unwrap();
        df2.process(x);
        iir_max = nan_max(iir_max, state.max_abs());
        df2_max = nan_max(df2_max, df2.max_abs());
        if k < 2000 {
            // early on, the f64 canonical form is still accurate: the realized filter (in F)
            // must produce the same output
            let y_ref = df2_f64.process(x64);
            early = early.max((y - y_ref).abs() / y_ref.abs().max(1.0));
        }
    }
    Run {
        iir_state_max: iir_max.to_f64().unwrap(),
        df2_state_max: df2_max.to_f64().unwrap_or(f64::INFINITY),
        early_output_mismatch: early,
    }
}

/// Bound on the realized filter's state: 100× the peak input amplitude. Derivation: the
/// reduced filter is `1.86 (1+z^-1)/(1−0.52z^-1) · (1−0.613z^-1)/(1−z^-1)`; the first section
/// has gain <= 1.86·2/0.48 ≈ 7.8, the integrator's state is the running sum of a signal whose
/// sinusoidal part (ωT >= 0.23) integrates to <= 1/(2 sin(0.115)) ≈ 4.4× its amplitude and whose
/// noise part is a random walk of ~3·1e-3/√3·√n ≈ 16 after n = 10^7 samples.
const STATE_BOUND: f64 = 100.0 * INPUT_AMPLITUDE;

fn check<F: afc_core::Sample>(samples: usize, tolerance_early: f64) {
    let r = run::<F>(samples);
    println!(
        "{} samples, {}: Iir max |state| = {:.3e}, canonical DF-II max |w| = {:.3e}, \
         Iir vs f64 DF-II over the first 2000 outputs = {:.1e}",
        samples,
        core::any::type_name::<F>(),
        r.iir_state_max,
        r.df2_state_max,
        r.early_output_mismatch
    );
    assert!(r.iir_state_max.is_finite() && r.iir_state_max <= STATE_BOUND);
    assert!(
        r.df2_state_max.is_nan() || r.df2_state_max > 100.0 * STATE_BOUND,
        "the canonical DF-II did not drift: {}",
        r.df2_state_max
    );
    assert!(r.early_output_mismatch <= tolerance_early);
}

#[test]
fn cmlp_realization_cancels_the_common_unit_factor() {
    let d = IirDesign::new(&NUM, &DEN).unwrap();
    assert_eq!(d.cancelled(), 1);
    assert_eq!(d.order(), 2);
    let c: Iir<f64, 4> = d.realize().unwrap();
    assert_eq!(c.max_pole_magnitude(), 1.0);
    // the remaining integrator is exact: a section with denominator 1 − z^-1
    assert!(c.sections().iter().any(|s| s.a() == [1.0, -1.0, 0.0]));
    let c32: Iir<f32, 4> = realize(&NUM, &DEN).unwrap();
    assert!(c32.sections().iter().any(|s| s.a() == [1.0, -1.0, 0.0]));
}

#[test]
fn cmlp_state_bounded_while_canonical_df2_drifts_1e5_samples_f64() {
    check::<f64>(100_000, 1e-9);
}

#[test]
fn cmlp_state_bounded_while_canonical_df2_drifts_1e5_samples_f32() {
    check::<f32>(100_000, 1e-4);
}

/// 10^7 samples: run by `cargo test --release` (too slow unoptimized).
#[cfg(not(debug_assertions))]
#[test]
fn cmlp_state_bounded_while_canonical_df2_drifts_1e7_samples_f64() {
    check::<f64>(10_000_000, 1e-9);
}

/// 10^7 samples: run by `cargo test --release` (too slow unoptimized).
#[cfg(not(debug_assertions))]
#[test]
fn cmlp_state_bounded_while_canonical_df2_drifts_1e7_samples_f32() {
    check::<f32>(10_000_000, 1e-4);
}

#[test]
fn cmlp_frequency_response_matches_polynomial_ratio_away_from_cancellation() {
    use afc_core::frequency::poly_z_inv;
    let c: Iir<f64, 4> = realize(&NUM, &DEN).unwrap();
    for i in 1..=400 {
        let w = 0.01 + (core::f64::consts::PI - 0.01) * i as f64 / 400.0;
        let direct = poly_z_inv(&NUM, w) / poly_z_inv(&DEN, w);
        let h = c.freq_response(w);
        assert!((h - direct).norm() <= 1e-9 * direct.norm(), "w = {w}");
    }
}

#[test]
fn cmlp_impulse_response_matches_long_division() {
    // h[k] = (num[k] − Σ_{j>=1} den[j] h[k−j]) / den[0]
    let mut h = [0.0_f64; 50];
    for k in 0..50 {
        let acc = NUM.get(k).copied().unwrap_or(0.0)
            - (1..DEN.len())
                .filter(|&j| j <= k)
                .map(|j| DEN[j] * h[k - j])
                .sum::<f64>();
        h[k] = acc / DEN[0];
    }
    let c: Iir<f64, 4> = realize(&NUM, &DEN).unwrap();
    let mut s = IirState::default();
    for (k, &hk) in h.iter().enumerate() {
        let y = c.process(&mut s, if k == 0 { 1.0 } else { 0.0 });
        assert!(
            (y - hk).abs() <= 1e-9 * hk.abs().max(1.0),
            "k = {k}: {y} vs {hk}"
        );
    }
}
