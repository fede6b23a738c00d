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

use super::{portable, Block, WalkPlan};
use crate::afc::{AfcLearning, F32_COEFFS};
use crate::biquad::{Biquad, Df2tState};
use crate::sos::{SosCascade, SosState};

/// The assembler macros `nanoservo_even` and `nanoservo_odd` of the unchecked section kernels
/// ([`cascade_summing_kernel`], [`chain_summing_kernel`]): one DF2T section, its coefficients
/// from `r0` and its old state from `r1` (both pointers advanced), the new state to `r2`
/// (advanced), its `s1 + s2` added to the running sum in `s11` (`s12` scratch). `even` takes
/// the section's input in `s0` and leaves its output in `s8` (state in `s8`, `s9`, the new
/// `s2` in `s10`); `odd` takes it in `s8` and leaves it in `s0` (state in `s0`, `s1`, the new
/// `s2` in `s2`). The order of [`portable::df2t`]: `y = s1 + b0 x`, `s1 ← (s2 + b1 x) − a1 y`,
/// `s2 ← b2 x − a2 y`.
macro_rules! summing_sections {
    () => {
        concat!(
            ".macro nanoservo_even\n",
            "vldmia r0!, {{s3-s7}}\n",
            "vldmia r1!, {{s8-s9}}\n",
            "vmla.f32 s8, s3, s0\n",
            "vmla.f32 s9, s4, s0\n",
            "vmul.f32 s10, s5, s0\n",
            "vmls.f32 s9, s6, s8\n",
            "vmls.f32 s10, s7, s8\n",
            "vstmia r2!, {{s9-s10}}\n",
            "vadd.f32 s12, s9, s10\n",
            "vadd.f32 s11, s11, s12\n",
            ".endm\n",
            ".macro nanoservo_odd\n",
            "vldmia r0!, {{s3-s7}}\n",
            "vldmia r1!, {{s0-s1}}\n",
            "vmla.f32 s0, s3, s8\n",
            "vmla.f32 s1, s4, s8\n",
            "vmul.f32 s2, s5, s8\n",
            "vmls.f32 s1, s6, s0\n",
            "vmls.f32 s2, s7, s0\n",
            "vstmia r2!, {{s1-s2}}\n",
            "vadd.f32 s12, s1, s2\n",
            "vadd.f32 s11, s11, s12\n",
            ".endm",
        )
    };
}

/// The assembler macro `nanoservo_channel l, p, c, s, cn, sn` of the AFC kernels
/// ([`afc_segment_kernel`], [`afc_walk_kernel`]): one plain channel learning from `e` (`s0`) at
/// the phasor `(c, s)`, its constants from `l` (`λ cos θ`, `λ sin θ` and the two it does not
/// read, which keeps the 16-byte stride in one `vldm`) and its `[p, q]` at `p` (both advanced),
/// its output `p c + q s` added to the sum in `s5`, then the phasor rotated by the gap phasor
/// (`s3`, `s4`) into `(cn, sn)` (`s8`–`s15` scratch). The order of [`AfcLearning`]'s plain
/// update and output and of the rotation `(c cg − s sg, s cg + c sg)`.
/// `n` sections (`n ≥ 1`, an assembler expression: a `const` operand's placeholder) of
/// [`summing_sections`] from the input in `s0`, their output left in `s0`.
macro_rules! summing_run {
    ($n:literal) => {
        concat!(
            "nanoservo_even\n",
            ".rept (",
            $n,
            " - 1) / 2\n",
            "nanoservo_odd\n",
            "nanoservo_even\n",
            ".endr\n",
            ".if (",
            $n,
            " - 1) % 2\n",
            "nanoservo_odd\n",
            ".else\n",
            "vmov.f32 s0, s8\n",
            ".endif",
        )
    };
}

