//! Item 1 of the reliability issue, `afc-core` rows of the construction-time validation table
//! (`docs/validation.md`): one test per row, named after the row. Each feeds the rejected input,
//! checks the typed error variant and that its `Display` names the value and the rule.

use afc_core::afc::{AfcBank, AfcBankState, AfcChannel, AfcError, AfcLearning, Oscillator};
use afc_core::hysteresis_compensator::{check_ch_params, ChCoefficients, ChParamError};
use afc_core::kernel::{WalkPhase, WalkPlan, WalkSegment};
use afc_core::miso::{ActuatorChain, Injection, MisoController, MisoError};
use afc_core::playback::{Playback, PlaybackError};
use afc_core::ptos::{Ptos, PtosError};
use afc_core::{Biquad, FilterError, Fir, Iir, Saturation, SosCascade};
use core::num::NonZeroU32;

/// `$call` must fail with an error matching `$pat` whose message contains every `$s`.
macro_rules! rejects {
    ($call:expr, $pat:pat, [$($s:expr),* $(,)?]) => {{
        let e = match $call {
            Ok(_) => panic!("accepted: {}", stringify!($call)),
            Err(e) => e,
        };
        assert!(matches!(e, $pat), "{e:?}");
        let msg = e.to_string();
        $( assert!(msg.contains($s), "{msg:?} lacks {:?}", $s); )*
        println!("{msg}");
    }};
}

fn unit() -> SosCascade<f64, 4> {
    SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap()
}

fn gain() -> Iir<f64, 4> {
    Iir::from_sections(2.0, &[]).unwrap()
}

fn chain() -> ActuatorChain<f64, 4, 4, 0> {
    ActuatorChain::new(gain(), unit())
}

#[test]
fn biquad_new_rejects_non_finite_coefficient() {
    rejects!(
        Biquad::new([1.0, f64::NAN, 0.0], [1.0, 0.0, 0.0]),
        FilterError::NonFinite {
            what: "b",
            index: 1
        },
        ["b[1]", "not finite"]
    );
}

