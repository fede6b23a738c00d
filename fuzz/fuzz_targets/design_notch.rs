//! `matched_notch(fs, f0, ζn, ζd)` on arbitrary values: never panics; an accepted notch has
//! finite coefficients and stable poles.
#![no_main]
use diso_plant::notch::matched_notch;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|v: [f64; 4]| {
    if let Ok(n) = matched_notch(v[0], v[1], v[2], v[3]) {
        assert!(n.b().iter().chain(n.a().iter()).all(|c| c.is_finite()));
        assert!(n.max_pole_magnitude() < 1.0);
    }
});