macro_rules! afc_channel {
    () => {
        concat!(
            ".macro nanoservo_channel l, p, c, s, cn, sn\n",
            "vldmia \\l!, {{s8-s11}}\n",
            "vldmia \\p, {{s12-s13}}\n",
            "vmul.f32 s14, s8, \\c\n",
            "vmls.f32 s14, s9, \\s\n",
            "vmul.f32 s15, s8, \\s\n",
            "vmla.f32 s15, s9, \\c\n",
            "vmla.f32 s12, s0, s14\n",
            "vmla.f32 s13, s0, s15\n",
            "vstmia \\p!, {{s12-s13}}\n",
            "vmla.f32 s5, s12, \\c\n",
            "vmla.f32 s5, s13, \\s\n",
            "vmul.f32 \\cn, \\c, s3\n",
            "vmls.f32 \\cn, \\s, s4\n",
            "vmul.f32 \\sn, \\s, s3\n",
            "vmla.f32 \\sn, \\c, s4\n",
            ".endm",
        )
    };
}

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

/// The sum and the phasor after an AFC segment (`s0`–`s2` under AAPCS-VFP: a homogeneous
/// aggregate of three floats).
#[repr(C)]
struct SegmentOut {
    u: f32,
    c: f32,
    s: f32,
}

/// [`portable::afc_segment`] of learning channels: the kernel below for one channel or more.
#[inline(always)]
pub(super) fn afc_segment_learn(
    learning: &[AfcLearning<f32>],
    pq: &mut [[f32; 2]],
    e: f32,
    (c, s): (f32, f32),
    (cg, sg): (f32, f32),
    acc: f32,
) -> (f32, (f32, f32)) {
    let n = learning.len().min(pq.len());
    if n == 0 {
        return (acc, (c, s));
    }
    // SAFETY: `learning` is valid for reads of `n` `#[repr(C)]` entries of 16 bytes and `pq`
    // (another object, `&mut`) for reads and writes of `n` pairs; `n ≥ 1`.
    let out =
        unsafe { afc_segment_kernel(learning.as_ptr(), pq.as_mut_ptr(), n, e, c, s, cg, sg, acc) };
    (out.u, (out.c, out.s))
}

/// `n ≥ 1` learning AFC channels, the phasor alternating between `(s1, s2)` and `(s6, s7)`:
/// per channel one `vldm` of its constants (`λ cos θ`, `λ sin θ` and the two it does not
/// read, which keeps the 16-byte stride in the same instruction), one `vldm`/`vstm` of
/// `p, q`, the eight multiply-adds of [`AfcLearning`]'s plain update and output, the four of
/// the rotation, in [`portable::afc_segment`]'s order.
///
/// # Safety
/// `n ≥ 1`; `learning` valid for reads of `n` entries, `pq` for reads and writes of `n`.
#[allow(clippy::too_many_arguments)] // the AAPCS-VFP registers of the segment
#[unsafe(naked)]
unsafe extern "C" fn afc_segment_kernel(
    learning: *const AfcLearning<f32>,
    pq: *mut [f32; 2],
    n: usize,
    e: f32,
    c: f32,
    s: f32,
    cg: f32,
    sg: f32,
    acc: f32,
) -> SegmentOut {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        // e s0, phasor (c s), gap (cg s3, sg s4), sum s5; channel at (c, s) into (cn, sn)
        afc_channel!(),
        "2:",
        "nanoservo_channel r0, r1, s1, s2, s6, s7",
        "subs r2, r2, #1",
        "beq 3f",
        "nanoservo_channel r0, r1, s6, s7, s1, s2",
        "subs r2, r2, #1",
        "bne 2b",
        ".purgem nanoservo_channel",
        "vmov.f32 s0, s5",
        "bx lr",
        "3:",
        "vmov.f32 s0, s5",
        "vmov.f32 s1, s6",
        "vmov.f32 s2, s7",
        "bx lr",
    )
}

/// A cascade's output and its running register sum (`s0`, `s1` under AAPCS-VFP).
#[repr(C)]
struct Summed {
    y: f32,
    sum: f32,
}

