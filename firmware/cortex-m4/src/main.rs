//! nanoservo on a Cortex-M4F (QEMU `mps2-an386`, `-icount shift=0`):
//! 1. the AFC-DISO closed loop (previous scheme, Table 5) in `f32` for [`N_TICKS`] ticks
//!    against the ZOH plants compiled in; prints the error harmonics and compares them with the
//!    host's `f32` run of the same code (`build.rs`), exit code 1 on mismatch;
//! 2. `instr_per_tick NAME COUNT` of every run-time block, and of its peers (CMSIS-DSP,
//!    idsp: [`peers`], checked against ours first, exit code 1 on mismatch), and
//!    `instr_per_sample_block64 NAME COUNT` for 64-sample blocks;
//! 3. `size_of NAME BYTES` of each controller struct;
//! 4. `kernel_check NAME …`: the assembly kernels `afc-core` runs on this core against its
//!    portable Rust, bit for bit ([`kernel_check`]), exit code 1 on mismatch.
//!
//! Started with the semihosting argument `nanoservo-trace` it is the trace run of
//! `cycles.py` instead ([`trace`]).
//!
//! # Instruction counting
//! Under `-icount shift=0` QEMU advances virtual time by 1 ns per instruction, and the AN386
//! SysTick counts its 25 MHz clock, so one SysTick count is 40 instructions (checked at start
//! up against a block of 4000 `nop`s, `calibration` line). Each block is called [`ITERS`] times
//! through an `#[inline(never)]` function with its coefficients behind `black_box` (as an ISR
//! would call it), and the same loop around an empty `#[inline(never)]` call is subtracted.
//! QEMU counts instructions, not cycles (no pipeline, flash wait states or FPU latencies):
//! `cycles.py` estimates cycles from a trace run of the same binary ([`trace`]).

#![no_std]
#![no_main]

mod c_module;
mod closed_loop;
mod cmsis;
mod generated;
mod kernel_check;
mod peers;
mod trace;

use closed_loop::{LoopCoefficients, LoopResult};
use core::hint::black_box;
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

use generated::{
    COEFFS, DCF_RAW, EXPECTED, EXPECTED_PROPOSED, MIIC_C_SECTIONS, N_TICKS, PROPOSED_LOWER,
    PROPOSED_UPPER,
};

/// Calls per timed block.
const ITERS: u32 = 2000;
/// Instructions per SysTick count: 1 ns per instruction, 25 MHz SysTick clock.
const INSTR_PER_COUNT: u32 = 40;
/// SysTick is a 24-bit down-counter.
const SYST_MASK: u32 = 0x00FF_FFFF;

// The MCU must reproduce the host's harmonics **bit for bit**: both run the same `f32` code,
// IEEE-754 `+ − × ÷ √` round identically on the Cortex-M4F FPU and on x86-64 SSE (Rust never
// contracts to FMA), and no transcendental function runs in the loop any more (the AFC
// phasors are polynomials of an integer phase, the DFT kernel is the host's table, the
// magnitude a square root).

fn input(i: u32) -> f32 {
    // deterministic, non-trivial excitation in ±1 (µm): a Weyl sequence
    let v = i.wrapping_mul(0x9E37_79B9) >> 8;
    v as f32 / (1u32 << 23) as f32 - 1.0
}

/// SysTick counts of [`ITERS`] calls of `f` (the counting run) or the trace brackets around
/// [`trace::TRACE_ITERS`] calls (the trace run). `#[inline(never)]`: one function per `f`
/// (LLVM specializes it), so every loop is register-allocated alike, whatever surrounds the
/// call in [`benches`]; inlined, the loop's overhead varied by ±2 instructions with the
/// register pressure there and did not cancel against the empty call's.
#[inline(never)]
fn measure<C, S>(c: &C, s: &mut S, f: fn(&C, &mut S, f32) -> f32) -> u32 {
    if trace::enabled() {
        let (begin, end) = (trace::nanoservo_trace_begin, trace::nanoservo_trace_end);
        // `black_box`: a constant 16 would be unrolled and `input(i)` folded into constants.
        timed_loop(c, s, f, black_box(trace::TRACE_ITERS), begin, end)
    } else {
        timed_loop(c, s, f, ITERS, SYST::get_current, SYST::get_current)
    }
}

