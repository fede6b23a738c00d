//! AFC design (host side): the tick constants of `afc_core`'s channels and banks from `λ`,
//! `θ` and frequencies, their LTI equivalents (eq. (14)), and the phase `θ` of each channel
//! from frequency responses of the loop (AFC-DISO paper, eqs. (15), (20), (21)).
//!
//! A run-time channel holds only `λ cos θ`, `λ sin θ` and an integer phase step/period
//! (`afc_core::afc`); everything with trigonometry or root finding is here, in `f64`.
//!
//! # Which `θ` makes a channel converge (derived from this crate's AFC)
//! A channel with learn-then-output ordering is exactly eq. (14); its impulse response is
//! `h(n) = λ cos(ωTn − θ)` (module `afc_core::afc`), so near its pole `z = e^{jω₀T}`
//!
//! ```text
//! F(z) ≈ (λ/2) e^{−jθ} / (1 − e^{jω₀T} z^{-1}).
//! ```
//!
//! Let `G(z)` be the transfer from the bank's output to `−e` with the rest of the loop closed
//! (`e = e₀ − G u_a`, `u_a = F e`, so `e = e₀ / (1 + G F)`). The phasor `U` of the channel's
//! output then evolves as `U ← U + (λ/2) e^{−jθ} G(e^{jω₀T}) (E₀ − …)`: for small `λ` it
//! converges iff `Re(e^{−jθ} G(e^{jω₀T})) > 0`, i.e.
//!
//! ```text
//! cos(θ − ∠G(e^{jω₀T})) > 0,        best damped (circle of G·F farthest from −1) at
//! θ = ∠G(e^{jω₀T}).
//! ```
//!
//! [`theta_for_path`] returns that `θ`, [`phase_mismatch`] and [`converges`] the criterion.
//! The sign is checked in a tiny closed loop in the tests
//! (`theta_for_path_converges_and_its_negative_diverges_in_a_delay_loop`).
//!
//! # The paper's formulas, as printed
//! - eq. (15) (previous scheme): `θ_ai = −∠[L_tp/(1 + L_tp)](e^{−jω_aiT})` — [`theta_eq15`];
//! - eqs. (20)/(21) (proposed): `θ_ali = −∠[P_dlp/(1 + L_lp)](e^{−jω_aliT})` (and `up`) —
//!   [`theta_eq20`].
//!
//! **The `e^{−jωT}` reading.** All responses here have real coefficients, so
//! `H(e^{−jωT}) = conj H(e^{jωT})` and `−∠H(e^{−jωT}) = +∠H(e^{jωT})`: eq. (15) as printed is
//! `θ = ∠T(e^{jωT})` with `T = L_tp/(1 + L_tp)` — the phase of the complementary sensitivity
//! with the sign "reversed in the usual way" by evaluating at the conjugate point. This
//! reproduces the signs of Table 5 (all negative: phase lag). It is also exactly the optimal
//! `θ` above for the previous scheme, whose path is `G = T` (output added to the error at the
//! controller input). The functions evaluate `H` at `−ωT` through
//! [`FrequencyResponse::freq_response`], which for real-coefficient blocks and for closures
//! over `P(s)` at `s = jω` (with `ω = ωT/T` taken signed) is the conjugate.
//!
//! For the proposed scheme the printed eqs. (20)/(21) are **not** the phase of the path of
//! either injection point: before the notch, `G = P_x N_x/(1 + L_tp)`; at the controller input,
//! `G = L_x/(1 + L_tp)` (module [`crate::miso`]). Eq. (20) uses neither the notch nor the
//! total loop; it equals the path of an injection at the plant input *of an isolated
//! single-actuator loop*. Use [`theta_for_path`] with [`crate::miso::afc_path`]
//! for the `θ` your injection point calls for.
//!
//! **What Table 6 is (found by recomputation, tests in `crate::diso`).** With the continuous
//! plants (no ZOH delay), eq. (20)/(21) as printed is ≈ 91° rms away from Table 6; with the
//! notch in the numerator, `θ = ∠[P_x N_x/(1 + L_x)](e^{jωT})` (i.e. [`theta_eq20`] called
//! with `Series(P_x, N_x)`), it is ≈ 11° rms, and the exact before-notch path
//! `∠[P_x N_x/(1 + L_tp)]` ≈ 13° rms. So Table 6 was designed for injection **before the
//! notch** (our default), ignoring the other actuator's loop; at the controller input its
//! phases are > 90° off at 30 and 50 Hz (and 210 Hz with the ZOH delay), i.e. those channels
//! diverge.
//!
//! # Plant discretization for `θ`
//! The papers README: Table 5 is matched to about 3° rms with the plant evaluated **without**
//! the ZOH half-sample delay (the continuous `P(jω)` of eqs. (1)–(2)) and to about 14° rms with
//! ZOH. The functions take any [`FrequencyResponse`]; this crate's tests evaluate both and
//! report the numbers (README "AFC phase design"). For a `θ` that matches the plant the
//! controller actually drives (ZOH + sampling), use the ZOH-discretized plant.