/// [`portable::cascade_summing`] for `N ≥ 1` sections, in place.
#[inline(always)]
pub(super) fn cascade_summing<const N: usize>(
    cascade: &SosCascade<f32, N>,
    state: &mut SosState<f32, N>,
    x: f32,
    sum: f32,
) -> (f32, f32) {
    let p: *mut SosState<f32, N> = state;
    // SAFETY: `p` is valid for reads and writes of the `N` sections' states; the kernel reads
    // each section's state before it writes it.
    let out = unsafe { cascade_summing_kernel::<N>(cascade, p, p, x, sum) };
    (out.y, out.sum)
}

/// [`portable::cascade_summing`] for `N ≥ 1` sections from `old`, the new states into `new`.
#[inline(always)]
pub(super) fn cascade_summing_into<const N: usize>(
    cascade: &SosCascade<f32, N>,
    old: &SosState<f32, N>,
    new: &mut SosState<f32, N>,
    x: f32,
    sum: f32,
) -> (f32, f32) {
    // SAFETY: `old` is valid for reads and `new` (another object, `&mut`) for writes of the
    // `N` sections' states.
    let out = unsafe { cascade_summing_kernel::<N>(cascade, old, new, x, sum) };
    (out.y, out.sum)
}

/// `N ≥ 1` sections without checks: [`cascade_tick`]'s sections (the outputs alternating
/// between `s0` and `s8`), the states read from `old` and written to `new`, each section's
/// `s1 + s2` added to the running sum (arriving in `s1`, kept in `s11`).
///
/// # Safety
/// `old` valid for reads and `new` for writes of `N` states, the same pointer or not
/// overlapping.
#[unsafe(naked)]
unsafe extern "C" fn cascade_summing_kernel<const N: usize>(
    cascade: *const SosCascade<f32, N>,
    old: *const SosState<f32, N>,
    new: *mut SosState<f32, N>,
    x: f32,
    sum: f32,
) -> Summed {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "vmov.f32 s11, s1",
        summing_sections!(),
        summing_run!("{n}"),
        ".purgem nanoservo_even",
        ".purgem nanoservo_odd",
        "vmov.f32 s1, s11",
        "bx lr",
        n = const N,
    )
}

/// [`portable::walk`]: [`afc_walk_kernel`] when the arrays cover the plan's banks, else the
/// portable walk.
#[inline(always)]
pub(super) fn afc_walk<const B: usize>(
    plan: &WalkPlan<f32, B>,
    learning: &[&[AfcLearning<f32>; B]],
    pq: &mut [&mut [[f32; 2]; B]],
    e: f32,
    count: &mut u32,
    accs: &mut [f32],
) {
    let banks = plan.banks();
    if learning.len() < banks || pq.len() < banks || accs.len() < banks {
        portable::walk(plan, learning, pq, e, count, accs);
        return;
    }
    // SAFETY: a `WalkPlan` has at least one run, and each run has a channel, fits its bank's
    // `B` slots and names a bank below `banks` (its constructor checks; the kernel reads
    // the plan by the offsets of its `#[repr(C)]` layout), which the three arrays cover
    // (checked above); the learning constants are only read, `pq` (`&mut` arrays), `accs`
    // (`&mut`) and `count` (`&mut`) are written, each a distinct object.
    unsafe {
        afc_walk_kernel::<B>(
            plan,
            learning.as_ptr().cast(),
            pq.as_mut_ptr().cast(),
            accs.as_mut_ptr(),
            e,
            count,
        )
    };
}

