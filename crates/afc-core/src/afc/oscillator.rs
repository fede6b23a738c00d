//! Drift-free oscillator `(cos ωTk, sin ωTk)` from a wrapped integer phase accumulator.
//!
//! The phase is kept as an integer count `c(k) ∈ [0, M)` of `1/M` turns and advanced by an
//! integer step `s` each tick, `c(k+1) = (c(k) + s) mod M`. Integer addition is exact, so
//! `c(k) = (s·k) mod M` for every `k`: the phase never drifts and its period is exactly that of
//! the quantized frequency `s/M` cycles/sample. `cos`/`sin` are evaluated each tick from the
//! *wrapped* count alone (no state but `c`), so the error does **not** grow with `k`.
//!
//! **Evaluation: exact quadrant reduction + short polynomials.** The angle is the integer
//! fraction `c/M` of a turn, so the reduction to `[−π/4, π/4]` is done exactly in integers:
//! - nearest quadrant `q = round(4c/M) ∈ 0..=4`, by comparing `c` with the precomputed
//!   `b_j = ⌈(2j−1)M/8⌉`, `j = 1..4` (`c ≥ b_j ⟺ 8c ≥ (2j−1)M`, exact; no division);
//! - remainder `r = 4c − qM ∈ [−M/2, M/2)` in `1/(4M)` turn. It fits `i32` for `M ≤ 2^32`,
//!   so it is computed exactly in wrapping `u32` arithmetic (mod `2^32`, `M = 2^32 ≡ 0`);
//! - `x = r · π/(2M)` rad, `|x| ≤ π/4`: the only rounding of the reduction (one `i32 → F`
//!   conversion, the rounded constant `π/(2M)` and one multiply: `|Δx| ≤ 3·2^-24·π/4 =
//!   1.4e-7` rad in `f32`).
//!
//! Then `(cos x, sin x)` is rotated by `q·π/2` (swap and sign changes, exact). On `|x| ≤ π/4`
//! the kernel is chosen from `F::epsilon()` (a compile-time constant after monomorphization):
//! - `F::epsilon() ≥ f32::EPSILON` (`f32`): minimax polynomials in `u = x²`, Horner in `F`,
//!   no `mul_add` (a software call without an FMA unit; host and MCU round identically):
//!   `sin x ≈ x + x·u·(S1 + u (S2 + u S3))` (degree 7, relative error `≤ 3.8e-9`) and
//!   `cos x ≈ 1 + u (C1 + u (C2 + u (C3 + u C4)))` (degree 8, absolute error `≤ 5.4e-11`).
//!   Both are far below `f32`'s `2^-24 = 6e-8`, so the result is limited by `f32` rounding
//!   (measured max error `1.1e-7` against `f64` over all octants, tested below). The
//!   smaller degrees are not enough: degree 5 for sine is `1.9e-6` relative (31 ulp), degree 6
//!   for cosine `3.2e-8` (half an ulp, on top of the rounding); degree 8 costs one
//!   multiply-add more. The coefficients were fitted by a weighted Remez exchange (relative
//!   error for `sin`, absolute for `cos`) on `[0, (π/4)²]` and agree with musl's `__cosdf`.
//! - otherwise (`f64`): `F::sin_cos(x)` (std/libm); on `|x| ≤ π/4` it needs no further
//!   reduction and is accurate to about 1 ulp, `~1e-16`.
//!
//! Why not a rotation recurrence re-seeded every `N` ticks: its cost is uneven (the re-seed
//! tick, and all channels of a bank re-seeding in the same tick) and it needs extra state. This
//! kernel costs the same every tick, a few tens of instructions on a Cortex-M4F, and needs no
//! lookup table.
//!
//! Two ways to set the frequency:
//! - [`Oscillator::from_period`]: `harmonic` cycles in `period_samples` samples, `M = period`,
//!   `s = harmonic`: exact, no frequency quantization. This is the natural choice for
//!   repetitive motion (a 10 Hz reference at 2 kHz has a 200-sample period; its harmonics are
//!   `harmonic = 1, 3, 5, …`).
//! - [`Oscillator::from_hz`]: `M = 2^32` ([`HZ_PHASE_MODULUS`]), `s = round(f/fs · 2^32)`. The
//!   frequency is quantized to `fs / 2^32` Hz (`4.66e-7` Hz at `fs = 2` kHz); the error is at
//!   most half of that, `|f_q − f| ≤ fs / 2^33` (`2.3e-7` Hz at 2 kHz), reported by
//!   [`Oscillator::frequency_hz`]. This is a (tiny, constant) frequency offset, not drift: the
//!   oscillator is exact for `f_q`, and an AFC channel tracks the resulting slow phase rotation
//!   of the disturbance through its learned `(p, q)`.
//!
//! Cost per tick: one 64-bit add/compare (advance), four `u32` compares, a multiply-subtract,
//! one `i32 → F` conversion, in `f32` 17 multiplies/adds (10 VMUL/VMLA on a Cortex-M4F), and
//! a 4-way swap/negate. Measured under QEMU: about 50 instructions of the 107 of an
//! `AfcChannel<f32>` tick (libm `sin_cos`: 2300).

