//! Drift-free oscillator `(cos ωTk, sin ωTk)` from a wrapped integer phase count.
//!
//! A channel at harmonic `h` of a period of `M` samples has `ωT = 2π h / M` rad/sample,
//! exactly. Its phase is kept as an integer count `c(k) ∈ [0, M)` of `1/M` turns, advanced by
//! `h` each tick, `c(k+1) = (c(k) + h) mod M`: integer addition is exact, so
//! `c(k) = (h·k) mod M` for every `k` and the phase never drifts, however long the firmware
//! runs. `cos`/`sin` are evaluated each tick from the *wrapped* count alone, so their error
//! does **not** grow with `k`.
//!
//! **Evaluation: exact quadrant reduction + short polynomials.** The angle is the integer
//! fraction `c/M` of a turn, so the reduction to `[−π/4, π/4]` is done exactly in integers:
//! - nearest quadrant `q = round(4c/M) = ⌊(8c + M) / 2M⌋ ∈ 0..=4`: one `u32` division
//!   (`UDIV` on the Cortex-M4, no overflow for `M ≤ 2^28`, [`MAX_PERIOD`]);
//! - remainder `r = 4c − qM ∈ [−M/2, M/2]` in `1/(4M)` turn (fits `i32`);
//! - `x = r · π/(2M)` rad, `|x| ≤ π/4`: the only rounding of the reduction (one `i32 → F`
//!   conversion, the rounded constant `π/(2M)`, one multiply: `|Δx| ≤ 3·2^-24·π/4 = 1.4e-7`
//!   rad in `f32`).
//!
//! Then `(cos x, sin x)` is rotated by `q·π/2` (swap and sign changes, exact). On `|x| ≤ π/4`
//! the kernel is chosen from `F::epsilon()` (a compile-time constant after monomorphization):
//! - `f32` (and coarser): minimax polynomials in `u = x²`, Horner in `F`, no `mul_add` (a
//!   software call without an FMA unit; host and MCU round identically):
//!   `sin x ≈ x + x·u·(S1 + u (S2 + u S3))` (degree 7, relative error `≤ 3.8e-9`) and
//!   `cos x ≈ 1 + u (C1 + u (C2 + u (C3 + u C4)))` (degree 8, absolute error `≤ 5.4e-11`),
//!   both far below `f32`'s `2^-24`, so the result is limited by `f32` rounding (max error
//!   `< 2.5e-7` against `f64` over all octants, tested). The coefficients were fitted by a
//!   weighted Remez exchange on `[0, (π/4)²]` and agree with musl's `__cosdf` to 10 digits.
//! - `f64`: `F::sin_cos(x)` (std on the host; a simulator type, never run on the MCU), on
//!   `|x| ≤ π/4` accurate to about 1 ulp.
//!
//! A bank of harmonics of one period evaluates this once (or twice) per tick and reaches the
//! other harmonics by complex rotation ([`crate::afc::AfcBank`]).

use super::AfcError;
use crate::kernel::Sample;
use core::num::NonZeroU32;

/// Largest period in samples, `2^28` (so `8c + M` fits `u32` in the quadrant reduction):
/// 74 hours at 1 kHz, 1.5 hours at 50 kHz.
///
/// ```
/// assert_eq!(afc_core::afc::MAX_PERIOD, 268_435_456);
/// ```
pub const MAX_PERIOD: u32 = 1 << 28;

/// Oscillator parameters: harmonic `h` (phase step in counts/sample) of a period of `M`
/// samples (counts/turn), `ωT = 2π h / M` rad/sample. The state is the count `c ∈ [0, M)`
/// (a `u32`, kept by the channel or bank that owns the oscillator). 12 bytes in `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator<F> {
    step: u32,
    period: NonZeroU32,
    /// `π / (2M)` in rad per `1/(4M)` turn (the unit of the reduced remainder `r`)
    rad_per_quarter_count: F,
}

