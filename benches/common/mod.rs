//! Shared by the benches: the deterministic excitation and the AFC-DISO controllers of the
//! reproduction — the `f64` design `nanoservo run scenarios/afc_diso.toml` simulates
//! (`papers::afc_diso::closed_loop::controller`), cast to float `F` at the
//! firmware's fixed capacities (2 actuators, 2 controller sections, 4 notches, the banks'
//! lengths), i.e. the `afc_core::miso::MisoController` the Cortex-M4F firmware links.
#![allow(dead_code)]

use afc_core::miso::MisoController;
use papers::afc_diso::closed_loop::{controller, Scheme};

/// Ticks per benchmark iteration.
pub const BLOCK: usize = 1024;

/// Deterministic excitation: a linear congruential sequence in [-1, 1).
pub fn input<F: afc_core::Sample>() -> Vec<F> {
    let mut s: u32 = 0x1234_5678;
    (0..BLOCK)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            F::from(f64::from(s >> 8) / f64::from(1u32 << 23) - 1.0).unwrap_or_else(F::zero)
        })
        .collect()
}

/// `v` in `F`.
pub fn f<F: afc_core::Sample>(v: f64) -> F {
    F::from(v).expect("representable")
}

/// The controller of `scheme` at capacities `B` (each actuator's bank) and `S` (shared bank).
fn scheme<F: afc_core::Sample, const B: usize, const S: usize>(
    scheme: Scheme,
) -> MisoController<F, 2, 2, 4, B, S> {
    controller(scheme)
        .expect("the reproduction's controller")
        .cast()
        .expect("fits the firmware's capacities")
}

/// Previous scheme: Table 5, 11 shared channels at the controller input.
pub fn previous<F: afc_core::Sample>() -> MisoController<F, 2, 2, 4, 0, 11> {
    scheme(Scheme::Previous)
}

/// Proposed scheme: Table 6, 6 (lower) and 5 (upper) channels before the notches.
pub fn proposed<F: afc_core::Sample>() -> MisoController<F, 2, 2, 4, 6, 0> {
    scheme(Scheme::Proposed)
}

/// No AFC (Section III of the AFC-DISO paper).
pub fn no_afc<F: afc_core::Sample>() -> MisoController<F, 2, 2, 4, 0, 0> {
    scheme(Scheme::None)
}