use super::{from_f64, to_f64, AfcError};
use num_traits::Float;

/// Phase counts per turn used by [`Oscillator::from_hz`]: `2^32`.
///
/// ```
/// assert_eq!(afc_core::afc::HZ_PHASE_MODULUS, 4_294_967_296);
/// ```
pub const HZ_PHASE_MODULUS: u64 = 1 << 32;

/// Oscillator parameters: phase step `s` counts/sample out of a modulus of `M` counts/turn,
/// so `ωT = 2π s / M` rad/sample. State is an [`OscillatorState`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Oscillator<F> {
    step: u64,
    modulus: u64,
    /// `π / (2M)` in rad per `1/(4M)` turn (the unit of the reduced remainder `r`)
    rad_per_quarter_count: F,
    /// `b_j = ⌈(2j−1)M/8⌉`, `j = 1..4`: `c ≥ b_j ⟺ 8c ≥ (2j−1)M` (nearest quadrant of `c`)
    quadrant_bounds: [u32; 4],
    /// `ωT = 2π s / M` in rad/sample, computed in `f64`
    omega_t: f64,
}

/// Oscillator state: the wrapped phase count `c(k) = (s·k) mod M`, `c ∈ [0, M)`.
///
/// `Default` is phase 0 (`cos = 1`, `sin = 0`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OscillatorState {
    count: u64,
}

impl OscillatorState {
    /// Phase 0.
    ///
    /// ```
    /// assert_eq!(afc_core::afc::OscillatorState::new().count(), 0);
    /// ```
    pub const fn new() -> Self {
        Self { count: 0 }
    }

    /// The wrapped phase count `c(k) ∈ [0, M)` (units: `1/M` turn).
    pub const fn count(&self) -> u64 {
        self.count
    }
}

impl<F: Float> Oscillator<F> {
    /// `harmonic` cycles every `period_samples` samples: `ωT = 2π·harmonic/period_samples`
    /// rad/sample, exactly (no frequency quantization). Requires `0 < 2·harmonic < period`.
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// // 30 Hz = 3rd harmonic of a 10 Hz reference at 2 kHz (200-sample period)
    /// let osc = Oscillator::<f32>::from_period(3, 200).unwrap();
    /// assert!((osc.omega_t() - 2.0 * core::f64::consts::PI * 3.0 / 200.0).abs() < 1e-15);
    /// assert_eq!((osc.step(), osc.modulus()), (3, 200));
    /// assert!(Oscillator::<f32>::from_period(100, 200).is_err()); // Nyquist
    /// ```
    pub fn from_period(harmonic: u32, period_samples: u32) -> Result<Self, AfcError> {
        let (s, m) = (u64::from(harmonic), u64::from(period_samples));
        if s == 0 || 2 * s >= m {
            return Err(AfcError::HarmonicOutOfRange {
                harmonic,
                period_samples,
            });
        }
        Self::from_counts(s, m)
    }

    /// `freq_hz` at sample rate `fs_hz`, quantized to `fs/2^32` Hz (see the module docs).
    /// Requires finite values, `fs > 0` and `0 < f < fs/2` (also after quantization).
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// let osc = Oscillator::<f32>::from_hz(10.0, 2000.0).unwrap();
    /// assert_eq!(osc.step(), 21_474_836); // round(10/2000 · 2^32)
    /// let err_hz = osc.frequency_hz(2000.0) - 10.0;
    /// assert!(err_hz.abs() <= 2000.0 / 2f64.powi(33));
    /// assert!(Oscillator::<f32>::from_hz(1000.0, 2000.0).is_err());
    /// ```
    pub fn from_hz(freq_hz: F, fs_hz: F) -> Result<Self, AfcError> {
        let f = to_f64(super::finite(freq_hz, "freq_hz")?, "freq_hz")?;
        let fs = to_f64(super::finite(fs_hz, "fs_hz")?, "fs_hz")?;
        if fs <= 0.0 {
            return Err(AfcError::NonPositiveSampleRate { fs_hz: fs });
        }
        if f <= 0.0 || 2.0 * f >= fs {
            return Err(AfcError::FrequencyOutOfRange {
                freq_hz: f,
                fs_hz: fs,
            });
        }
        // f/fs ∈ (0, 1/2), so the product is in (0, 2^31) and the conversion cannot fail.
        let m = HZ_PHASE_MODULUS;
        let step = num_traits::ToPrimitive::to_u64(&Float::round(f / fs * 4_294_967_296.0))
            .ok_or(AfcError::NotRepresentable { what: "phase step" })?;
        if step == 0 {
            return Err(AfcError::FrequencyBelowResolution {
                freq_hz: f,
                resolution_hz: fs / 4_294_967_296.0,
            });
        }
        if 2 * step >= m {
            return Err(AfcError::FrequencyOutOfRange {
                freq_hz: f,
                fs_hz: fs,
            });
        }
        Self::from_counts(step, m)
    }