use afc_core::afc::{AfcBank, AfcChannel, AfcError, AfcLearning, Oscillator, MAX_PERIOD};
use afc_core::{Biquad, FilterError, FrequencyResponse};
use num_complex::Complex;
use num_traits::FloatConst;

/// The learning constants `λ cos θ`, `λ sin θ` of a channel with step size `lambda` (`λ > 0`,
/// dimensionless) and phase `theta_rad` (rad, any finite value), computed in `f64`.
///
/// Errors: [`AfcError::NonFinite`] (`"lambda"`, `"theta_rad"`), [`AfcError::NonPositiveStepSize`].
///
/// ```
/// // Table 5, i = 1: λ = 2.5e-3, θ = −11.23°
/// let l = diso_plant::afc::learning(2.5e-3, (-11.23f64).to_radians()).unwrap();
/// assert!((l.lambda_cos_theta() - 2.5e-3 * (-11.23f64).to_radians().cos()).abs() < 1e-18);
/// assert!(diso_plant::afc::learning(0.0, 0.0).is_err());
/// ```
pub fn learning(lambda: f64, theta_rad: f64) -> Result<AfcLearning<f64>, AfcError> {
    if !lambda.is_finite() {
        return Err(AfcError::NonFinite {
            what: "lambda",
            value: lambda,
        });
    }
    if !theta_rad.is_finite() {
        return Err(AfcError::NonFinite {
            what: "theta_rad",
            value: theta_rad,
        });
    }
    if lambda <= 0.0 {
        return Err(AfcError::NonPositiveStepSize { lambda });
    }
    let (s, c) = theta_rad.sin_cos();
    AfcLearning::new(lambda * c, lambda * s)
}

/// `(λ, θ)` (θ in rad, in `(−π, π]`) of a channel's learning constants.
///
/// ```
/// let l = diso_plant::afc::learning(2.5e-3, -0.2).unwrap();
/// let (lambda, theta) = diso_plant::afc::lambda_theta(&l);
/// assert!((lambda - 2.5e-3).abs() < 1e-18 && (theta + 0.2).abs() < 1e-15);
/// ```
pub fn lambda_theta<F: afc_core::Sample>(learning: &AfcLearning<F>) -> (f64, f64) {
    let c = learning.lambda_cos_theta().to_f64().unwrap_or(f64::NAN);
    let s = learning.lambda_sin_theta().to_f64().unwrap_or(f64::NAN);
    (c.hypot(s), s.atan2(c))
}

