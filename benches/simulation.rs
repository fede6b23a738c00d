//! Simulation throughput: closed-loop ticks per second of the AFC-DISO loop (previous scheme,
//! Table 5, nominal ZOH plants, 10 Hz ±5 µm square wave) on one host core.
//!
//! - `f64`: the reproduction's `afc_core::miso::MisoController<f64>` (from [`common`]) with
//!   the two `diso_plant::ModalZohPlant<f64>`, the loop order of `sim_harness::sim::simulate`
//!   (y from the state, controller tick, plant update), nothing recorded;
//! - `f64_simulator_run_with_trace`: what `nanoservo run` and `reproduce afc-diso` run, the
//!   simulator's controller type (`SimController<f64>`) in `ControllerLoop` through
//!   `sim::simulate`, the trace recorded;
//! - `f32_firmware_loop`: the firmware example's shared `no_std` loop
//!   (`firmware/cortex-m4/src/closed_loop.rs`, including its DFT over the last second), i.e.
//!   exactly what runs on the Cortex-M4F.
//!
//! One iteration is [`N_TICKS`] ticks from rest; throughput `N_TICKS` elements (criterion's
//! elements/s is ticks/s).

mod common;

#[path = "../firmware/cortex-m4/src/closed_loop.rs"]
#[allow(dead_code, clippy::all)]
mod closed_loop;
#[path = "../firmware/cortex-m4/host/coefficients.rs"]
#[allow(dead_code)]
mod coefficients;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use diso_plant::presets::afc_diso as preset;
use diso_plant::ModalZohPlant;
use papers::afc_diso::closed_loop as reproduction;
use std::hint::black_box;

/// Ticks per iteration: 4 s at 2 kHz.
const N_TICKS: u32 = 8000;

fn simulation(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_afc_diso");
    g.throughput(Throughput::Elements(u64::from(N_TICKS)));
    g.sample_size(20);

    let ctl = common::previous::<f64>();
    let lp = ModalZohPlant::<f64>::new(&preset::lower_piezo(), preset::TS).expect("Table 1");
    let up = ModalZohPlant::<f64>::new(&preset::upper_piezo(), preset::TS).expect("Table 2");
    g.bench_function(BenchmarkId::new("nanoservo", "f64_previous"), |b| {
        b.iter(|| {
            let (mut st, mut xl, mut xu) = (ctl.new_state(), lp.zero_state(), up.zero_state());
            let mut acc = 0.0;
            for k in 0..N_TICKS {
                let y = lp.output(&xl) + up.output(&xu);
                let r = if k % 200 < 100 { 5.0 } else { -5.0 };
                let e = r - y;
                let [u_lp, u_up] = ctl.process(&mut st, e).commands;
                lp.step(&mut xl, u_lp);
                up.step(&mut xu, u_up);
                acc += e * e;
            }
            black_box(acc)
        })
    });

    // What `nanoservo run` / `reproduce afc-diso` run: the simulator's controller type
    // (`SimController<f64>`, capacities for any scenario file, unused sections as identity),
    // `ControllerLoop` and `sim::simulate` with the trace recorded.
    let setup = papers::afc_diso::setup::Setup::paper().expect("scenarios/afc_diso.toml");
    let sim_ctl = setup
        .controller(reproduction::Scheme::Previous)
        .expect("previous");
    g.bench_function(
        BenchmarkId::new("nanoservo", "f64_simulator_run_with_trace"),
        |b| {
            b.iter(|| {
                let (tr, sat) = setup
                    .run_with(sim_ctl.clone(), 0.0, N_TICKS as usize, |k, r| {
                        r[0] = reproduction::square_wave(k)
                    })
                    .expect("run");
                black_box((tr.e[0].len(), sat))
            })
        },
    );

    let coeffs = coefficients::loop_coefficients().expect("coefficients");
    let ctl32 = closed_loop::controller(&coeffs).expect("f32 controller");
    g.bench_function(BenchmarkId::new("nanoservo", "f32_firmware_loop"), |b| {
        b.iter(|| black_box(closed_loop::run(&coeffs, &ctl32, N_TICKS)))
    });
    g.finish();
}

criterion_group!(benches, simulation);
criterion_main!(benches);