    fn from_counts(step: u64, modulus: u64) -> Result<Self, AfcError> {
        // u64 → f64 is exact for modulus ≤ 2^32.
        let m = modulus as f64;
        // ⌈(2j−1)M/8⌉ ≤ ⌈7·2^32/8⌉ < 2^32 for M ≤ 2^32: fits u32.
        let bound = |j: u64| {
            u32::try_from(((2 * j - 1) * modulus).div_ceil(8)).map_err(|_| {
                AfcError::NotRepresentable {
                    what: "quadrant bound",
                }
            })
        };
        Ok(Self {
            step,
            modulus,
            rad_per_quarter_count: from_f64(core::f64::consts::FRAC_PI_2 / m, "π/(2M)")?,
            quadrant_bounds: [bound(1)?, bound(2)?, bound(3)?, bound(4)?],
            omega_t: core::f64::consts::TAU * (step as f64) / m,
        })
    }

    /// Phase step `s` in counts/sample.
    pub const fn step(&self) -> u64 {
        self.step
    }

    /// Modulus `M` in counts/turn.
    pub const fn modulus(&self) -> u64 {
        self.modulus
    }

    /// The (quantized) `ωT = 2π s / M` in rad/sample, as `f64`.
    pub const fn omega_t(&self) -> f64 {
        self.omega_t
    }

    /// The (quantized) frequency `fs · s / M` in Hz at sample rate `fs_hz` (Hz).
    pub fn frequency_hz(&self, fs_hz: f64) -> f64 {
        fs_hz * (self.step as f64) / (self.modulus as f64)
    }

    /// `(cos ωTk, sin ωTk)` at the state's tick `k`. Error bounded independently of `k`
    /// (`f32`: `≤ 2.5e-7`, `f64`: `~1e-16`; see the module docs). Exact at multiples of a
    /// quarter turn.
    ///
    /// ```
    /// use afc_core::afc::{Oscillator, OscillatorState};
    /// let osc = Oscillator::<f32>::from_period(1, 4).unwrap(); // ωT = π/2
    /// let mut st = OscillatorState::new();
    /// osc.advance(&mut st);
    /// assert_eq!(osc.cos_sin(&st), (0.0, 1.0));
    /// let osc = Oscillator::<f32>::from_period(1, 12).unwrap(); // ωT = π/6
    /// let mut st = OscillatorState::new();
    /// osc.advance(&mut st);
    /// osc.advance(&mut st); // ωTk = π/3
    /// let (c, s) = osc.cos_sin(&st);
    /// assert!((c - 0.5).abs() < 2.5e-7 && (s - 0.866_025_4).abs() < 2.5e-7);
    /// ```
    #[inline]
    pub fn cos_sin(&self, state: &OscillatorState) -> (F, F) {
        // c < M ≤ 2^32: the truncation to u32 is exact.
        let c = state.count as u32;
        let [b1, b2, b3, b4] = self.quadrant_bounds;
        // Nearest quadrant q = round(4c/M) ∈ 0..=4 (exact: c ≥ b_j ⟺ 8c ≥ (2j−1)M).
        let q = u32::from(c >= b1) + u32::from(c >= b2) + u32::from(c >= b3) + u32::from(c >= b4);
        // r = 4c − qM ∈ [−M/2, M/2) in 1/(4M) turn. It fits i32, so computing it modulo 2^32
        // (wrapping u32, M = 2^32 ≡ 0) and reinterpreting as i32 is exact.
        let r = c
            .wrapping_mul(4)
            .wrapping_sub(q.wrapping_mul(self.modulus as u32)) as i32;
        // i32 → IEEE float (NumCast) never fails for f32/f64; a float type that could not
        // represent it degrades to the quadrant's centre rather than panicking.
        let x = F::from(r).unwrap_or_else(F::zero) * self.rad_per_quarter_count; // |x| ≤ π/4
        let (cx, sx) = cos_sin_quarter(x);
        // rotate by q·π/2
        match q & 3 {
            0 => (cx, sx),
            1 => (-sx, cx),
            2 => (-cx, -sx),
            _ => (sx, -cx),
        }
    }

