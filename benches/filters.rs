//! Per-sample cost of the biquad and the 4-section notch cascade, `f32` and `f64`, with the
//! `biquad` (0.6) and `idsp` (0.23) crates in the same group on identical coefficients.
//!
//! Each benchmark filters one block of [`BLOCK`] samples; criterion's throughput is set to
//! `BLOCK` elements, so the report's "time" divided by `BLOCK` is the cost per sample
//! (criterion also prints elements/s). Coefficients: Table 3b of the AFC-DISO paper (the four
//! lower-piezo notches, matched-z at Ts = 0.5 ms), the first section for the single biquad.
//!
//! Every contender starts each block from a fresh state held in a local of the timed
//! closure (and returns it), so the compiler may keep the state in registers for all three
//! alike; the cost of that initialization is a few stores per 1024 samples.

use afc_core::biquad::Df2tState;
use afc_core::sos::{SosCascade, SosState};
use afc_core::Biquad;
use biquad::Biquad as _;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dsp_process::SplitProcess;
use std::hint::black_box;

/// Samples per benchmark iteration.
const BLOCK: usize = 1024;

/// Table 3b rows `[b0, b1, b2, a1, a2]` (papers' convention: a1, a2 added).
const NOTCHES: [[f64; 5]; 4] = [
    [0.878, -1.64, 0.866, -1.65, 0.755],
    [0.595, -0.404, 0.566, -0.539, 0.297],
    [0.544, -0.110, 0.513, -0.284, 0.231],
    [0.718, -1.07, 0.707, -1.13, 0.486],
];

/// Deterministic excitation: a linear congruential sequence in [-1, 1).
fn input<F: num_traits::Float>() -> Vec<F> {
    let mut s: u32 = 0x1234_5678;
    (0..BLOCK)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            F::from(f64::from(s >> 8) / f64::from(1u32 << 23) - 1.0).unwrap_or_else(F::zero)
        })
        .collect()
}

macro_rules! bench_float {
    ($c:expr, $t:ty) => {{
        let name = stringify!($t);
        let x: Vec<$t> = input();
        let ours: [Biquad<$t>; 4] = NOTCHES.map(|r| {
            Biquad::new(
                [r[0] as $t, r[1] as $t, r[2] as $t],
                [1.0, r[3] as $t, r[4] as $t],
            )
            .expect("table coefficients are finite")
        });
        let theirs: [biquad::Coefficients<$t>; 4] = NOTCHES.map(|r| biquad::Coefficients {
            b0: r[0] as $t,
            b1: r[1] as $t,
            b2: r[2] as $t,
            a1: r[3] as $t,
            a2: r[4] as $t,
        });
        // idsp stores the recurrence's signs: [b0, b1, b2, -a1, -a2].
        let idsp_bq: [idsp::iir::Biquad<$t>; 4] = NOTCHES.map(|r| idsp::iir::Biquad {
            ba: [r[0] as $t, r[1] as $t, r[2] as $t, -r[3] as $t, -r[4] as $t],
        });

        let mut g = $c.benchmark_group(format!("biquad_{name}"));
        g.throughput(Throughput::Elements(BLOCK as u64));
        g.bench_function(BenchmarkId::new("nanoservo", "df2t"), |b| {
            b.iter(|| {
                let mut st = Df2tState::default();
                for &v in &x {
                    black_box(ours[0].process(&mut st, black_box(v)));
                }
                st
            })
        });
        g.bench_function(BenchmarkId::new("biquad-0.6", "df2t"), |b| {
            b.iter(|| {
                let mut f = biquad::DirectForm2Transposed::<$t>::new(theirs[0]);
                for &v in &x {
                    black_box(f.run(black_box(v)));
                }
                f
            })
        });
        g.bench_function(BenchmarkId::new("idsp-0.23", "df2t"), |b| {
            b.iter(|| {
                let mut st = idsp::iir::DirectForm2Transposed::<$t>::default();
                for &v in &x {
                    black_box(idsp_bq[0].process(&mut st, black_box(v)));
                }
                st
            })
        });
        g.finish();

        let mut g = $c.benchmark_group(format!("notch_cascade4_{name}"));
        g.throughput(Throughput::Elements(BLOCK as u64));
        let cascade = SosCascade::new(1.0, ours).expect("finite gain");
        g.bench_function(BenchmarkId::new("nanoservo", "sos4"), |b| {
            b.iter(|| {
                let mut st = SosState::<$t, 4>::default();
                for &v in &x {
                    black_box(cascade.process(&mut st, black_box(v)));
                }
                st
            })
        });
        g.bench_function(BenchmarkId::new("biquad-0.6", "df2t x4"), |b| {
            b.iter(|| {
                let mut fs = theirs.map(biquad::DirectForm2Transposed::<$t>::new);
                for &v in &x {
                    let y = fs.iter_mut().fold(black_box(v), |acc, f| f.run(acc));
                    black_box(y);
                }
                fs
            })
        });
        g.bench_function(BenchmarkId::new("idsp-0.23", "df2t x4"), |b| {
            b.iter(|| {
                let mut sts: [idsp::iir::DirectForm2Transposed<$t>; 4] = Default::default();
                for &v in &x {
                    let y = idsp_bq
                        .iter()
                        .zip(sts.iter_mut())
                        .fold(black_box(v), |acc, (f, s)| f.process(s, acc));
                    black_box(y);
                }
                sts
            })
        });
        g.finish();
    }};
}

fn filters(c: &mut Criterion) {
    bench_float!(c, f32);
    bench_float!(c, f64);
}

criterion_group!(benches, filters);
criterion_main!(benches);
