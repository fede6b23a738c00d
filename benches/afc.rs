//! Per-tick cost of the AFC run-time blocks, `f32` and `f64`: one AFC channel (eqs. (12)–(13)
//! of the AFC-DISO paper, Table 5's first channel), the 11-channel bank of Table 5, the
//! 3rd-order main controller `C_mup` (eq. (6), run as `afc_core::Iir` sections), the 60-tap FIR
//! (the decoupler/playback length of the MIIC paper), the hysteresis compensator (eqs. (14)/(17)
//! of the hysteresis paper, its doctest parameters) and the PTOS law (DCF paper, Section III-C).
//!
//! One benchmark iteration runs [`BLOCK`] ticks on a deterministic excitation; the throughput
//! is `BLOCK` elements, so criterion's time / `BLOCK` is ns per tick.

use afc_core::afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState};
use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use afc_core::ptos::Ptos;
use afc_core::{Fir, FirState, Iir, IirState};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use diso_plant::presets::afc_diso as preset;
use num_traits::Float;
use std::hint::black_box;

/// Ticks per benchmark iteration.
const BLOCK: usize = 1024;

/// Deterministic excitation: a linear congruential sequence in [-1, 1).
fn input<F: Float>() -> Vec<F> {
    let mut s: u32 = 0x1234_5678;
    (0..BLOCK)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            F::from(f64::from(s >> 8) / f64::from(1u32 << 23) - 1.0).unwrap_or_else(F::zero)
        })
        .collect()
}

fn f<F: Float>(v: f64) -> F {
    F::from(v).expect("representable")
}

fn table5<F: Float>() -> AfcBank<F, 11> {
    AfcBank::new(preset::TABLE5.map(|(h, deg)| {
        AfcChannel::from_period(h, 200, f(preset::LAMBDA_TABLE5), f(deg.to_radians()))
            .expect("Table 5 channel")
    }))
}

fn bench<F: Float + 'static>(c: &mut Criterion, name: &str) {
    let x: Vec<F> = input();
    let bank = table5::<F>();
    let ch = bank.channels()[0];
    let mut g = c.benchmark_group(format!("afc_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    g.bench_function(BenchmarkId::new("nanoservo", "channel"), |b| {
        let mut st = AfcChannelState::<F>::new();
        b.iter(|| {
            for &v in &x {
                black_box(ch.tick(&mut st, black_box(v)));
            }
        })
    });
    g.bench_function(BenchmarkId::new("nanoservo", "bank11"), |b| {
        let mut st = AfcBankState::<F, 11>::new();
        b.iter(|| {
            for &v in &x {
                black_box(bank.tick(&mut st, black_box(v)));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("blocks_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    let cm = Iir::<F, 4>::new(&preset::C_MUP_NUM, &preset::C_MUP_DEN).expect("eq. (6)");
    g.bench_function(BenchmarkId::new("nanoservo", "c_m3"), |b| {
        let mut st = IirState::<F, 4>::default();
        b.iter(|| {
            for &v in &x {
                black_box(cm.process(&mut st, black_box(v)));
            }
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
            let mut comp = HysteresisCompensator::new(k, F::zero());
            b.iter(|| {
                for &v in &x {
                    black_box(comp.tick(black_box(v)));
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
                black_box(p.output(black_box(v * e_scale), v_prev));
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