/// The channel at `harmonic` cycles per `period_samples` samples with step size `lambda` and
/// phase `theta_rad` (rad).
///
/// Errors: those of [`learning`] and [`Oscillator::new`].
///
/// ```
/// // 30 Hz at 2 kHz = 3rd harmonic of the 200-sample period of a 10 Hz reference
/// let ch = diso_plant::afc::channel(3, 200, 2.5e-3, (-43.26f64).to_radians()).unwrap();
/// assert_eq!(ch.oscillator().frequency_hz(2000.0), 30.0);
/// ```
pub fn channel(
    harmonic: u32,
    period_samples: u32,
    lambda: f64,
    theta_rad: f64,
) -> Result<AfcChannel<f64>, AfcError> {
    Ok(AfcChannel::new(
        Oscillator::new(harmonic, period_samples)?,
        learning(lambda, theta_rad)?,
    ))
}

/// The period `M` (samples) of which every frequency in `freqs_hz` is a whole harmonic at
/// `fs_hz`, and the harmonics: the smallest `M ≤ MAX_PERIOD` with `f_i M / fs` an integer
/// within `1e-9` (relative) for every `i` (continued fractions of `f_i/fs`, then the least
/// common multiple of the denominators). A 10 Hz reference at 2 kHz has `M = 200`; 17.3 Hz
/// alone at 2 kHz `M = 20 000`, harmonic 173.
///
/// Errors: [`AfcError::NonPositiveSampleRate`], [`AfcError::NonFinite`],
/// [`AfcError::FrequencyOutOfRange`] (`f ∉ (0, fs/2)`), [`AfcError::NoCommonPeriod`].
///
/// ```
/// let (m, h) = diso_plant::afc::period_of(&[20.0, 60.0, 100.0], 10_000.0).unwrap();
/// assert_eq!((m, h), (500, vec![1, 3, 5]));
/// assert_eq!(diso_plant::afc::period_of(&[17.3], 2000.0).unwrap(), (20_000, vec![173]));
/// assert!(diso_plant::afc::period_of(&[1000.0], 2000.0).is_err());
/// ```
pub fn period_of(freqs_hz: &[f64], fs_hz: f64) -> Result<(u32, Vec<u32>), AfcError> {
    if !fs_hz.is_finite() || fs_hz <= 0.0 {
        return Err(AfcError::NonPositiveSampleRate { fs_hz });
    }
    let mut m: u64 = 1;
    for &f in freqs_hz {
        if !f.is_finite() {
            return Err(AfcError::NonFinite {
                what: "freq_hz",
                value: f,
            });
        }
        if f <= 0.0 || 2.0 * f >= fs_hz {
            return Err(AfcError::FrequencyOutOfRange { freq_hz: f, fs_hz });
        }
        let q = smallest_denominator(f / fs_hz)
            .ok_or(AfcError::NoCommonPeriod { freq_hz: f, fs_hz })?;
        m = m / gcd(m, q) * q;
        if m > u64::from(MAX_PERIOD) {
            return Err(AfcError::NoCommonPeriod { freq_hz: f, fs_hz });
        }
    }
    // at least 3 samples per period (a harmonic below Nyquist needs M > 2h ≥ 2)
    let m = u32::try_from(m.max(3)).map_err(|_| AfcError::PeriodOutOfRange {
        period_samples: MAX_PERIOD,
    })?;
    let harmonics = freqs_hz
        .iter()
        .map(|&f| (f / fs_hz * f64::from(m)).round() as u32)
        .collect();
    Ok((m, harmonics))
}

