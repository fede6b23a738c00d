//! Item 1 of the reliability issue, `ilc` rows of the construction-time validation table
//! (`docs/validation.md`): one test per row, named after the row.
#![allow(clippy::unwrap_used)]

use afc_core::playback::Playback;
use afc_core::{Fir, Iir};
use ilc::design::dfdc::{etfe, windowed_fir};
use ilc::design::prbs::mls;
use ilc::design::DesignError;
use ilc::{CoupledLoop, CoupledLoopError, DecouplerError, DecouplerForm, FirDecoupler};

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

#[test]
fn fir_decoupler_rejects_non_finite_tap() {
    rejects!(
        FirDecoupler::<f64, 3, 0>::causal([0.0, f64::NAN, 0.0]),
        DecouplerError::NonFiniteTap { index: 1 },
        ["h[1]", "not finite"]
    );
}

#[test]
fn fir_decoupler_period_preview_rejects_period_not_above_half_window() {
    rejects!(
        FirDecoupler::<f64, 6, 16>::period_preview([0.0; 6], 3),
        DecouplerError::PeriodTooShort { period: 3, min: 4 },
        ["period 3", ">= 4"]
    );
}

#[test]
fn fir_decoupler_with_delay_rejects_delay_above_capacity() {
    rejects!(
        FirDecoupler::<f64, 2, 8>::with_delay([0.0; 2], 9),
        DecouplerError::DelayTooLong {
            delay: 9,
            capacity: 8
        },
        ["9", "L = 8"]
    );
}

/// A coupled loop of 6 taps, ring capacity 16, with feed-forward tables of `x`, `y` samples.
fn coupled(form: DecouplerForm, x: usize, y: usize) -> Result<(), CoupledLoopError> {
    let k = Iir::<f64, 2>::from_sections(1.0, &[]).unwrap();
    let d = Fir::new([0.0; 6]).unwrap();
    let t = |n: usize| Playback::<f64, 32>::new(&vec![0.0; n]).unwrap();
    CoupledLoop::<f64, 6, 16, 32>::new([k, k], [d, d], form, [t(x), t(y)]).map(|_| ())
}

#[test]
fn coupled_loop_new_rejects_feedforward_periods_that_differ() {
    rejects!(
        coupled(DecouplerForm::Causal, 10, 12),
        CoupledLoopError::PeriodMismatch { x: 10, y: 12 },
        ["x 10", "y 12", "same length"]
    );
}

#[test]
fn coupled_loop_period_preview_rejects_period_not_above_half_window() {
    rejects!(
        coupled(DecouplerForm::PeriodPreview, 3, 3),
        CoupledLoopError::Decoupler(DecouplerError::PeriodTooShort { period: 3, min: 4 }),
        ["period 3", ">= 4"]
    );
}

#[test]
fn coupled_loop_period_preview_rejects_delay_above_capacity() {
    rejects!(
        coupled(DecouplerForm::PeriodPreview, 20, 20),
        CoupledLoopError::Decoupler(DecouplerError::DelayTooLong {
            delay: 17,
            capacity: 16
        }),
        ["17", "L = 16"]
    );
}

#[test]
fn coupled_loop_set_feedforward_rejects_another_period() {
    let k = Iir::<f64, 2>::from_sections(1.0, &[]).unwrap();
    let d = Fir::new([0.0; 2]).unwrap();
    let t = |n: usize| Playback::<f64, 8>::new(&vec![0.0; n]).unwrap();
    let mut lp =
        CoupledLoop::<f64, 2, 0, 8>::new([k, k], [d, d], DecouplerForm::Causal, [t(5), t(5)])
            .unwrap();
    rejects!(
        lp.set_feedforward([t(6), t(6)]),
        CoupledLoopError::PeriodChanged {
            period: 5,
            x: 6,
            y: 6
        },
        ["period is 5", "x 6", "y 6"]
    );
}

#[test]
fn etfe_rejects_mismatched_lengths() {
    rejects!(
        etfe(&[0.0; 8], &[0.0; 6]),
        DesignError::LengthMismatch { .. },
        ["8", "6"]
    );
}

#[test]
fn windowed_fir_rejects_dft_shorter_than_window() {
    let d = vec![num_complex::Complex::new(1.0, 0.0); 4];
    rejects!(
        windowed_fir::<8>(&d),
        DesignError::TooShort { .. },
        ["4", "8"]
    );
}

#[test]
fn mls_rejects_unsupported_register_length() {
    rejects!(mls(1, 1.0), DesignError::InvalidParameter { .. }, ["1"]);
}