/// The whole walk along `plan` (`#[repr(C)]`: runs at 0, their number at 32, the grid's
/// harmonic at 40, period at 44, `π/(2M)` at 48, squared flag at 52): the count advanced
/// (stored back), the base phasor at the old count ([`portable::phasor`]'s operations: the
/// integer reduction with `udiv` and `mls`, both polynomials with their coefficients loaded
/// in one `vldm` straight into the Horner accumulators, the quadrant's swap and signs by
/// `vneg`) (into `s1`, `s2`; the error
/// kept in `lr` meanwhile), the gap phasor (`s3`, `s4`: the base phasor or its square, as
/// [`portable::walk_phasors`]), then per run its extra rotations (in place, through `s6`,
/// `s7`), the addresses of its first channel's constants and `[p, q]` and of its bank's sum,
/// and [`afc_segment_kernel`]'s channel loop (the phasor back in `s1`, `s2` at the end).
///
/// # Safety
/// `plan` a [`WalkPlan`] whose banks `learning`, `pq` (arrays of `B` slots each) and `accs`
/// cover; `count` valid for reads and writes.
#[unsafe(naked)]
unsafe extern "C" fn afc_walk_kernel<const B: usize>(
    plan: *const WalkPlan<f32, B>,
    learning: *const *const AfcLearning<f32>,
    pq: *mut *mut [f32; 2],
    accs: *mut f32,
    e: f32,
    count: *mut u32,
) {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "push {{r4-r7, lr}}",
        "ldr r12, [sp, #20]",       // count (the sixth argument, on the stack)
        "ldr r4, [r12]",
        "ldr r5, [r0, #44]",        // M
        "ldr r6, [r0, #40]",        // step
        "adds r7, r4, r6",
        "cmp r7, r5",
        "it hs",
        "subhs r7, r7, r5",
        "str r7, [r12]",            // (count + step) mod M
        "vmov lr, s0",              // e, while the phasor takes s0-s11
        "vldr s0, [r0, #48]",       // π/(2M)
        "lsls r6, r4, #3",
        "add r6, r6, r5",
        "lsrs r6, r6, #1",
        "udiv r6, r6, r5",          // q
        "lsls r7, r4, #2",
        "mls r7, r6, r5, r7",       // r = 4c − qM
        "vmov s1, r7",
        "vcvt.f32.s32 s1, s1",
        "vmul.f32 s1, s1, s0",      // x
        "movw r12, :lower16:{coeffs}",
        "movt r12, :upper16:{coeffs}",
        "vldmia r12, {{s2-s9}}",    // S1 S2 S3 C1 C2 C3 C4 1
        "vmul.f32 s10, s1, s1",
        "vmla.f32 s3, s10, s4",
        "vmla.f32 s2, s10, s3",
        "vmul.f32 s11, s1, s10",
        "vmla.f32 s1, s11, s2",     // sin x
        "vmla.f32 s7, s10, s8",
        "vmla.f32 s6, s10, s7",
        "vmla.f32 s5, s10, s6",
        "vmla.f32 s9, s10, s5",     // cos x
        "and r6, r6, #3",
        "cmp r6, #1",
        "beq 11f",
        "cmp r6, #2",
        "beq 12f",
        "cmp r6, #3",
        "beq 13f",
        "vmov.f32 s2, s1",          // (cos, sin)
        "vmov.f32 s1, s9",
        "b 14f",
        "11:",
        "vneg.f32 s1, s1",          // (−sin, cos)
        "vmov.f32 s2, s9",
        "b 14f",
        "12:",
        "vneg.f32 s2, s1",          // (−cos, −sin)
        "vneg.f32 s1, s9",
        "b 14f",
        "13:",
        "vneg.f32 s2, s9",          // (sin, −cos)
        "14:",
        "ldrb r7, [r0, #52]",
        "cbnz r7, 15f",
        "vmov.f32 s3, s1",          // gap = base
        "vmov.f32 s4, s2",
        "b 16f",
        "15:",
        "vmul.f32 s3, s1, s1",      // gap = base²: c² − s², (c + c) s
        "vmls.f32 s3, s2, s2",
        "vadd.f32 s4, s1, s1",
        "vmul.f32 s4, s4, s2",
        "16:",
        "vmov s0, lr",              // e
        "ldr r12, [r0, #32]",       // runs (≥ 1)
        afc_channel!(),
        "1:",
        "ldrh r4, [r0, #0]",        // bank
        "ldrh r5, [r0, #2]",        // start
        "ldrh r7, [r0, #6]",        // extra rotations
        "cbz r7, 3f",
        "2:",
        "vmul.f32 s6, s1, s3",
        "vmls.f32 s6, s2, s4",
        "vmul.f32 s7, s2, s3",
        "vmla.f32 s7, s1, s4",
        "vmov.f32 s1, s6",
        "vmov.f32 s2, s7",
        "subs r7, r7, #1",
        "bne 2b",
        "3:",
        "ldrh r7, [r0, #4]",        // len
        "adds r0, r0, #8",
        "ldr lr, [r1, r4, lsl #2]", // bank's learning constants
        "ldr r6, [r2, r4, lsl #2]", // bank's [p, q]
        "add r6, r6, r5, lsl #3",   // &pq[start]
        "add r5, lr, r5, lsl #4",   // &learning[start]
        "add lr, r3, r4, lsl #2",   // &accs[bank]
        "vldr s5, [lr]",
        "4:",
        "nanoservo_channel r5, r6, s1, s2, s6, s7",
        "subs r7, r7, #1",
        "beq 5f",
        "nanoservo_channel r5, r6, s6, s7, s1, s2",
        "subs r7, r7, #1",
        "bne 4b",
        "b 6f",
        "5:",
        "vmov.f32 s1, s6",
        "vmov.f32 s2, s7",
        "6:",
        "vstr s5, [lr]",
        "subs r12, r12, #1",
        "bne 1b",
        ".purgem nanoservo_channel",
        "pop {{r4-r7, pc}}",
        coeffs = sym PHASOR_COEFFS,
    )
}