    /// `k → k + 1`: `c ← (c + s) mod M`, exactly.
    #[inline]
    pub fn advance(&self, state: &mut OscillatorState) {
        let next = state.count + self.step; // both < 2^32: no overflow
        state.count = if next >= self.modulus {
            next - self.modulus
        } else {
            next
        };
    }
}

/// Minimax coefficients (weighted Remez on `u = x² ∈ [0, (π/4)²]`) of
/// `sin x ≈ x + x·u·(S1 + u (S2 + u S3))`, relative error `≤ 3.8e-9`.
const SIN_COEFFS: [f64; 3] = [
    -0.166_666_546_095_485_1,
    0.008_332_160_761_855_693,
    -0.000_195_152_831_916_992_7,
];

/// Minimax coefficients of `cos x ≈ 1 + u (C1 + u (C2 + u (C3 + u C4)))`, `u = x²`, absolute
/// error `≤ 5.4e-11` on `|x| ≤ π/4` (musl's `__cosdf` has the same to 10 digits).
const COS_COEFFS: [f64; 4] = [
    -0.499_999_997_251_082_8,
    0.041_666_623_324_349_6,
    -0.001_388_676_379_449_875_5,
    2.439_045_071_297_451_3e-5,
];

/// `(cos x, sin x)` for `|x| ≤ π/4` rad: the polynomials above when `F` has at most `f32`'s
/// precision, else `F::sin_cos` (see the module docs). The branch is on constants and folds.
#[inline]
fn cos_sin_quarter<F: Float>(x: F) -> (F, F) {
    // f64 → F for IEEE types never fails; the fallback only keeps this panic-free.
    let k = |v: f64| F::from(v).unwrap_or_else(F::zero);
    if F::epsilon() >= k(f64::from(f32::EPSILON)) {
        let [s1, s2, s3] = SIN_COEFFS;
        let [c1, c2, c3, c4] = COS_COEFFS;
        let u = x * x;
        let sin = x + x * u * (k(s1) + u * (k(s2) + u * k(s3)));
        let cos = F::one() + u * (k(c1) + u * (k(c2) + u * (k(c3) + u * k(c4))));
        (cos, sin)
    } else {
        let (sin, cos) = x.sin_cos();
        (cos, sin)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use core::f64::consts::TAU;
    use std::{eprintln, vec::Vec};

    /// Counts to check for modulus `m`: all of them if `m` is small, else the eight octant
    /// boundaries `⌊jM/8⌋ + {−2..2}` and `n` pseudo-random counts (xorshift64*).
    fn counts(m: u64, n: usize) -> Vec<u64> {
        if m <= 2_000_000 {
            return (0..m).collect();
        }
        let mut v: Vec<u64> = (0..8u64)
            .flat_map(|j| (0..5u64).map(move |d| (j * m / 8 + m + d - 2) % m))
            .collect();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..n {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            v.push(s.wrapping_mul(0x2545_F491_4F6C_DD1D) % m);
        }
        v
    }

    /// Max `|cos − cos_ref|`, `|sin − sin_ref|` over `counts`, against std's `f64` `sin_cos` of
    /// the exact angle `2π c/M`; also which octants `⌊8c/M⌋` were visited.
    fn max_error<F: Float>(osc: &Oscillator<F>, counts: &[u64]) -> (f64, [bool; 8]) {
        let m = osc.modulus();
        let (mut max, mut seen) = (0.0f64, [false; 8]);
        for &count in counts {
            let (co, si) = osc.cos_sin(&OscillatorState { count });
            let (es, ec) = (TAU * count as f64 / m as f64).sin_cos();
            let err = (co.to_f64().unwrap() - ec)
                .abs()
                .max((si.to_f64().unwrap() - es).abs());
            max = max.max(err);
            seen[(8 * count / m) as usize] = true;
        }
        (max, seen)
    }

    fn oscillators<F: Float>() -> Vec<Oscillator<F>> {
        let mut v: Vec<Oscillator<F>> = [3, 4, 5, 7, 8, 9, 16, 200, 1_000_003, u32::MAX]
            .iter()
            .map(|&m| Oscillator::from_period(1, m).unwrap())
            .collect();
        v.push(Oscillator::from_period(21, 200).unwrap());
        for f in [10.0, 210.123, 999.9] {
            v.push(Oscillator::from_hz(F::from(f).unwrap(), F::from(2000.0).unwrap()).unwrap());
        }
        v
    }

    /// `f32` bound, the sum of:
    /// - reduction `|Δx| ≤ 3·2^-24·π/4 = 1.40e-7` (rounded `i32 → f32`, `π/(2M)`, product);
    /// - polynomial `≤ 3.8e-9` (sin, relative) and `5.4e-11` (cos);
    /// - evaluation: the final add rounds to half an ulp of a value `< 1` (`2^-25 = 3.0e-8`),
    ///   the Horner terms, all `≤ 0.31` in magnitude, add `≤ 4` roundings of `2^-26`
    ///   (`6.0e-8`);
    /// - the `f64` reference, negligible.
    ///
    /// Total `≤ 2.34e-7`; asserted `< 2.5e-7` (about 2 ulp of 1 in `f32`).
    const F32_BOUND: f64 = 2.5e-7;

    #[test]
    fn f32_cos_sin_within_2_5e_7_of_f64_over_all_octants() {
        let mut overall = 0.0f64;
        for osc in oscillators::<f32>() {
            let (err, seen) = max_error(&osc, &counts(osc.modulus(), 1_000_000));
            eprintln!(
                "f32 M {} s {}: max error {err:.3e}",
                osc.modulus(),
                osc.step()
            );
            assert!(err < F32_BOUND, "M {}: {err:e}", osc.modulus());
            if osc.modulus() >= 8 {
                assert!(seen.iter().all(|&s| s), "M {}: {seen:?}", osc.modulus());
            }
            overall = overall.max(err);
        }
        eprintln!("f32 max error over all cases {overall:.3e}");
    }

    #[test]
    fn f64_cos_sin_within_2_5e_15_of_std_over_all_octants() {
        for osc in oscillators::<f64>() {
            let (err, seen) = max_error(&osc, &counts(osc.modulus(), 200_000));
            eprintln!(
                "f64 M {} s {}: max error {err:.3e}",
                osc.modulus(),
                osc.step()
            );
            // the reference's own angle fl(fl(2π·c)/M), |a| < 2π, is off by up to
            // 3·2^-53·2π = 2.1e-15; the oscillator's reduction 3·2^-53·π/4 = 2.6e-16 and
            // kernel (~1 ulp) 1.1e-16: total 2.5e-15.
            assert!(err < 2.5e-15, "M {}: {err:e}", osc.modulus());
            if osc.modulus() >= 8 {
                assert!(seen.iter().all(|&s| s), "M {}: {seen:?}", osc.modulus());
            }
        }
    }

    #[test]
    fn quarter_turns_are_exact_f32() {
        for m in [4u32, 8, 200, 1_000_000, 4_000_000_000] {
            let osc = Oscillator::<f32>::from_period(1, m).unwrap();
            let mut got = [(0.0f32, 0.0f32); 4];
            for (j, g) in got.iter_mut().enumerate() {
                *g = osc.cos_sin(&OscillatorState {
                    count: j as u64 * u64::from(m) / 4,
                });
            }
            assert_eq!(
                got,
                [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)],
                "M {m}"
            );
        }
    }

    #[test]
    fn polynomial_kernel_error_below_remez_bounds() {
        // The approximation error alone, in f64 arithmetic on the f64 coefficients.
        let (mut es, mut ec) = (0.0f64, 0.0f64);
        let n = 100_000;
        for i in 0..=n {
            let x = core::f64::consts::FRAC_PI_4 * f64::from(i) / f64::from(n);
            let u = x * x;
            let [s1, s2, s3] = SIN_COEFFS;
            let [c1, c2, c3, c4] = COS_COEFFS;
            let s = x + x * u * (s1 + u * (s2 + u * s3));
            let c = 1.0 + u * (c1 + u * (c2 + u * (c3 + u * c4)));
            if x > 0.0 {
                es = es.max((s / x.sin() - 1.0).abs());
            }
            ec = ec.max((c - x.cos()).abs());
        }
        eprintln!("polynomial error: sin {es:.3e} (relative), cos {ec:.3e}");
        assert!(es < 3.8e-9 && ec < 5.4e-11, "{es:e} {ec:e}");
    }
}