impl<F: Sample> Oscillator<F> {
    /// Harmonic `harmonic` of a period of `period_samples` samples:
    /// `ωT = 2π·harmonic/period_samples` rad/sample, exactly. Requires
    /// `3 ≤ period_samples ≤ MAX_PERIOD` and `0 < 2·harmonic < period_samples` (below Nyquist).
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// // 30 Hz = 3rd harmonic of a 10 Hz reference at 2 kHz (200-sample period)
    /// let osc = Oscillator::<f32>::new(3, 200).unwrap();
    /// assert_eq!((osc.harmonic(), osc.period()), (3, 200));
    /// assert!(Oscillator::<f32>::new(100, 200).is_err()); // Nyquist
    /// assert!(Oscillator::<f32>::new(1, 1 << 29).is_err()); // period too long
    /// ```
    pub fn new(harmonic: u32, period_samples: u32) -> Result<Self, AfcError> {
        let period = NonZeroU32::new(period_samples)
            .filter(|p| (3..=MAX_PERIOD).contains(&p.get()))
            .ok_or(AfcError::PeriodOutOfRange { period_samples })?;
        if harmonic == 0 || 2 * u64::from(harmonic) >= u64::from(period_samples) {
            return Err(AfcError::HarmonicOutOfRange {
                harmonic,
                period_samples,
            });
        }
        let rad = rad_per_quarter_count(period_samples)?;
        Ok(Self {
            step: harmonic,
            period,
            rad_per_quarter_count: rad,
        })
    }

    /// The harmonic `h` (phase step, counts/sample).
    pub fn harmonic(&self) -> u32 {
        self.step
    }

    /// The period `M` in samples (counts/turn).
    pub fn period(&self) -> u32 {
        self.period.get()
    }

    /// `ωT = 2π h / M` in rad/sample, as `f64` (for reports and design; not used by the tick).
    pub fn omega_t(&self) -> f64 {
        core::f64::consts::TAU * f64::from(self.step) / f64::from(self.period.get())
    }

    /// The frequency `fs · h / M` in Hz at sample rate `fs_hz` (Hz).
    pub fn frequency_hz(&self, fs_hz: f64) -> f64 {
        fs_hz * f64::from(self.step) / f64::from(self.period.get())
    }

    /// The same oscillator in another float type (`None` if `π/(2M)` does not fit).
    pub fn cast<G: Sample>(&self) -> Option<Oscillator<G>> {
        Oscillator::new(self.step, self.period.get()).ok()
    }

    /// `(cos ωTk, sin ωTk)` for the phase count `count = (h·k) mod M`. Error bounded
    /// independently of `k` (`f32`: `< 2.5e-7`, `f64`: `~1e-16`); exact at quarter turns.
    /// A count `≥ M` (impossible through [`advance`](Self::advance)) is reduced modulo `M`.
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// let osc = Oscillator::<f32>::new(1, 12).unwrap(); // ωT = π/6
    /// let (c, s) = osc.phasor(2); // ωTk = π/3
    /// assert!((c - 0.5).abs() < 2.5e-7 && (s - 0.866_025_4).abs() < 2.5e-7);
    /// assert_eq!(Oscillator::<f32>::new(1, 4).unwrap().phasor(1), (0.0, 1.0));
    /// ```
    #[inline(always)]
    pub fn phasor(&self, count: u32) -> (F, F) {
        phasor(count % self.period, self.period, self.rad_per_quarter_count)
    }

    /// `c → (c + h) mod M`, exactly (for `c < M`).
    #[inline(always)]
    pub fn advance(&self, count: &mut u32) {
        advance(count, self.step, self.period.get());
    }
}

/// `π/(2M)`, rad per count of the quarter-turn reduction, in `F` (no `f64` arithmetic on the
/// target: `π/2` rounded to `F`, divided by `M`, exact in `F` for `M ≤ 2^24`; at most one ulp
/// from the exact value).
pub(super) fn rad_per_quarter_count<F: Sample>(period_samples: u32) -> Result<F, AfcError> {
    let pi_2 = F::from(core::f64::consts::FRAC_PI_2);
    match (pi_2, F::from(period_samples)) {
        (Some(p), Some(m)) if m > F::zero() => Some(p / m),
        _ => None,
    }
    .filter(|v| v.is_finite() && *v > F::zero())
    .ok_or(AfcError::NotRepresentable { what: "π/(2M)" })
}

