//! Shared by the benches: the deterministic excitation and the AFC-DISO controller built from
//! `diso_plant::presets::afc_diso` exactly as sim-harness's
//! `scenarios::afc_diso::closed_loop::controller_with` builds it (C_mlp eq. (4), C_mup eq. (6)
//! read with `−0.33 z^-3`, matched-z notch cascades of Tables 3a/4a, stroke limits), in any float.
#![allow(dead_code)]

use afc_core::afc::{AfcBank, AfcChannel};
use afc_core::diso::{ActuatorChain, DisoController, Injection};
use afc_core::{Biquad, Iir, SosCascade};
use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso as preset;
use num_traits::Float;
use preset::{LOWER_STROKE_UM, UPPER_STROKE_UM};

/// Ticks per benchmark iteration.
pub const BLOCK: usize = 1024;

/// Deterministic excitation: a linear congruential sequence in [-1, 1).
pub fn input<F: Float>() -> Vec<F> {
    let mut s: u32 = 0x1234_5678;
    (0..BLOCK)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            F::from(f64::from(s >> 8) / f64::from(1u32 << 23) - 1.0).unwrap_or_else(F::zero)
        })
        .collect()
}

/// `v` in `F`.
pub fn f<F: Float>(v: f64) -> F {
    F::from(v).expect("representable")
}

fn chain<F: Float>(
    num: &[f64],
    den: &[f64],
    notches: &[(f64, f64, f64); 4],
    stroke: f64,
    dc_gain: f64,
) -> ActuatorChain<F> {
    let cm = Iir::<F, 4>::new(num, den).expect("C_m");
    let sections: [Biquad<F>; 4] = notches.map(|(f0, zn, zd)| {
        matched_notch(1.0 / preset::TS, f0, zn, zd)
            .expect("Tables 3a/4a")
            .cast()
            .expect("representable")
    });
    let n = SosCascade::new(F::one(), sections).expect("cascade");
    ActuatorChain::with_stroke(cm, n, f(stroke), f(dc_gain)).expect("stroke")
}

/// The lower and upper chains.
pub fn chains<F: Float>() -> (ActuatorChain<F>, ActuatorChain<F>) {
    (
        chain::<F>(
            &preset::C_MLP_NUM,
            &preset::C_MLP_DEN,
            &preset::LOWER_NOTCHES_TABLE3A,
            LOWER_STROKE_UM,
            preset::lower_piezo().dc_gain(),
        ),
        chain::<F>(
            &preset::C_MUP_NUM,
            &preset::C_MUP_DEN,
            &preset::UPPER_NOTCHES_TABLE4A,
            UPPER_STROKE_UM,
            preset::upper_piezo().dc_gain(),
        ),
    )
}

/// A bank at 2 kHz / 200-sample period from a `(harmonic, θ°)` table.
pub fn bank<F: Float, const N: usize>(t: &[(u32, f64); N], lambda: f64) -> AfcBank<F, N> {
    AfcBank::new(t.map(|(h, deg)| {
        AfcChannel::from_period(h, 200, f(lambda), f(deg.to_radians())).expect("channel")
    }))
}

/// Previous scheme, Table 5.
pub fn previous<F: Float>() -> DisoController<F, 11, 0, 0> {
    let (lower, upper) = chains();
    DisoController::previous(lower, upper, bank(&preset::TABLE5, preset::LAMBDA_TABLE5))
        .expect("previous")
}

/// Proposed scheme, Table 6, before the notches.
pub fn proposed<F: Float>() -> DisoController<F, 0, 6, 5> {
    let (lower, upper) = chains();
    DisoController::proposed(
        lower,
        upper,
        bank(&preset::TABLE6_LOWER, preset::LAMBDA_TABLE6_LOWER),
        bank(&preset::TABLE6_UPPER, preset::LAMBDA_TABLE6_UPPER),
        Injection::BeforeNotch,
    )
    .expect("proposed")
}
