//! `ChCoefficients::from_ch(α, β, γ)` and the compensator on arbitrary values and references,
//! with arbitrary proposals between ticks: never panics; output finite, `ŵ_h` within bound.
#![no_main]
use afc_core::hysteresis_compensator::{
    ChCoefficients, HysteresisCompensator, HysteresisCompensatorState,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|x: ([f64; 3], Vec<(f64, [f64; 3])>)| {
    let (p, ticks) = x;
    let Ok(k) = ChCoefficients::from_ch(p[0], p[1], p[2]) else {
        return;
    };
    let mut c = HysteresisCompensator::new(k);
    let mut s = HysteresisCompensatorState::new(0.0);
    for (r, prop) in ticks.into_iter().take(256) {
        c.propose(&mut s, prop[0], prop[1], prop[2]);
        let u = c.process(&mut s, r);
        assert!(u.is_finite());
        assert!(s.w_h().abs() <= c.coefficients().w_h_bound());
    }
});
