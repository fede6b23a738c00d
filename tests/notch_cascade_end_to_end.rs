//! End to end through the facade: design the AFC-DISO paper's four lower-piezo notches
//! (Table 3a) with the design-time crate, cast them to `f32` as firmware would, run them as a
//! run-time `SosCascade`, and check the time response against the designed frequency response.

use nanoservo::plant::notch::matched_notch;
use nanoservo::runtime::{FrequencyResponse, SosCascade, SosState};

use nanoservo::plant::presets::afc_diso::{LOWER_NOTCHES_TABLE3A as TABLE3A, TS};

/// Sample rate of the AFC-DISO paper, Hz.
const FS: f64 = 1.0 / TS;

fn cascade_f32() -> SosCascade<f32, 4> {
    let sections = TABLE3A.map(|(f0, zn, zd)| {
        matched_notch(FS, f0, zn, zd)
            .expect("Table 3a is a valid notch")
            .cast::<f32>()
            .expect("coefficients fit in f32")
    });
    SosCascade::new(1.0, sections).expect("unit gain")
}

/// Steady-state amplitude of the cascade's response to a unit sine at `f_hz`, measured by
/// correlating the last 2000 samples (an integer number of periods for the test
/// frequencies) after 8000 samples of settling (the slowest pole, |p| ≈ 0.87, has decayed
/// by 0.87^8000 ≈ 0).
fn measured_gain(c: &SosCascade<f32, 4>, f_hz: f64) -> f64 {
    let mut st = SosState::<f32, 4>::default();
    let w = std::f64::consts::TAU * f_hz / FS;
    let (mut i_acc, mut q_acc) = (0.0_f64, 0.0_f64);
    for k in 0..10_000_u32 {
        let phase = w * f64::from(k);
        let y = f64::from(c.process(&mut st, phase.sin() as f32));
        if k >= 8_000 {
            i_acc += y * phase.sin();
            q_acc += y * phase.cos();
        }
    }
    2.0 * (i_acc.hypot(q_acc)) / 2000.0
}

#[test]
fn f32_cascade_time_response_matches_designed_frequency_response() {
    let c = cascade_f32();
    // 10, 50, 100, 200, 300 Hz give whole periods in 2000 samples (1 s).
    for f in [10.0, 50.0, 100.0, 200.0, 300.0] {
        let designed = f64::from(c.freq_response_hz(f as f32, FS as f32).norm());
        let measured = measured_gain(&c, f);
        // f32 round-off over 10^4 samples of a well-damped cascade: ~1e-5 relative.
        assert!(
            (measured - designed).abs() <= 1e-4 * designed.max(1e-3),
            "{f} Hz: measured {measured}, designed {designed}"
        );
    }
}

#[test]
fn notch_cascade_has_unit_dc_gain_and_attenuates_each_centre_frequency() {
    let c = cascade_f32();
    let dc = c.freq_response(0.0).norm();
    assert!((dc - 1.0).abs() < 1e-5, "DC gain {dc}");
    for (f0, zn, zd) in TABLE3A {
        // Depth of one notch at its centre is ζ_num/ζ_den (continuous); the others only add
        // their gain at f0, which is ≤ 1 for these DC-normalized notches.
        let g = f64::from(c.freq_response_hz(f0 as f32, FS as f32).norm());
        assert!(
            g < 1.2 * zn / zd,
            "{f0} Hz: |N| = {g}, single-notch depth {}",
            zn / zd
        );
    }
}