/// The smallest `q ≤ MAX_PERIOD` with `q r` within `1e-9·max(1, q r)` of an integer: the
/// first such convergent of the continued fraction of `r`.
fn smallest_denominator(r: f64) -> Option<u64> {
    let (mut h0, mut h1) = (0.0f64, 1.0f64);
    let (mut k0, mut k1) = (1.0f64, 0.0f64);
    let mut x = r;
    for _ in 0..64 {
        let a = x.floor();
        let (h2, k2) = (a * h1 + h0, a * k1 + k0);
        if k2 > f64::from(MAX_PERIOD) {
            return None;
        }
        if k2 >= 1.0 && (k2 * r - h2).abs() <= 1e-9 * (k2 * r).max(1.0) {
            return Some(k2 as u64);
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = x - a;
        if frac == 0.0 {
            return None;
        }
        x = 1.0 / frac;
    }
    None
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// A bank of channels at `freqs_hz` (Hz, ascending) at `fs_hz`, on their common period
/// ([`period_of`]), with step sizes `lambdas` and phases `thetas_rad` (one per channel).
///
/// Errors: those of [`period_of`], [`channel`] and [`AfcBank::new`].
///
/// ```
/// let bank = diso_plant::afc::bank_hz::<4>(&[20.0, 60.0, 100.0], 10_000.0, &[1e-3; 3], &[0.0; 3]).unwrap();
/// assert_eq!((bank.len(), bank.period()), (3, 500));
/// ```
pub fn bank_hz<const N: usize>(
    freqs_hz: &[f64],
    fs_hz: f64,
    lambdas: &[f64],
    thetas_rad: &[f64],
) -> Result<AfcBank<f64, N>, AfcError> {
    let (m, harmonics) = period_of(freqs_hz, fs_hz)?;
    let channels = harmonics
        .iter()
        .zip(lambdas.iter().zip(thetas_rad))
        .map(|(&h, (&l, &t))| channel(h, m, l, t))
        .collect::<Result<Vec<_>, _>>()?;
    AfcBank::new(&channels)
}

/// The LTI equivalent eq. (14) of a channel,
/// `F_ai(z) = λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos(ωT) z^-1 + z^-2)`, as a `Biquad<f64>`
/// (`b = [λ cos θ, −λ cos(ωT+θ), 0]`, `a = [1, −2 cos ωT, 1]`, a1, a2 added). Exact for the
/// time-varying channel with leakage 0 and no amplitude limit, from zero state; its poles are
/// on the unit circle at `e^{±jωT}`.
///
/// ```
/// let ch = diso_plant::afc::channel(1, 4, 0.5, 0.0).unwrap(); // ωT = π/2
/// let bq = diso_plant::afc::lti_equivalent(&ch).unwrap();
/// assert!((bq.b()[0] - 0.5).abs() < 1e-15 && bq.b()[1].abs() < 1e-15);
/// assert!(bq.a()[1].abs() < 1e-15 && bq.a()[2] == 1.0);
/// ```
pub fn lti_equivalent<F: afc_core::Sample>(
    channel: &AfcChannel<F>,
) -> Result<Biquad<f64>, FilterError> {
    let wt = channel.oscillator().omega_t();
    let l = channel.learning();
    let c = l.lambda_cos_theta().to_f64().unwrap_or(f64::NAN);
    let s = l.lambda_sin_theta().to_f64().unwrap_or(f64::NAN);
    let (sw, cw) = wt.sin_cos();
    Biquad::new([c, -(c * cw - s * sw), 0.0], [1.0, -2.0 * cw, 1.0])
}

/// Every channel's [`lti_equivalent`] of a bank, in channel order.
pub fn lti_equivalents<F: afc_core::Sample, const N: usize>(
    bank: &AfcBank<F, N>,
) -> Result<Vec<Biquad<f64>>, FilterError> {
    (0..bank.len())
        .filter_map(|i| bank.channel(i))
        .map(|ch| lti_equivalent(&ch))
        .collect()
}

/// `A/(1 + L)`: a forward path `A` closed by the loop gain `L` (negative feedback).
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex, FrequencyResponse};
/// use diso_plant::afc::Feedback;
/// let l = FnResponse(|_w: f64| Complex::new(1.0, 0.0));
/// assert_eq!(Feedback { forward: l, loop_gain: l }.freq_response(0.3), Complex::new(0.5, 0.0));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Feedback<A, L> {
    /// the forward path `A` (from the injection point to `−e`, open loop)
    pub forward: A,
    /// the loop gain `L` of the closed loop
    pub loop_gain: L,
}

