//! Per-tick cost of the hysteresis paper's on-line blocks and the DCF paper's run-time
//! controller, `f32` and `f64`:
//! - `rls3`: the 3-parameter RLS update (`hysteresis::Rls<F, 3>`, Appendix A);
//! - `regressor`: the regressor filters `(z̄, φ̄)` of eqs. (18)–(20) (`FilteredRegressor`);
//! - `hysteresis_tick`: the combined on-line tick `hysteresis::AdaptiveCompensator` — regressor
//!   filters + RLS + `propose` of the new `(α, β, γ)` every `DEFAULT_PROPOSE_EVERY` ticks +
//!   compensator (eqs. (14)/(17)) (parameters of the afc-core doctests, the paper's 2.5 kHz
//!   regressor cut-off at 50 kHz); `hysteresis_tick_with_propose` the same proposing every tick
//!   (the tick in which `propose` runs);
//! - `dcf_tick`: `dcf::DsaController` from `TwoDofDesign::paper().runtime_coefficients(2e-4)`.
//!
//! One iteration runs [`common::BLOCK`] ticks (time / `BLOCK` = ns per tick).

mod common;

use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use common::{f, input, BLOCK};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dcf::design::TwoDofDesign;
use dcf::{DsaController, DsaState};
use hysteresis::{
    AdaptiveCompensator, FilteredRegressor, FilteredRegressorState, Identifier, Rls, RlsConfig,
    DEFAULT_PROPOSE_EVERY,
};
use num_traits::FloatConst;
use std::hint::black_box;

fn bench<F: afc_core::Sample + FloatConst + 'static>(c: &mut Criterion, name: &str) {
    let x: Vec<F> = input();
    let theta0 = [f(2.10e-2), f(1.47e-1), f(4.29e-3)];
    let cfg = RlsConfig {
        lambda: f(0.1),
        r0: f(10.0),
        dt: f(2e-5),
    };
    let rls = Rls::new(theta0, [F::one(); 3], cfg).expect("RLS");
    let filt = FilteredRegressor::new(f(2500.0), f(2e-5)).expect("regressor");
    let k = ChCoefficients::from_ch(theta0[0], theta0[1], theta0[2]).expect("CH set");
    let (half, scale) = (f::<F>(0.5), f::<F>(0.9));
    let mut g = c.benchmark_group(format!("hysteresis_dcf_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    g.bench_function(BenchmarkId::new("nanoservo", "rls3"), |b| {
        let mut st = rls.initial_state();
        b.iter(|| {
            for &v in &x {
                black_box(rls.process(&mut st, ([v, half * v, v * v], black_box(v * scale))));
            }
        })
    });
    g.bench_function(BenchmarkId::new("nanoservo", "regressor"), |b| {
        let mut st = FilteredRegressorState::default();
        b.iter(|| {
            for &v in &x {
                black_box(filt.process(&mut st, (black_box(v), v * scale)));
            }
        })
    });
    for (name, every) in [
        ("hysteresis_tick", DEFAULT_PROPOSE_EVERY),
        ("hysteresis_tick_with_propose", 1),
    ] {
        let comp = HysteresisCompensator::new(k);
        let ad = AdaptiveCompensator::new(comp, Identifier::new(filt, rls), every).expect("k");
        g.bench_function(BenchmarkId::new("nanoservo", name), |b| {
            let mut st = ad.initial_state(F::zero());
            b.iter(|| {
                for &v in &x {
                    black_box(ad.process(&mut st, (black_box(v), v * scale)));
                }
            })
        });
    }
    let raw = TwoDofDesign::paper()
        .and_then(|d| d.runtime_coefficients(2e-4))
        .expect("DCF design");
    let ctl = DsaController::<F>::new(&raw, f(15.0), f(20.0)).expect("DCF run time");
    let target = f::<F>(20.0);
    g.bench_function(BenchmarkId::new("nanoservo", "dcf_tick"), |b| {
        let mut st = DsaState::<F>::default();
        b.iter(|| {
            for &v in &x {
                black_box(ctl.process(&mut st, (target, black_box(target + v))));
            }
        })
    });
    g.finish();
}

fn hysteresis_dcf(c: &mut Criterion) {
    bench::<f32>(c, "f32");
    bench::<f64>(c, "f64");
}

criterion_group!(benches, hysteresis_dcf);
criterion_main!(benches);
