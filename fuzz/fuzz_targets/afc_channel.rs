//! `AfcChannel::from_period(h, M, λ cos θ, λ sin θ)` plus leakage and an amplitude limit on
//! arbitrary values, then ticks with arbitrary errors: never panics; `p`, `q`, `u` always
//! finite.
#![no_main]
use afc_core::afc::{AfcChannel, AfcChannelState};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|x: (u32, u32, [f32; 4], Vec<f32>)| {
    let (h, m, p, es) = x;
    let Ok(mut ch) = AfcChannel::from_period(h, m, p[0], p[1]) else {
        return;
    };
    if let Ok(l) = ch.learning().with_leakage(p[2]) {
        ch = ch.with_learning(l);
    }
    if let Ok(l) = ch.learning().with_max_amplitude(p[3]) {
        ch = ch.with_learning(l);
    }
    let mut s = AfcChannelState::new();
    for e in es.into_iter().take(256) {
        let u = ch.process(&mut s, e);
        assert!(u.is_finite() && s.p().is_finite() && s.q().is_finite());
    }
});