#[test]
fn biquad_new_rejects_zero_leading_denominator() {
    rejects!(
        Biquad::new([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        FilterError::ZeroLeadingDenominator,
        ["a0", "zero"]
    );
}

#[test]
fn biquad_new_rejects_coefficients_that_overflow_when_normalized() {
    rejects!(
        Biquad::new([1e300, 0.0, 0.0], [1e-300, 0.0, 0.0]),
        FilterError::NonFinite { what: "b/a0", .. },
        ["b/a0", "not finite"]
    );
}

#[test]
fn sos_cascade_new_rejects_non_finite_gain() {
    rejects!(
        SosCascade::new(f64::INFINITY, [Biquad::identity(); 2]),
        FilterError::NonFinite { what: "gain", .. },
        ["gain", "not finite"]
    );
}

#[test]
fn sos_cascade_from_sections_rejects_more_sections_than_capacity() {
    rejects!(
        SosCascade::<f64, 1>::from_sections(1.0, &[Biquad::identity(); 2]),
        FilterError::TooManySections {
            sections: 2,
            capacity: 1
        },
        ["2 sections", "capacity N = 1"]
    );
}

#[test]
fn sos_cascade_from_stable_sections_rejects_unit_circle_pole() {
    let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    rejects!(
        SosCascade::<f64, 2>::from_stable_sections(1.0, &[Biquad::identity(), int]),
        FilterError::UnstablePole { section: 1, .. },
        ["section 1", "magnitude 1"]
    );
}

#[test]
fn fir_new_rejects_non_finite_tap() {
    rejects!(
        Fir::new([1.0, f64::NEG_INFINITY, 0.5]),
        FilterError::NonFinite {
            what: "taps",
            index: 1
        },
        ["taps[1]", "not finite"]
    );
}

#[test]
fn saturation_new_rejects_non_finite_limit() {
    rejects!(
        Saturation::new(f64::NAN, 1.0),
        FilterError::NonFinite { what: "min", .. },
        ["min", "not finite"]
    );
}

#[test]
fn saturation_new_rejects_min_above_max() {
    rejects!(
        Saturation::new(2.0, -1.0),
        FilterError::InvalidRange { .. },
        ["[2, -1]", "min must be <= max"]
    );
}

#[test]
fn oscillator_new_rejects_harmonic_at_or_above_nyquist() {
    rejects!(
        Oscillator::<f64>::new(100, 200),
        AfcError::HarmonicOutOfRange {
            harmonic: 100,
            period_samples: 200
        },
        ["100", "200", "0 < 2·harmonic < period"]
    );
}

#[test]
fn oscillator_new_rejects_harmonic_zero() {
    rejects!(
        Oscillator::<f64>::new(0, 200),
        AfcError::HarmonicOutOfRange { harmonic: 0, .. },
        ["harmonic 0"]
    );
}

#[test]
fn oscillator_new_rejects_period_out_of_range() {
    rejects!(
        Oscillator::<f64>::new(1, 1 << 29),
        AfcError::PeriodOutOfRange { .. },
        ["536870912", "3 <= period <= 268435456"]
    );
}

#[test]
fn afc_learning_new_rejects_non_finite_constant() {
    rejects!(
        AfcLearning::<f64>::new(f64::NAN, 0.0),
        AfcError::NonFinite {
            what: "lambda_cos_theta",
            ..
        },
        ["lambda_cos_theta", "not finite"]
    );
}

#[test]
fn afc_learning_new_rejects_zero_step_size() {
    rejects!(
        AfcLearning::<f64>::new(0.0, 0.0),
        AfcError::NonPositiveStepSize { .. },
        ["λ = 0", "> 0"]
    );
}

#[test]
fn afc_learning_with_leakage_rejects_sigma_outside_0_1() {
    let l = AfcLearning::<f64>::new(2.5e-3, 0.0).unwrap();
    rejects!(
        l.with_leakage(1.5),
        AfcError::LeakageOutOfRange { .. },
        ["1.5"]
    );
    rejects!(
        l.with_leakage(-1e-3),
        AfcError::LeakageOutOfRange { .. },
        ["-0.001"]
    );
}

#[test]
fn afc_learning_with_max_amplitude_rejects_non_positive() {
    let l = AfcLearning::<f64>::new(2.5e-3, 0.0).unwrap();
    rejects!(
        l.with_max_amplitude(0.0),
        AfcError::NonPositiveAmplitude { .. },
        ["0", "> 0"]
    );
}

fn ch(h: u32, m: u32) -> AfcChannel<f64> {
    AfcChannel::from_period(h, m, 2.5e-3, 0.0).unwrap()
}

#[test]
fn afc_bank_new_rejects_more_channels_than_capacity() {
    rejects!(
        AfcBank::<f64, 1>::new(&[ch(1, 200), ch(3, 200)]),
        AfcError::TooManyChannels {
            channels: 2,
            capacity: 1
        },
        ["2 channels", "N = 1"]
    );
}

#[test]
fn afc_bank_new_rejects_channels_of_another_period() {
    rejects!(
        AfcBank::<f64, 2>::new(&[ch(1, 200), ch(3, 400)]),
        AfcError::MixedPeriods { index: 1, .. },
        ["channel 1", "400-sample", "200"]
    );
}

#[test]
fn afc_bank_new_rejects_harmonics_not_ascending() {
    rejects!(
        AfcBank::<f64, 2>::new(&[ch(3, 200), ch(3, 200)]),
        AfcError::HarmonicsNotAscending { index: 1, .. },
        ["channel 1", "harmonic 3", "above the previous"]
    );
}

#[test]
fn afc_bank_new_rejects_harmonics_needing_too_many_rotations() {
    // Harmonics 2, 3, 4000: the bank rotates from harmonic 1 (2 = 1 pre-rotation of the gap 1),
    // so reaching 4000 takes 3999 rotations of the base phasor.
    rejects!(
        AfcBank::<f64, 3>::new(&[ch(2, 100_000), ch(3, 100_000), ch(4000, 100_000)]),
        AfcError::TooManyRotations { rotations: 3999 },
        ["3999 phasor rotations", "more than 1024"]
    );
}

#[test]
fn afc_bank_state_reset_channel_rejects_index_out_of_range() {
    let mut s = AfcBankState::<f64, 2>::new();
    rejects!(
        s.reset_channel(2),
        AfcError::ChannelOutOfRange { index: 2, len: 2 },
        ["index 2", "< 2"]
    );
    rejects!(
        s.set_enabled(5, false),
        AfcError::ChannelOutOfRange { index: 5, len: 2 },
        ["index 5"]
    );
}

#[test]
fn actuator_chain_with_stroke_rejects_non_finite() {
    rejects!(
        chain().with_stroke(f64::NAN, 0.047),
        MisoError::NonFinite {
            what: "stroke_um",
            ..
        },
        ["stroke_um", "not finite"]
    );
}

#[test]
fn actuator_chain_with_stroke_rejects_non_positive_stroke() {
    rejects!(
        chain().with_stroke(-5.0, 0.047),
        MisoError::NonPositiveStroke { .. },
        ["-5 µm", "> 0"]
    );
}

#[test]
fn actuator_chain_with_stroke_rejects_zero_dc_gain() {
    rejects!(
        chain().with_stroke(20.0, 0.0),
        MisoError::ZeroDcGain { .. },
        ["|P(0)| = 0", "> 0"]
    );
}

#[test]
fn actuator_chain_with_stroke_rejects_limit_not_representable() {
    let c = ActuatorChain::<f32, 1, 1, 0>::new(SosCascade::identity(), SosCascade::identity());
    rejects!(
        c.with_stroke(1e38_f32, 1e-10),
        MisoError::LimitNotRepresentable { .. },
        ["not representable"]
    );
}

#[test]
fn miso_controller_new_rejects_actuator_count_outside_capacity() {
    rejects!(
        MisoController::<f64, 2, 4, 4, 0, 0>::new(
            &[chain(); 3],
            AfcBank::empty(),
            Injection::ControllerInput
        ),
        MisoError::ActuatorCount {
            actuators: 3,
            capacity: 2
        },
        ["1 to 2 actuators", "3 given"]
    );
    rejects!(
        MisoController::<f64, 2, 4, 4, 0, 0>::new(
            &[],
            AfcBank::empty(),
            Injection::ControllerInput
        ),
        MisoError::ActuatorCount { actuators: 0, .. },
        ["0 given"]
    );
}

#[test]
fn ch_params_reject_non_finite() {
    rejects!(
        check_ch_params(2.1e-2, f64::NAN, 4.29e-3),
        ChParamError::NonFinite { name: "beta", .. },
        ["beta", "not finite"]
    );
}

#[test]
fn ch_params_reject_alpha_not_positive() {
    rejects!(
        check_ch_params(-2.1e-2, 0.147, 4.29e-3),
        ChParamError::AlphaNotPositive { .. },
        ["alpha = -0.021", "alpha > 0"]
    );
}

#[test]
fn ch_params_reject_beta_not_positive() {
    rejects!(
        check_ch_params(2.1e-2, 0.0, 4.29e-3),
        ChParamError::BetaNotPositive { .. },
        ["beta = 0", "beta > 0"]
    );
}

#[test]
fn ch_params_reject_gamma_over_alpha_not_above_beta() {
    rejects!(
        check_ch_params(1.0, 1.0, 0.5),
        ChParamError::RatioNotAboveBeta { .. },
        ["gamma/alpha = 0.5", "> beta = 1"]
    );
}

#[test]
fn ch_params_reject_gamma_over_alpha_above_two_beta() {
    rejects!(
        ChCoefficients::from_ch(1.0, 1.0, 2.5),
        ChParamError::RatioAboveTwoBeta { .. },
        ["gamma/alpha = 2.5", "2 beta"]
    );
}

/// The host-coefficient constructor `ChCoefficients::new(a, b, c)`: the same rules in the form
/// of eq. (4) (`β = c − b`, `γ/α = c`), each named.
#[test]
fn ch_coefficients_new_rejects_reformulated_constraint_violation() {
    rejects!(
        ChCoefficients::new(2.1e-2, f64::INFINITY, 0.2),
        ChParamError::NonFinite { name: "b", .. },
        ["b = inf", "not finite"]
    );
    rejects!(
        ChCoefficients::new(0.0, 0.05, 0.2),
        ChParamError::AlphaNotPositive { .. },
        ["alpha = 0", "alpha > 0"]
    );
    rejects!(
        ChCoefficients::new(2.1e-2, 0.25, 0.25),
        ChParamError::BetaNotPositive { .. },
        ["beta = 0", "beta > 0"]
    );
    rejects!(
        ChCoefficients::new(2.1e-2, -0.25, 0.25),
        ChParamError::RatioNotAboveBeta { .. },
        ["gamma/alpha = 0.25", "> beta = 0.5"]
    );
    rejects!(
        ChCoefficients::new(2.1e-2, 0.15, 0.2),
        ChParamError::RatioAboveTwoBeta { .. },
        ["gamma/alpha = 0.2", "2 beta"]
    );
}

#[test]
fn ptos_new_rejects_non_positive_or_non_finite_parameter() {
    rejects!(
        Ptos::new(0.0024, -2.2e-5, 1.5e7, 1.0),
        PtosError::NotPositive { what: "h2", .. },
        ["h2", "-0.000022", "> 0"]
    );
    rejects!(
        Ptos::new(0.0024, 2.2e-5, f64::INFINITY, 1.0),
        PtosError::NotPositive { what: "k1", .. },
        ["k1", "finite and > 0"]
    );
}

#[test]
fn ptos_new_rejects_constant_not_representable() {
    rejects!(
        Ptos::new(1e30_f32, 1e-30, 1e30, 1e30),
        PtosError::NotRepresentable { .. },
        ["not finite"]
    );
}

#[test]
fn playback_new_rejects_empty_table() {
    rejects!(
        Playback::<f64, 4>::new(&[]),
        PlaybackError::Empty,
        ["empty"]
    );
}

#[test]
fn playback_new_rejects_table_longer_than_capacity() {
    rejects!(
        Playback::<f64, 2>::new(&[1.0, 2.0, 3.0]),
        PlaybackError::TooLong {
            len: 3,
            capacity: 2
        },
        ["3", "2"]
    );
}

#[test]
fn playback_load_rejects_non_finite_sample_and_keeps_old_table() {
    let mut p = Playback::<f64, 4>::new(&[1.0]).unwrap();
    rejects!(
        p.load(&[0.0, f64::NAN]),
        PlaybackError::NonFinite { index: 1 },
        ["1"]
    );
    assert_eq!(p.len(), 1);
}

fn period(m: u32) -> NonZeroU32 {
    NonZeroU32::new(m).unwrap()
}

#[test]
fn walk_phase_new_rejects_step_zero_or_at_nyquist() {
    for step in [0, 100, 150] {
        rejects!(
            WalkPhase::new(step, period(200), 1e-3_f32, true),
            AfcError::HarmonicOutOfRange { .. },
            [
                &format!("harmonic {step}"),
                "200-sample",
                "0 < 2·harmonic < period"
            ]
        );
    }
}

#[test]
fn walk_plan_new_rejects_runs_that_do_not_fit() {
    let phase = WalkPhase::new(1, period(200), 1e-3_f32, true).unwrap();
    let run = |bank, start, len| WalkSegment::new(bank, start, len, 0);
    rejects!(
        WalkPlan::<f32, 6>::new(&[], 2, phase),
        AfcError::InvalidWalk { index: 0, .. },
        ["walk run 0", "1 to MAX_WALK_SEGMENTS = 4 runs"]
    );
    rejects!(
        WalkPlan::<f32, 6>::new(&[run(0, 0, 1); 5], 2, phase),
        AfcError::InvalidWalk { index: 5, .. },
        ["walk run 5", "4 runs"]
    );
    rejects!(
        WalkPlan::<f32, 6>::new(&[run(0, 0, 2), run(1, 0, 0)], 2, phase),
        AfcError::InvalidWalk { index: 1, .. },
        ["walk run 1", "no channel"]
    );
    rejects!(
        WalkPlan::<f32, 6>::new(&[run(2, 0, 1)], 2, phase),
        AfcError::InvalidWalk { index: 0, .. },
        ["walk run 0", "beyond the walk's banks"]
    );
    rejects!(
        WalkPlan::<f32, 6>::new(&[run(0, 0, 5), run(1, 4, 3)], 2, phase),
        AfcError::InvalidWalk { index: 1, .. },
        ["walk run 1", "beyond its bank's channel slots"]
    );
}
