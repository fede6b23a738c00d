//! The `f32` kernels of [`super::Sample`] for a 32-bit Arm core with a hard-float FPU
//! (Cortex-M4F, M7): naked functions in assembly, the same operations in the same order as
//! [`super::portable`], loading and storing with multi-register `vldm`/`vstm`.
//!
//! Why naked functions and not `asm!` blocks inside the Rust ticks: Rust 1.95 refuses the
//! FPU register operands of `asm!` on `thumbv7em-none-eabihf` (they ask for the `vfp2`
//! target feature, which also means double precision, which the M4F has not), so the
//! kernels are whole functions whose registers the AAPCS-VFP calling convention fixes:
//! pointers in `r0`–`r3`, the sample in and out in `s0`, `s0`–`s15` free to use, `s16`–`s31`
//! saved and restored by the kernel that uses them. The `.fpu fpv4-sp-d16` line tells the
//! assembler what the core has (the M4F's single-precision FPU; an M7 runs the same code).
//!
//! Audit notes, for each kernel:
//! - memory: it reads only the structs and slices it is given, at offsets the layouts fix
//!   (`#[repr(C)]`: `Biquad` is `b0 b1 b2 a1 a2`, `Df2tState` is `s1 s2`, `SosCascade` and
//!   `SosState` start with their sections; 4-byte aligned, as `vldm` needs), within their
//!   lengths (the constants come from `N`; a FIR's window start is clamped in the kernel),
//!   and writes only the state it is given (and the block's output);
//! - arithmetic: `vmla.f32 d, n, m` is `d + round(n·m)` and `vmls.f32 d, n, m` is
//!   `d − round(n·m)` (Armv7-M Architecture Reference Manual, VMLA/VMLS: the product is
//!   rounded before the accumulation), i.e. Rust's `d + n * m` and `d - n * m`, in the
//!   order of [`super::portable`] line by line, so the results are the same bits (checked on
//!   the core by the firmware, NaN and infinities included);
//! - the non-finite policy: a value is finite iff its exponent is not all ones, i.e.
//!   `bits << 1 < 0xff000000`; where a check fails the kernel jumps, with its arguments
//!   untouched, to the Rust function that finishes the tick ([`super::portable`]'s cold
//!   path), through an unconditional `b.w` at the kernel's end (a conditional branch reaches
//!   only ±1 MiB, a `b.w` ±16 MiB and the linker can extend it).
#![allow(unsafe_code)]

use super::{portable, Block};
use crate::biquad::{Biquad, Df2tState};
use crate::sos::{SosCascade, SosState};

/// [`portable::biquad_tick`]: coefficients and state in one `vldm` each; the new state is
/// stored (one `vstm`) only once `s1 + s2` is finite, else [`biquad_recover`] runs from the
/// untouched state.
#[unsafe(naked)]
pub(super) extern "C" fn biquad_tick(
    section: &Biquad<f32>,
    state: &mut Df2tState<f32>,
    x: f32,
) -> f32 {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "vldmia r0, {{s2-s6}}",      // b0 b1 b2 a1 a2
        "vldmia r1, {{s8-s9}}",      // s1 s2
        "vmla.f32 s8, s2, s0",       // y = s1 + b0 x
        "vmla.f32 s9, s3, s0",       // s2 + b1 x
        "vmul.f32 s10, s4, s0",      // b2 x
        "vmls.f32 s9, s5, s8",       // s1' = (s2 + b1 x) − a1 y
        "vmls.f32 s10, s6, s8",      // s2' = b2 x − a2 y
        "vadd.f32 s12, s9, s10",
        "vmov r2, s12",
        "lsls r2, r2, #1",
        "cmp r2, #0xff000000",
        "bhs 9f",
        "vstmia r1, {{s9-s10}}",
        "vmov.f32 s0, s8",
        "bx lr",
        "9:",
        "b.w {recover}",
        recover = sym biquad_recover,
    )
}

/// The rest of [`biquad_tick`] when its check failed: the portable tick from the same state.
extern "C" fn biquad_recover(section: &Biquad<f32>, state: &mut Df2tState<f32>, x: f32) -> f32 {
    portable::biquad_tick(section, state, x)
}

