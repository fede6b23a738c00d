//! Per-tick cost of the whole AFC-DISO controller (`afc_core::miso::MisoController`: both
//! actuator chains `C_m → 4-section notch cascade → stroke limit`, the AFC banks,
//! anti-windup), `f32` and `f64`: the previous scheme (Table 5, 11 shared channels), the
//! proposed scheme (Table 6, 6 + 5 channels before the notches) and no AFC. Controllers from
//! [`common`]: the reproduction's design at the firmware's capacities.
//!
//! One iteration runs [`BLOCK`] ticks; throughput `BLOCK` elements (time / `BLOCK` = ns/tick).

mod common;

use common::{input, no_afc, previous, proposed, BLOCK};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

fn bench<F: afc_core::Sample + 'static>(c: &mut Criterion, name: &str) {
    let x: Vec<F> = input();
    let (previous, proposed) = (previous::<F>(), proposed::<F>());
    let none = no_afc::<F>();

    let mut g = c.benchmark_group(format!("afc_diso_tick_{name}"));
    g.throughput(Throughput::Elements(BLOCK as u64));
    g.bench_function(BenchmarkId::new("nanoservo", "previous_table5"), |b| {
        let mut st = previous.new_state();
        b.iter(|| {
            for &v in &x {
                black_box(previous.process(&mut st, black_box(v)));
            }
        })
    });
    g.bench_function(BenchmarkId::new("nanoservo", "proposed_table6"), |b| {
        let mut st = proposed.new_state();
        b.iter(|| {
            for &v in &x {
                black_box(proposed.process(&mut st, black_box(v)));
            }
        })
    });
    g.bench_function(BenchmarkId::new("nanoservo", "no_afc"), |b| {
        let mut st = none.new_state();
        b.iter(|| {
            for &v in &x {
                black_box(none.process(&mut st, black_box(v)));
            }
        })
    });
    g.finish();
}

fn diso(c: &mut Criterion) {
    bench::<f32>(c, "f32");
    bench::<f64>(c, "f64");
}

criterion_group!(benches, diso);
criterion_main!(benches);
