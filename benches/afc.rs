//! Per-tick cost of the AFC run-time blocks, `f32` and `f64`: one AFC channel (eqs. (12)–(13)
//! of the AFC-DISO paper, Table 5's first channel), the 11-channel bank of Table 5, the
//! 3rd-order main controller `C_mup` (eq. (6), run as `afc_core::Iir` sections), the 60-tap FIR
//! (the decoupler/playback length of the MIIC paper), the hysteresis compensator (eqs. (14)/(17)
//! of the hysteresis paper, its doctest parameters) and the PTOS law (DCF paper, Section III-C).
//!
//! One benchmark iteration runs [`BLOCK`] ticks on a deterministic excitation; the throughput
//! is `BLOCK` elements, so criterion's time / `BLOCK` is ns per tick.

mod common;

use afc_core::afc::{AfcBankState, AfcChannelState};
use afc_core::hysteresis_compensator::{
    ChCoefficients, HysteresisCompensator, HysteresisCompensatorState,
};
use afc_core::ptos::Ptos;
use afc_core::{Fir, FirState, IirState};
use common::{f, input, previous, BLOCK};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

fn bench<F: afc_core::Sample + 'static>(c: &mut Criterion, name: &str) {
    let x: Vec<F> = input();
    let ctl = previous::<F>();
    let bank = *ctl.shared_bank();
    let ch = bank.channel(0).expect("Table 5 has 11 channels");
    let mut g = c.benchmark_group(format!("afc_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    g.bench_function(BenchmarkId::new("nanoservo", "channel"), |b| {
        let mut st = AfcChannelState::<F>::new();
        b.iter(|| {
            for &v in &x {
                black_box(ch.process(&mut st, black_box(v)));
            }
        })
    });
    g.bench_function(BenchmarkId::new("nanoservo", "bank11"), |b| {
        let mut st = AfcBankState::<F, 11>::new();
        b.iter(|| {
            for &v in &x {
                black_box(bank.process(&mut st, black_box(v)));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("blocks_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    let cm = *ctl.chains()[1].controller();
    // From rest every iteration, like the filter benches: a state kept across millions of
    // iterations of the same input block drifted, and the tick took 2.5× as long.
    g.bench_function(BenchmarkId::new("nanoservo", "c_m3"), |b| {
        b.iter(|| {
            let mut st = IirState::<F, 2>::default();
            for &v in &x {
                black_box(cm.process(&mut st, black_box(v)));
            }
            st
        })
    });
    let taps: [F; 60] = core::array::from_fn(|i| f(1.0 / (1.0 + i as f64)));
    let fir = Fir::new(taps).expect("finite taps");
    g.bench_function(BenchmarkId::new("nanoservo", "fir60"), |b| {
        let mut st = FirState::<F, 60>::default();
        b.iter(|| {
            for &v in &x {
                black_box(fir.process(&mut st, black_box(v)));
            }
        })
    });
    let k = ChCoefficients::from_ch(f(2.10e-2), f(1.47e-1), f(4.29e-3)).expect("valid CH set");
    g.bench_function(
        BenchmarkId::new("nanoservo", "hysteresis_compensator"),
        |b| {
            let comp = HysteresisCompensator::new(k);
            let mut st = HysteresisCompensatorState::new(F::zero());
            b.iter(|| {
                for &v in &x {
                    black_box(comp.process(&mut st, black_box(v)));
                }
            })
        },
    );
    let p = Ptos::new(f(0.0024), f(2.2e-5), f(1.5e7), F::one()).expect("DCF Section III-C");
    let (e_scale, v_scale) = (f::<F>(1000.0), f::<F>(100.0));
    g.bench_function(BenchmarkId::new("nanoservo", "ptos"), |b| {
        b.iter(|| {
            let mut v_prev = F::zero();
            for &v in &x {
                black_box(p.process(&mut (), (black_box(v * e_scale), v_prev)));
                v_prev = v * v_scale;
            }
        })
    });
    g.finish();
}

fn afc(c: &mut Criterion) {
    bench::<f32>(c, "f32");
    bench::<f64>(c, "f64");
}

criterion_group!(benches, afc);
criterion_main!(benches);