/// [`portable::cascade_tick`] for `N ≥ 1` sections: the input checked once at entry (a
/// non-finite one goes to [`cascade_entry`] with the state untouched), each section's
/// coefficients and state in one `vldm` each and its new state stored in place (one `vstm`),
/// the sections' outputs alternating between `s0` and `s8`; the sum of the new registers
/// checked once at the end (an overflow goes to [`cascade_overflow`]: the state back to
/// rest, output 0, which is what the portable tick gives for a finite input).
#[unsafe(naked)]
pub(super) extern "C" fn cascade_tick<const N: usize>(
    cascade: &SosCascade<f32, N>,
    state: &mut SosState<f32, N>,
    x: f32,
) -> f32 {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "vmov r12, s0",
        "lsls r12, r12, #1",
        "cmp r12, #0xff000000",
        "bhs 8f",
        "mov r2, r0",
        "mov r3, r1",
        // a section from `s0` into `s8` (state in s8 s9, new s2 in s10); `first` starts the sum
        ".macro nanoservo_even first",
        "vldmia r2!, {{s3-s7}}",
        "vldmia r3, {{s8-s9}}",
        "vmla.f32 s8, s3, s0",
        "vmla.f32 s9, s4, s0",
        "vmul.f32 s10, s5, s0",
        "vmls.f32 s9, s6, s8",
        "vmls.f32 s10, s7, s8",
        "vstmia r3!, {{s9-s10}}",
        ".if \\first",
        "vadd.f32 s11, s9, s10",
        ".else",
        "vadd.f32 s12, s9, s10",
        "vadd.f32 s11, s11, s12",
        ".endif",
        ".endm",
        // a section from `s8` into `s0` (state in s0 s1, new s2 in s2)
        ".macro nanoservo_odd",
        "vldmia r2!, {{s3-s7}}",
        "vldmia r3, {{s0-s1}}",
        "vmla.f32 s0, s3, s8",
        "vmla.f32 s1, s4, s8",
        "vmul.f32 s2, s5, s8",
        "vmls.f32 s1, s6, s0",
        "vmls.f32 s2, s7, s0",
        "vstmia r3!, {{s1-s2}}",
        "vadd.f32 s12, s1, s2",
        "vadd.f32 s11, s11, s12",
        ".endm",
        "nanoservo_even 1",
        ".rept ({n} - 1) / 2",
        "nanoservo_odd",
        "nanoservo_even 0",
        ".endr",
        ".if ({n} - 1) % 2",
        "nanoservo_odd",
        ".else",
        "vmov.f32 s0, s8",
        ".endif",
        ".purgem nanoservo_even",
        ".purgem nanoservo_odd",
        "vmov r12, s11",
        "lsls r12, r12, #1",
        "cmp r12, #0xff000000",
        "bhs 9f",
        "bx lr",
        "8:",
        "b.w {entry}",
        "9:",
        "b.w {overflow}",
        n = const N,
        entry = sym cascade_entry::<N>,
        overflow = sym cascade_overflow::<N>,
    )
}

/// [`cascade_tick`] for a non-finite input: the portable tick from the untouched state.
extern "C" fn cascade_entry<const N: usize>(
    cascade: &SosCascade<f32, N>,
    state: &mut SosState<f32, N>,
    x: f32,
) -> f32 {
    portable::cascade_tick(cascade, state, x)
}

/// [`cascade_tick`] after an overflow from a finite input: the state at rest, output 0.
extern "C" fn cascade_overflow<const N: usize>(
    _cascade: &SosCascade<f32, N>,
    state: &mut SosState<f32, N>,
) -> f32 {
    state.reset();
    0.0
}

/// [`portable::fir_output`] for `N ≥ 2` taps: `h_0 x`, then the other taps seven at a time
/// (one `vldm` of taps, one of the window), the rest one at a time, into one accumulator.
/// `N − 1` must fit `movw` (`N ≤ 65 536`: a larger `N` fails to assemble, at compile time).
#[unsafe(naked)]
pub(super) extern "C" fn fir_output<const N: usize>(
    taps: &[f32; N],
    line: &[[f32; N]; 2],
    next: usize,
    x: f32,
) -> f32 {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "movw r3, #{last}",
        "cmp r2, r3",
        "it hi",
        "movhi r2, r3",              // next ≤ N − 1: the window stays inside the line
        "adds r2, r2, #1",
        "add.w r1, r1, r2, lsl #2",  // &line[next + 1]
        "vldmia r0!, {{s15}}",
        "vmul.f32 s15, s15, s0",     // h0 x
        ".rept {sevens}",
        "vldmia r0!, {{s1-s7}}",
        "vldmia r1!, {{s8-s14}}",
        "vmla.f32 s15, s1, s8",
        "vmla.f32 s15, s2, s9",
        "vmla.f32 s15, s3, s10",
        "vmla.f32 s15, s4, s11",
        "vmla.f32 s15, s5, s12",
        "vmla.f32 s15, s6, s13",
        "vmla.f32 s15, s7, s14",
        ".endr",
        ".rept {ones}",
        "vldmia r0!, {{s1}}",
        "vldmia r1!, {{s8}}",
        "vmla.f32 s15, s1, s8",
        ".endr",
        "vmov.f32 s0, s15",
        "bx lr",
        last = const N - 1,
        sevens = const (N - 1) / 7,
        ones = const (N - 1) % 7,
    )
}