/// SysTick counts of `n` calls between the timing points `t0`, `t1` (after inlining:
/// `t0`/`t1` direct SysTick reads, or the trace brackets).
#[inline(always)]
fn timed_loop<C, S>(
    c: &C,
    s: &mut S,
    f: fn(&C, &mut S, f32) -> f32,
    n: u32,
    t0: fn() -> u32,
    t1: fn() -> u32,
) -> u32 {
    let t0 = t0();
    for i in 0..n {
        let x = black_box(input(i));
        black_box(f(black_box(c), s, x));
    }
    let t1 = t1();
    t0.wrapping_sub(t1) & SYST_MASK
}

#[inline(never)]
fn empty(_c: &(), _s: &mut (), x: f32) -> f32 {
    black_box(x)
}

fn report(name: &str, counts: u32, empty_counts: u32) {
    if trace::enabled() {
        return trace::window(trace::Kind::Tick, name, trace::TRACE_ITERS);
    }
    let instr = (counts.saturating_sub(empty_counts) * INSTR_PER_COUNT) as f32 / ITERS as f32;
    hprintln!("instr_per_tick {} {:.0}", name, instr);
}

#[entry]
fn main() -> ! {
    let ok = run();
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

fn run() -> bool {
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        hprintln!("FAIL: peripherals taken");
        return false;
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(SYST_MASK);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();

    hprintln!("nanoservo firmware: Cortex-M4F (QEMU mps2-an386, -icount shift=0)");
    let tracing = trace::init();
    calibrate();
    let loop_ok = tracing || (closed_loop_check(&COEFFS) & proposed_loop_check(&COEFFS));
    let peers_ok = closed_loop::chain::<0>(&COEFFS.lower).is_ok_and(|l| peers::check(l.notch()));
    let kernels_ok = tracing
        || closed_loop::chain::<0>(&COEFFS.lower).is_ok_and(|l| {
            l.notch()
                .sections()
                .first()
                .is_some_and(kernel_check::check)
        });
    benches(&COEFFS);
    sizes();
    let ok = loop_ok && peers_ok && kernels_ok && (tracing || c_module::check());
    hprintln!("{}", if ok { "PASS" } else { "FAIL" });
    ok
}

fn calibrate() {
    if trace::enabled() {
        let t0 = trace::nanoservo_trace_begin();
        let t1 = trace::nanoservo_trace_end();
        black_box((t0, t1));
        trace::window(trace::Kind::CalibrationBaseline, "empty", 1);
        let t0 = trace::nanoservo_trace_begin();
        nop4000();
        let t1 = trace::nanoservo_trace_end();
        black_box((t0, t1));
        trace::window(trace::Kind::Calibration, "nop4000", 1);
    }
    let t0 = SYST::get_current();
    nop4000();
    let t1 = SYST::get_current();
    let counts = t0.wrapping_sub(t1) & SYST_MASK;
    hprintln!(
        "calibration nop4000 systick_counts {} instructions {}",
        counts,
        counts * INSTR_PER_COUNT
    );
}

#[inline(always)]
fn nop4000() {
    // SAFETY: a block of `nop`s, no memory or register effects.
    unsafe { core::arch::asm!(".rept 4000", "nop", ".endr", options(nomem, nostack)) };
}

#[inline(never)]
fn closed_loop_check(c: &LoopCoefficients) -> bool {
    let ctl = match closed_loop::controller(c) {
        Ok(ctl) => ctl,
        Err(e) => {
            hprintln!("FAIL: controller: {}", e.0);
            return false;
        }
    };
    let t0 = SYST::get_current();
    let got: LoopResult = closed_loop::run(c, &ctl, N_TICKS);
    let t1 = SYST::get_current();
    let counts = t0.wrapping_sub(t1) & SYST_MASK;
    hprintln!(
        "closed_loop afc_diso_previous ticks {} instructions_per_tick {} (plant + controller + DFT)",
        N_TICKS,
        counts * INSTR_PER_COUNT / N_TICKS
    );
    compare("closed_loop_vs_host", &got, &EXPECTED, true)
}

/// The loop with the proposed scheme's controller (Table 6 banks, the walk over both) against
/// the host's run of it (`EXPECTED_PROPOSED`, portable Rust): one line.
#[inline(never)]
fn proposed_loop_check(c: &LoopCoefficients) -> bool {
    match closed_loop::proposed_controller(c, &PROPOSED_LOWER, &PROPOSED_UPPER) {
        Ok(ctl) => {
            let got = closed_loop::run(c, &ctl, N_TICKS);
            compare(
                "closed_loop_proposed_vs_host",
                &got,
                &EXPECTED_PROPOSED,
                false,
            )
        }
        Err(e) => {
            hprintln!("FAIL: proposed controller: {}", e.0);
            false
        }
    }
}

/// Prints `NAME PASS|FAIL max_diff_um D bit_identical B` (and, with `detail`, every harmonic)
/// for a run against the host's; `PASS` only if bit-identical.
fn compare(name: &str, got: &LoopResult, expected: &LoopResult, detail: bool) -> bool {
    let mut ok = got.saturated_ticks == expected.saturated_ticks;
    let mut max_diff = 0.0_f32;
    let mut identical = true;
    if detail {
        hprintln!("harmonic_hz mcu_um host_um diff_um");
    }
    for (i, (g, e)) in got
        .harmonics_um
        .iter()
        .zip(expected.harmonics_um.iter())
        .enumerate()
    {
        let d = (g - e).abs();
        max_diff = max_diff.max(d);
        identical &= g.to_bits() == e.to_bits();
        if detail {
            hprintln!("harmonic {} {:e} {:e} {:e}", 10 * (i + 1), g, e, d);
        }
    }
    identical &= got.max_abs_error_um.to_bits() == expected.max_abs_error_um.to_bits();
    ok &= identical;
    hprintln!(
        "{} max_abs_error_um mcu {:e} host {:e}; saturated_ticks mcu {} host {}",
        name,
        got.max_abs_error_um,
        expected.max_abs_error_um,
        got.saturated_ticks,
        expected.saturated_ticks
    );
    hprintln!(
        "{} {} max_diff_um {:e} bit_identical {}",
        name,
        if ok { "PASS" } else { "FAIL" },
        max_diff,
        identical
    );
    ok
}

mod ticks {
    //! One `#[inline(never)]` function per block: what an ISR would call once per tick.
    use super::closed_loop::{
        Ctl, CtlState, ProposedCtl, ProposedState, ZohPlant, CONTROLLER_SECTIONS, UPPER_MODES,
    };
    use afc_core::afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState};
    use afc_core::hysteresis_compensator::{HysteresisCompensator, HysteresisCompensatorState};
    use afc_core::ptos::Ptos;
    use afc_core::{Biquad, Df2tState, Fir, FirState, Iir, IirState, SosCascade, SosState};

    /// A standalone biquad block with the crate's non-finite policy (`Biquad::process`).
    #[inline(never)]
    pub fn biquad(c: &Biquad<f32>, s: &mut Df2tState<f32>, x: f32) -> f32 {
        c.process(s, x)
    }
    /// One DF2T section without a policy of its own (`Biquad::process_unchecked`): what each section of a
    /// cascade or controller costs, and what the peers (CMSIS-DSP, idsp) compute.
    #[inline(never)]
    pub fn biquad_section(c: &Biquad<f32>, s: &mut Df2tState<f32>, x: f32) -> f32 {
        c.process_unchecked(s, x)
    }
    #[inline(never)]
    pub fn notch_cascade(c: &SosCascade<f32, 4>, s: &mut SosState<f32, 4>, x: f32) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn c_m(
        c: &Iir<f32, CONTROLLER_SECTIONS>,
        s: &mut IirState<f32, CONTROLLER_SECTIONS>,
        x: f32,
    ) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn afc_channel(c: &AfcChannel<f32>, s: &mut AfcChannelState<f32>, x: f32) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn afc_bank11(c: &AfcBank<f32, 11>, s: &mut AfcBankState<f32, 11>, x: f32) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn afc_diso_tick(c: &Ctl, s: &mut CtlState, x: f32) -> f32 {
        let [u_lp, u_up] = c.process(s, x).commands;
        u_lp + u_up
    }
    #[inline(never)]
    pub fn afc_diso_proposed_tick(c: &ProposedCtl, s: &mut ProposedState, x: f32) -> f32 {
        let [u_lp, u_up] = c.process(s, x).commands;
        u_lp + u_up
    }
    #[inline(never)]
    pub fn fir60(c: &Fir<f32, 60>, s: &mut FirState<f32, 60>, x: f32) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn hysteresis_compensator(
        c: &HysteresisCompensator<f32>,
        s: &mut HysteresisCompensatorState<f32>,
        x: f32,
    ) -> f32 {
        c.process(s, x)
    }
    #[inline(never)]
    pub fn ptos(c: &Ptos<f32>, s: &mut f32, x: f32) -> f32 {
        // e in µm (±1000), v in µm/s (the previous input)
        let u = c.process(&mut (), (1000.0 * x, *s));
        *s = 100.0 * x;
        u
    }
    /// A block bound to its state in one value, as an ISR holds a block whose coefficients
    /// are few next to its state (one static, one base address): `dsp_process::Split`.
    pub type Bound<C, S> = afc_core::dsp_process::Split<C, S>;
    /// The regressor filters of eqs. (18)–(20) alone (`u = x`, measured displacement `0.9 x`).
    #[inline(never)]
    pub fn hysteresis_regressor(
        _c: &(),
        s: &mut Bound<hysteresis::FilteredRegressor<f32>, hysteresis::FilteredRegressorState<f32>>,
        x: f32,
    ) -> f32 {
        let f = s.config.process(&mut s.state, (x, 0.9 * x));
        core::hint::black_box(f.phi);
        f.z
    }
    /// The hysteresis paper's on-line tick (`hysteresis::AdaptiveCompensator`): regressor
    /// filters (eqs. (18)–(20)) on the previous command and the measured displacement, the
    /// 3-parameter RLS (Appendix A), every `propose_every`-th tick the new `(α, β, γ)` proposed
    /// to the compensator, and the compensator (eqs. (14)/(17)) on the reference. Reference
    /// `x`, measured displacement `0.9 x`.
    #[inline(never)]
    pub fn hysteresis_tick(
        _c: &(),
        s: &mut Bound<hysteresis::AdaptiveCompensator<f32>, hysteresis::AdaptiveState<f32>>,
        x: f32,
    ) -> f32 {
        s.config.process(&mut s.state, (x, 0.9 * x))
    }
    #[inline(never)]
    pub fn rls3(
        _c: &(),
        s: &mut Bound<hysteresis::Rls<f32, 3>, hysteresis::RlsState<f32, 3>>,
        x: f32,
    ) -> f32 {
        s.config
            .process(&mut s.state, ([x, 0.5 * x, x * x], 0.3 * x))
    }
    #[inline(never)]
    pub fn dcf_tick(c: &dcf::DsaController<f32>, s: &mut dcf::DsaState<f32>, x: f32) -> f32 {
        // r = 20 µm step target, y the excitation around it
        let o = c.process(s, (20.0, 20.0 + x));
        o.u1 + o.u2
    }
    /// The MIIC paper's two-axis run-time loop (Fig. 1, `ilc::CoupledLoop`): feed-forward
    /// playback of a 1000-sample period, the 60-tap FIR decoupler on the other axis' command
    /// in the period-preview form (C4 of the reproduction: a ring of `P − M/2` samples),
    /// feedback `C` (eq. (25)).
    pub type Miic = ilc::CoupledLoop<f32, 60, 1000, 1000>;
    /// State of both axes.
    pub type MiicState = ilc::CoupledLoopState<f32, 60, 1000>;
    /// The MIIC controller tick of both axes (x, y): `y_x = x`, `y_y = −x` as measurements.
    #[inline(never)]
    pub fn miic_tick(c: &Miic, s: &mut MiicState, x: f32) -> f32 {
        let [u_x, u_y] = c.process(s, [x, -x]);
        u_x + u_y
    }
    #[inline(never)]
    pub fn zoh_plant_upper(
        c: &ZohPlant<UPPER_MODES>,
        s: &mut [[f32; 2]; UPPER_MODES],
        x: f32,
    ) -> f32 {
        let y = c.output(s);
        c.update(s, x);
        y
    }
}

