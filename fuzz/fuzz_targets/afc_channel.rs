//! `AfcChannel::new(f, fs, λ, θ)` plus `with_leakage`/`with_max_amplitude` on arbitrary
//! values, then ticks with arbitrary errors: never panics; `p`, `q`, `u` always finite.
#![no_main]
use afc_core::afc::{AfcChannel, AfcChannelState};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|x: ([f32; 6], Vec<f32>)| {
    let (p, es) = x;
    let Ok(mut ch) = AfcChannel::new(p[0], p[1], p[2], p[3]) else {
        return;
    };
    if let Ok(c) = ch.with_leakage(p[4]) {
        ch = c;
    }
    if let Ok(c) = ch.with_max_amplitude(p[5]) {
        ch = c;
    }
    let mut s = AfcChannelState::new();
    for e in es.into_iter().take(256) {
        let u = ch.tick(&mut s, e);
        assert!(u.is_finite() && s.p().is_finite() && s.q().is_finite());
    }
});