impl<F: afc_core::Sample, A: FrequencyResponse<F>, L: FrequencyResponse<F>> FrequencyResponse<F>
    for Feedback<A, L>
{
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let one = Complex::new(F::one(), F::zero());
        self.forward.freq_response(omega_t) / (one + self.loop_gain.freq_response(omega_t))
    }
}

/// Eq. (15) as printed: `θ = −∠[L_tp/(1 + L_tp)](e^{−jωT})` (rad), `omega_t = ωT` rad/sample,
/// `l_tp` the total open loop `L_tp = L_lp + L_up`. Equals `∠T(e^{jωT})` (module docs).
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::afc::theta_eq15;
/// // L = 2 z^-1: T(e^{jw}) = 2e^{-jw}/(1 + 2e^{-jw}); θ = ∠T(e^{jw})
/// let l = FnResponse(|w: f64| Complex::from_polar(2.0, -w));
/// let w = 0.4;
/// let t = Complex::from_polar(2.0, -w) / (1.0 + Complex::from_polar(2.0, -w));
/// assert!((theta_eq15(&l, w) - t.arg()).abs() < 1e-12);
/// ```
pub fn theta_eq15<F: afc_core::Sample, L: FrequencyResponse<F>>(l_tp: &L, omega_t: F) -> F {
    let t = Feedback {
        forward: l_tp,
        loop_gain: l_tp,
    };
    -t.freq_response(-omega_t).arg()
}

/// Eqs. (20)/(21) as printed: `θ = −∠[P_d/(1 + L)](e^{−jωT})` (rad) with `plant` the
/// actuator's discretized plant `P_dlp` (or `P_dup`) and `l_own` its own open loop `L_lp`
/// (or `L_up`), `omega_t = ωT` rad/sample. See the module docs for why this is not the path
/// of either injection point.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::afc::theta_eq20;
/// let p = FnResponse(|w: f64| Complex::from_polar(1.0, -w));
/// let l = FnResponse(|w: f64| Complex::from_polar(3.0, -w));
/// let w = 0.2;
/// let g = Complex::from_polar(1.0, -w) / (1.0 + Complex::from_polar(3.0, -w));
/// assert!((theta_eq20(&p, &l, w) - g.arg()).abs() < 1e-12);
/// ```
pub fn theta_eq20<F: afc_core::Sample, P: FrequencyResponse<F>, L: FrequencyResponse<F>>(
    plant: &P,
    l_own: &L,
    omega_t: F,
) -> F {
    let g = Feedback {
        forward: plant,
        loop_gain: l_own,
    };
    -g.freq_response(-omega_t).arg()
}

/// The optimal phase `θ = ∠G(e^{jωT})` (rad, in `(−π, π]`) of a channel at `omega_t`
/// rad/sample whose output reaches `−e` through `path` = `G` (module docs for the derivation).
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::afc::theta_for_path;
/// let g = FnResponse(|w: f64| Complex::from_polar(0.8, -3.0 * w)); // 0.8 z^-3
/// assert!((theta_for_path(&g, 0.5) + 1.5).abs() < 1e-12);
/// ```
pub fn theta_for_path<F: afc_core::Sample, G: FrequencyResponse<F>>(path: &G, omega_t: F) -> F {
    path.freq_response(omega_t).arg()
}

/// `θ − ∠G(e^{jωT})` wrapped to `[−π, π)` (rad): how far a channel's phase is from optimal.
/// A channel converges (small `λ`) iff `|mismatch| < π/2`.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::afc::phase_mismatch;
/// let g = FnResponse(|_w: f64| Complex::from_polar(1.0, 3.0));
/// assert!((phase_mismatch(&g, 0.1, -3.0) - (-6.0 + 2.0 * core::f64::consts::PI)).abs() < 1e-12);
/// ```
pub fn phase_mismatch<F: afc_core::Sample + FloatConst, G: FrequencyResponse<F>>(
    path: &G,
    omega_t: F,
    theta: F,
) -> F {
    wrap_pi(theta - theta_for_path(path, omega_t))
}