#[inline(never)]
fn benches(c: &LoopCoefficients) {
    use afc_core::hysteresis_compensator::{
        ChCoefficients, HysteresisCompensator, HysteresisCompensatorState,
    };
    use afc_core::ptos::Ptos;
    use afc_core::{Fir, FirState, Iir};
    let e = measure(&(), &mut (), empty);
    hprintln!("empty_call_systick_counts {} over {} calls", e, ITERS);
    if trace::enabled() {
        trace::window(trace::Kind::TickBaseline, "empty", trace::TRACE_ITERS);
    }

    macro_rules! run {
        ($name:ident, $c:expr, $s:expr) => {{
            let c = black_box($c);
            let mut s = $s;
            report(stringify!($name), measure(&c, &mut s, ticks::$name), e);
        }};
    }
    let (Ok(lower), Ok(upper), Ok(shared)) = (
        closed_loop::chain::<0>(&c.lower),
        closed_loop::chain::<0>(&c.upper),
        closed_loop::bank(&c.shared),
    ) else {
        hprintln!("FAIL: coefficients");
        return;
    };
    let notch = *lower.notch();
    let section = notch.sections().first().copied().unwrap_or_default();
    run!(biquad, section, Default::default());
    run!(biquad_section, section, Default::default());
    run!(notch_cascade, notch, Default::default());
    peers::benches(&notch, e);
    run!(c_m, *upper.controller(), Default::default());
    if let Some(ch) = shared.channel(0) {
        run!(afc_channel, ch, Default::default());
    }
    run!(afc_bank11, shared, Default::default());
    if let Ok(ctl) = closed_loop::controller(c) {
        run!(afc_diso_tick, ctl, ctl.new_state());
    }
    if let Ok(ctl) = closed_loop::proposed_controller(c, &PROPOSED_LOWER, &PROPOSED_UPPER) {
        run!(afc_diso_proposed_tick, ctl, ctl.new_state());
    }
    report(
        "c_module_afc_diso_tick",
        measure(&c_module::Module, &mut (), c_module::c_module_afc_diso_tick),
        e,
    );
    let taps: [f32; 60] = core::array::from_fn(|i| 1.0 / (1.0 + i as f32));
    if let Ok(fir) = Fir::new(taps) {
        run!(fir60, fir, FirState::default());
    }
    if let Ok(k) = ChCoefficients::from_ch(2.10e-2_f32, 1.47e-1, 4.29e-3) {
        run!(
            hysteresis_compensator,
            HysteresisCompensator::new(k),
            HysteresisCompensatorState::new(0.0)
        );
    }
    if let Ok(p) = Ptos::new(0.0024_f32, 2.2e-5, 1.5e7, 1.0) {
        run!(ptos, p, 0.0_f32);
    }
    let cfg = hysteresis::RlsConfig {
        lambda: 0.1_f32,
        r0: 10.0,
        dt: 2e-5,
    };
    // the regressor's low-pass is designed here (tan), outside the timed loop
    if let (Ok(k), Ok(filt), Ok(rls)) = (
        ChCoefficients::from_ch(2.10e-2_f32, 1.47e-1, 4.29e-3),
        hysteresis::FilteredRegressor::new(2500.0_f32, 2e-5),
        hysteresis::Rls::new([2.10e-2_f32, 1.47e-1, 4.29e-3], [1.0; 3], cfg),
    ) {
        run!(rls3, (), ticks::Bound::new(rls, rls.initial_state()));
        run!(
            hysteresis_regressor,
            (),
            ticks::Bound::new(filt, Default::default())
        );
        let adaptive = |every| {
            hysteresis::AdaptiveCompensator::new(
                HysteresisCompensator::new(k),
                hysteresis::Identifier::new(filt, rls),
                every,
            )
        };
        // the average tick: ITERS is a multiple of the proposal period
        const { assert!(ITERS.is_multiple_of(hysteresis::DEFAULT_PROPOSE_EVERY)) };
        if let Ok(a) = adaptive(hysteresis::DEFAULT_PROPOSE_EVERY) {
            run!(
                hysteresis_tick,
                (),
                ticks::Bound::new(a, a.initial_state(0.0))
            );
        }
        // the worst single tick, the one in which `propose` runs: propose on every tick
        if let Ok(a) = adaptive(1) {
            let mut s = ticks::Bound::new(a, a.initial_state(0.0));
            let counts = measure(&(), &mut s, ticks::hysteresis_tick);
            report("hysteresis_tick_with_propose", counts, e);
        }
    }
    match dcf::DsaController::<f32>::new(&DCF_RAW, 15.0, 20.0) {
        Ok(ctl) => run!(dcf_tick, ctl, dcf::DsaState::default()),
        Err(_) => hprintln!("dcf controller: coefficients rejected"),
    }
    let table: [f32; 1000] = core::array::from_fn(|i| input(i as u32));
    let mut miic_sections = [afc_core::Biquad::identity(); 2];
    for (d, &[b0, b1, b2, a1, a2]) in miic_sections.iter_mut().zip(MIIC_C_SECTIONS) {
        *d = afc_core::Biquad::new([b0, b1, b2], [1.0, a1, a2]).unwrap_or_default();
    }
    let taps: [f32; 60] = core::array::from_fn(|i| 0.01 / (1.0 + i as f32));
    let miic = || {
        let c = Iir::from_sections(1.0, &miic_sections).ok()?;
        let d = Fir::new(taps).ok()?;
        let ff = afc_core::playback::Playback::new(&table).ok()?;
        let form = ilc::DecouplerForm::PeriodPreview;
        ticks::Miic::new([c, c], [d, d], form, [ff, ff]).ok()
    };
    match miic() {
        Some(m) => run!(miic_tick, m, ticks::MiicState::default()),
        None => hprintln!("miic controller: coefficients rejected"),
    }
    run!(
        zoh_plant_upper,
        c.plant_up,
        [[0.0_f32; 2]; closed_loop::UPPER_MODES]
    );
}