/// `c ← (c + step) mod M` for `c < M`, `step < M ≤ 2^28` (no overflow).
#[inline(always)]
pub(super) fn advance(count: &mut u32, step: u32, period: u32) {
    let next = count.wrapping_add(step);
    *count = if next >= period {
        next.wrapping_sub(period)
    } else {
        next
    };
}

/// The polynomials' coefficients in `f32` (`SIN_COEFFS`, `COS_COEFFS` rounded), as the `f32`
/// evaluation reads them: `S1 S2 S3 C1 C2 C3 C4 1` (the Arm kernel loads them in one `vldm`;
/// the firmware's `kernel_check` compares its phasors with [`phasor`]'s bits).
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
pub(crate) const F32_COEFFS: [f32; 8] = [
    SIN_COEFFS[0] as f32,
    SIN_COEFFS[1] as f32,
    SIN_COEFFS[2] as f32,
    COS_COEFFS[0] as f32,
    COS_COEFFS[1] as f32,
    COS_COEFFS[2] as f32,
    COS_COEFFS[3] as f32,
    1.0,
];

/// `(cos, sin)` of `2π count/period` for `count < period ≤ MAX_PERIOD` (module docs): the
/// exact quadrant reduction, then the short polynomials (or `sin_cos` for `f64`). (The Arm
/// walk kernel evaluates the same operations in assembly.)
#[inline(always)]
pub(crate) fn phasor<F: Sample>(
    count: u32,
    period: NonZeroU32,
    rad_per_quarter_count: F,
) -> (F, F) {
    let m = period.get();
    // Nearest quadrant q = round(4c/M) = ⌊(8c + M)/(2M)⌋ = ⌊⌊(8c + M)/2⌋/M⌋ ∈ 0..=4;
    // 8c + M < 9·2^28 < 2^32.
    let q = (count.wrapping_mul(8).wrapping_add(m) >> 1) / period;
    // r = 4c − qM ∈ [−M/2, M/2] in 1/(4M) turn: computed modulo 2^32 and reinterpreted, exact.
    let r = count.wrapping_mul(4).wrapping_sub(q.wrapping_mul(m)) as i32;
    // i32 → IEEE float never fails; the fallback only keeps this panic-free.
    let x = F::from(r).unwrap_or_else(F::zero) * rad_per_quarter_count; // |x| ≤ π/4
    let (cx, sx) = cos_sin_quarter(x);
    match q & 3 {
        0 => (cx, sx),
        1 => (-sx, cx),
        2 => (-cx, -sx),
        _ => (sx, -cx),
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
/// precision, else `F::sin_cos` (module docs). The branch is on constants and folds.
#[inline(always)]
fn cos_sin_quarter<F: Sample>(x: F) -> (F, F) {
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
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;

    use super::*;
    use core::f64::consts::TAU;
    use std::{eprintln, vec::Vec};

    /// Counts to check for period `m`: all of them if `m` is small, else the eight octant
    /// boundaries `⌊jM/8⌋ + {−2..2}` and `n` pseudo-random counts (xorshift64*).
    fn counts(m: u32, n: usize) -> Vec<u32> {
        let m64 = u64::from(m);
        if m <= 2_000_000 {
            return (0..m).collect();
        }
        let mut v: Vec<u32> = (0..8u64)
            .flat_map(|j| (0..5u64).map(move |d| ((j * m64 / 8 + m64 + d - 2) % m64) as u32))
            .collect();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..n {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            v.push((s.wrapping_mul(0x2545_F491_4F6C_DD1D) % m64) as u32);
        }
        v
    }

    /// Max `|cos − cos_ref|`, `|sin − sin_ref|` over `counts`, against std's `f64` `sin_cos` of
    /// the exact angle `2π c/M`; also which octants `⌊8c/M⌋` were visited.
    fn max_error<F: Sample>(osc: &Oscillator<F>, counts: &[u32]) -> (f64, [bool; 8]) {
        let m = osc.period();
        let (mut max, mut seen) = (0.0f64, [false; 8]);
        for &count in counts {
            let (co, si) = osc.phasor(count);
            let (es, ec) = (TAU * f64::from(count) / f64::from(m)).sin_cos();
            let err = (co.to_f64().unwrap() - ec)
                .abs()
                .max((si.to_f64().unwrap() - es).abs());
            max = max.max(err);
            seen[(8 * u64::from(count) / u64::from(m)) as usize] = true;
        }
        (max, seen)
    }

    fn oscillators<F: Sample>() -> Vec<Oscillator<F>> {
        let mut v: Vec<Oscillator<F>> = [3, 4, 5, 7, 8, 9, 16, 200, 1_000_003, MAX_PERIOD]
            .iter()
            .map(|&m| Oscillator::new(1, m).unwrap())
            .collect();
        v.push(Oscillator::new(21, 200).unwrap());
        v.push(Oscillator::new(173, 20_000).unwrap());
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
            let (err, seen) = max_error(&osc, &counts(osc.period(), 1_000_000));
            eprintln!(
                "f32 M {} h {}: max error {err:.3e}",
                osc.period(),
                osc.harmonic()
            );
            assert!(err < F32_BOUND, "M {}: {err:e}", osc.period());
            if osc.period() >= 8 {
                assert!(seen.iter().all(|&s| s), "M {}: {seen:?}", osc.period());
            }
            overall = overall.max(err);
        }
        eprintln!("f32 max error over all cases {overall:.3e}");
    }

    #[test]
    fn f64_cos_sin_within_2_5e_15_of_std_over_all_octants() {
        for osc in oscillators::<f64>() {
            let (err, seen) = max_error(&osc, &counts(osc.period(), 200_000));
            // the reference's own angle fl(fl(2π·c)/M), |a| < 2π, is off by up to
            // 3·2^-53·2π = 2.1e-15; the oscillator's reduction 3·2^-53·π/4 = 2.6e-16 and
            // kernel (~1 ulp) 1.1e-16: total 2.5e-15.
            assert!(err < 2.5e-15, "M {}: {err:e}", osc.period());
            if osc.period() >= 8 {
                assert!(seen.iter().all(|&s| s), "M {}: {seen:?}", osc.period());
            }
        }
    }

    #[test]
    fn quarter_turns_are_exact_f32() {
        for m in [4u32, 8, 200, 1_000_000, MAX_PERIOD] {
            let osc = Oscillator::<f32>::new(1, m).unwrap();
            let got: Vec<(f32, f32)> = (0..4u32).map(|j| osc.phasor(j * (m / 4))).collect();
            assert_eq!(
                got,
                [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)],
                "M {m}"
            );
        }
    }

    #[test]
    fn advance_wraps_exactly_and_the_count_is_h_k_mod_m() {
        let osc = Oscillator::<f32>::new(7, 200).unwrap();
        let mut c = 0u32;
        for k in 1..=10_000u64 {
            osc.advance(&mut c);
            assert_eq!(u64::from(c), 7 * k % 200);
        }
        let big = Oscillator::<f32>::new(MAX_PERIOD / 2 - 1, MAX_PERIOD).unwrap();
        let mut c = MAX_PERIOD - 1;
        big.advance(&mut c);
        assert_eq!(c, MAX_PERIOD / 2 - 2);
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

    #[test]
    fn rejects_periods_and_harmonics_out_of_range() {
        assert_eq!(
            Oscillator::<f32>::new(1, 2),
            Err(AfcError::PeriodOutOfRange { period_samples: 2 })
        );
        assert_eq!(
            Oscillator::<f32>::new(0, 200),
            Err(AfcError::HarmonicOutOfRange {
                harmonic: 0,
                period_samples: 200
            })
        );
        assert!(Oscillator::<f32>::new(u32::MAX, MAX_PERIOD).is_err());
    }
}