/// Whether a channel with phase `theta` (rad) at `omega_t` converges through `path` for small
/// `λ`: `cos(θ − ∠G(e^{jωT})) > 0` (module docs).
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::afc::converges;
/// let g = FnResponse(|w: f64| Complex::from_polar(1.0, -w));
/// assert!(converges(&g, 0.5, -0.5) && !converges(&g, 0.5, 2.5));
/// ```
pub fn converges<F: afc_core::Sample, G: FrequencyResponse<F>>(
    path: &G,
    omega_t: F,
    theta: F,
) -> bool {
    (theta - theta_for_path(path, omega_t)).cos() > F::zero()
}

/// `x` wrapped to `[−π, π)`.
///
/// ```
/// use diso_plant::afc::wrap_pi;
/// assert!((wrap_pi(3.0 * core::f64::consts::PI) + core::f64::consts::PI).abs() < 1e-12);
/// ```
pub fn wrap_pi<F: afc_core::Sample + FloatConst>(x: F) -> F {
    let two_pi = F::TAU();
    let y = (x + F::PI()) % two_pi;
    let y = if y < F::zero() { y + two_pi } else { y };
    y - F::PI()
}

/// The bank with every channel's `(λ, θ)` replaced by `lambdas_thetas` (θ in rad; same
/// harmonics, leakage and amplitude limits): apply a designed `θ` (and, for a redesign, `λ`).
///
/// Errors: those of [`learning`], [`AfcError::ChannelOutOfRange`] if the lengths differ.
///
/// ```
/// use diso_plant::afc::{channel, lambda_theta, redesign};
/// let bank = afc_core::AfcBank::<f64, 1>::new(&[channel(1, 200, 2.5e-3, 0.0).unwrap()]).unwrap();
/// let b2 = redesign(&bank, &[(2.5e-3, -0.2)]).unwrap();
/// assert!((lambda_theta(&b2.channels_learning()[0]).1 + 0.2).abs() < 1e-15);
/// assert!(redesign(&bank, &[(2.5e-3, f64::NAN)]).is_err());
/// ```
pub fn redesign<const N: usize>(
    bank: &AfcBank<f64, N>,
    lambdas_thetas: &[(f64, f64)],
) -> Result<AfcBank<f64, N>, AfcError> {
    if lambdas_thetas.len() != bank.len() {
        return Err(AfcError::ChannelOutOfRange {
            index: lambdas_thetas.len(),
            len: bank.len(),
        });
    }
    let mut out = *bank;
    for (i, (old, &(lambda, theta))) in bank
        .channels_learning()
        .iter()
        .zip(lambdas_thetas)
        .enumerate()
    {
        let mut l = learning(lambda, theta)?.with_leakage(old.leakage())?;
        if let Some(max) = old.max_amplitude() {
            l = l.with_max_amplitude(max)?;
        }
        out = out.with_channel_learning(i, l)?;
    }
    Ok(out)
}

/// The bank with every channel's phase replaced by `thetas_rad` (λ, leakage, limits kept).
///
/// ```
/// use diso_plant::afc::{channel, lambda_theta, rephase};
/// let bank = afc_core::AfcBank::<f64, 1>::new(&[channel(1, 200, 2.5e-3, 0.0).unwrap()]).unwrap();
/// let b2 = rephase(&bank, &[-0.2]).unwrap();
/// let (l, t) = lambda_theta(&b2.channels_learning()[0]);
/// assert!((l - 2.5e-3).abs() < 1e-18 && (t + 0.2).abs() < 1e-15);
/// ```
pub fn rephase<const N: usize>(
    bank: &AfcBank<f64, N>,
    thetas_rad: &[f64],
) -> Result<AfcBank<f64, N>, AfcError> {
    let lt: Vec<(f64, f64)> = bank
        .channels_learning()
        .iter()
        .zip(thetas_rad)
        .map(|(l, &t)| (lambda_theta(l).0, t))
        .collect();
    redesign(bank, &lt)
}