#[inline(never)]
fn sizes() {
    use afc_core::afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState};
    use afc_core::hysteresis_compensator::{HysteresisCompensator, HysteresisCompensatorState};
    use afc_core::ptos::Ptos;
    use afc_core::{Biquad, Df2tState, Fir, FirState, Iir, IirState, SosCascade, SosState};
    use closed_loop::{Ctl, CtlState, ProposedCtl, ProposedState};
    use core::mem::size_of;
    // the RAM of the whole previous-scheme controller (f32 coefficients + state)
    hprintln!(
        "ram_bytes afc_diso_controller {}",
        size_of::<Ctl>() + size_of::<CtlState>()
    );
    macro_rules! size {
        ($($t:ty),* $(,)?) => {$(
            print_size(stringify!($t), size_of::<$t>());
        )*};
    }
    size!(
        Biquad<f32>,
        Df2tState<f32>,
        SosCascade<f32, 4>,
        SosState<f32, 4>,
        Iir<f32, 2>,
        IirState<f32, 2>,
        AfcChannel<f32>,
        AfcChannelState<f32>,
        AfcBank<f32, 11>,
        AfcBankState<f32, 11>,
        Ctl,
        CtlState,
        ProposedCtl,
        ProposedState,
        Fir<f32, 60>,
        FirState<f32, 60>,
        HysteresisCompensator<f32>,
        HysteresisCompensatorState<f32>,
        Ptos<f32>,
        hysteresis::Rls<f32, 3>,
        hysteresis::RlsState<f32, 3>,
        hysteresis::FilteredRegressor<f32>,
        hysteresis::FilteredRegressorState<f32>,
        hysteresis::AdaptiveCompensator<f32>,
        hysteresis::AdaptiveState<f32>,
        dcf::DsaController<f32>,
        dcf::DsaState<f32>,
        ilc::FirDecoupler<f32, 60, 64>,
        ilc::DecouplerState<f32, 60, 64>,
        ticks::Miic,
        ticks::MiicState,
        afc_core::playback::Playback<f32, 1000>,
    );
}

/// `size_of NAME BYTES`, NAME without the spaces `stringify!` puts in (one token per line).
fn print_size(name: &str, bytes: usize) {
    let mut buf = [0u8; 64];
    let mut n = 0;
    for b in name.bytes().filter(|&b| b != b' ') {
        if let Some(slot) = buf.get_mut(n) {
            *slot = b;
            n += 1;
        }
    }
    let name = buf
        .get(..n)
        .and_then(|b| core::str::from_utf8(b).ok())
        .unwrap_or("?");
    hprintln!("size_of {} {}", name, bytes);
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("FAIL: panic");
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