/// The `f32` polynomial coefficients where [`afc_walk_kernel`] loads them (one `vldm`).
static PHASOR_COEFFS: [f32; 8] = F32_COEFFS;

/// [`portable::chain_summing`] for `C ≥ 1` controller and `NN ≥ 1` notch sections: one call
/// for both cascades.
#[allow(clippy::too_many_arguments)] // a chain's two cascades, its input, AFC addend and sum
#[inline(always)]
pub(super) fn chain_summing<const C: usize, const NN: usize>(
    controller: &SosCascade<f32, C>,
    old: &SosState<f32, C>,
    new: &mut SosState<f32, C>,
    notch: &SosCascade<f32, NN>,
    notch_state: &mut SosState<f32, NN>,
    x: f32,
    a: f32,
    sum: f32,
) -> (f32, f32) {
    // SAFETY: `old` is valid for reads and `new` (another object, `&mut`) for writes of the
    // `C` controller states, `notch_state` (`&mut`) for reads and writes of the `NN` notch
    // states; the kernel reads each notch state before it writes it.
    let out = unsafe {
        chain_summing_kernel::<C, NN>(controller, old, new, notch, x, a, sum, notch_state)
    };
    (out.y, out.sum)
}

/// The sections of [`cascade_summing_kernel`] for the controller (from `old` into `new`),
/// its output plus `a`, then the notch sections in place (`notch_state`, the fifth argument,
/// on the stack); the sum of every new register added to `sum` in that order.
///
/// # Safety
/// `C ≥ 1`, `NN ≥ 1`; `old` valid for reads and `new` for writes of `C` states (not
/// overlapping), `notch_state` for reads and writes of `NN` states.
#[allow(clippy::too_many_arguments)] // the AAPCS-VFP registers of the chain
#[unsafe(naked)]
unsafe extern "C" fn chain_summing_kernel<const C: usize, const NN: usize>(
    controller: *const SosCascade<f32, C>,
    old: *const SosState<f32, C>,
    new: *mut SosState<f32, C>,
    notch: *const SosCascade<f32, NN>,
    x: f32,
    a: f32,
    sum: f32,
    notch_state: *mut SosState<f32, NN>,
) -> Summed {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        "ldr r12, [sp]",            // notch state
        "vmov.f32 s13, s1",         // a
        "vmov.f32 s11, s2",         // sum
        summing_sections!(),
        // the controller, `s0` in
        summing_run!("{c}"),
        "vadd.f32 s0, s0, s13",     // its output + a
        // the notches in place, `s0` in
        "mov r0, r3",
        "mov r1, r12",
        "mov r2, r12",
        summing_run!("{nn}"),
        ".purgem nanoservo_even",
        ".purgem nanoservo_odd",
        "vmov.f32 s1, s11",
        "bx lr",
        c = const C,
        nn = const NN,
    )
}