/// [`portable::df2t_block`]: groups of eight samples by [`df2t_eights`], the rest (< 8)
/// portable.
#[inline(always)]
pub(super) fn df2t_block(section: &Biquad<f32>, state: &mut Df2tState<f32>, block: Block<'_, f32>) {
    let rest = match block {
        Block::From(input, output) => {
            let n = input.len().min(output.len());
            let done = 8 * (n / 8);
            if n >= 8 {
                // SAFETY: `input` is valid for reads and `output` (another slice) for writes
                // of `n ≥ 8 · (n / 8)` samples.
                unsafe { df2t_eights(section, state, input.as_ptr(), output.as_mut_ptr(), n / 8) };
            }
            Block::From(
                input.get(done..n).unwrap_or(&[]),
                output.get_mut(done..n).unwrap_or(&mut []),
            )
        }
        Block::InPlace(samples) => {
            let n = samples.len();
            let done = 8 * (n / 8);
            if n >= 8 {
                let p = samples.as_mut_ptr();
                // SAFETY: `p` is valid for reads and writes of `n ≥ 8 · (n / 8)` samples.
                unsafe { df2t_eights(section, state, p, p, n / 8) };
            }
            Block::InPlace(samples.get_mut(done..).unwrap_or(&mut []))
        }
    };
    portable::df2t_block(section, state, rest);
}

/// `eights` groups of eight samples from `input` to `output` through `section` from `state`
/// (updated): one `vldm` of eight inputs, the state rotating through `s0`–`s9` so that the
/// eight outputs land in `s0`–`s7` for one `vstm`.
///
/// # Safety
/// `eights ≥ 1`; `input` valid for reads and `output` for writes of `8 · eights` `f32`, either
/// the same pointer or not overlapping.
#[unsafe(naked)]
unsafe extern "C" fn df2t_eights(
    section: &Biquad<f32>,
    state: &mut Df2tState<f32>,
    input: *const f32,
    output: *mut f32,
    eights: usize,
) {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "ldr r12, [sp]", // eights (the fifth argument, on the stack)
        "vpush {{s16-s22}}",
        "vldmia r0, {{s18-s22}}", // b0 b1 b2 a1 a2
        "vldmia r1, {{s0-s1}}",   // s1 s2
        "2:",
        "vldmia r2!, {{s10-s17}}",
        "vmla.f32 s0, s18, s10",
        "vmla.f32 s1, s19, s10",
        "vmul.f32 s2, s20, s10",
        "vmls.f32 s1, s21, s0",
        "vmls.f32 s2, s22, s0",
        "vmla.f32 s1, s18, s11",
        "vmla.f32 s2, s19, s11",
        "vmul.f32 s3, s20, s11",
        "vmls.f32 s2, s21, s1",
        "vmls.f32 s3, s22, s1",
        "vmla.f32 s2, s18, s12",
        "vmla.f32 s3, s19, s12",
        "vmul.f32 s4, s20, s12",
        "vmls.f32 s3, s21, s2",
        "vmls.f32 s4, s22, s2",
        "vmla.f32 s3, s18, s13",
        "vmla.f32 s4, s19, s13",
        "vmul.f32 s5, s20, s13",
        "vmls.f32 s4, s21, s3",
        "vmls.f32 s5, s22, s3",
        "vmla.f32 s4, s18, s14",
        "vmla.f32 s5, s19, s14",
        "vmul.f32 s6, s20, s14",
        "vmls.f32 s5, s21, s4",
        "vmls.f32 s6, s22, s4",
        "vmla.f32 s5, s18, s15",
        "vmla.f32 s6, s19, s15",
        "vmul.f32 s7, s20, s15",
        "vmls.f32 s6, s21, s5",
        "vmls.f32 s7, s22, s5",
        "vmla.f32 s6, s18, s16",
        "vmla.f32 s7, s19, s16",
        "vmul.f32 s8, s20, s16",
        "vmls.f32 s7, s21, s6",
        "vmls.f32 s8, s22, s6",
        "vmla.f32 s7, s18, s17",
        "vmla.f32 s8, s19, s17",
        "vmul.f32 s9, s20, s17",
        "vmls.f32 s8, s21, s7",
        "vmls.f32 s9, s22, s7",
        "vstmia r3!, {{s0-s7}}",
        "vmov.f32 s0, s8",
        "vmov.f32 s1, s9",
        "subs r12, r12, #1",
        "bne 2b",
        "vstmia r1, {{s0-s1}}",
        "vpop {{s16-s22}}",
        "bx lr",
    )
}
