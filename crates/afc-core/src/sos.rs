//! Cascade of second-order sections with an overall gain, and its state.

use crate::biquad::{Biquad, Df2tState};
use crate::error::FilterError;
use crate::frequency::FrequencyResponse;
use crate::sample::finite_or_zero;
use num_complex::Complex;
use num_traits::Float;

/// `H(z) = gain · ∏_i H_i(z)`, `H_i` the [`Biquad`] sections in the order they are run.
///
/// The gain is applied at the output of the last section. Same sign convention as
/// [`Biquad`]; state in [`SosState`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "F: serde::Serialize + Copy",
        deserialize = "F: serde::Deserialize<'de> + Copy"
    ))
)]
pub struct SosCascade<F, const N: usize> {
    gain: F,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_array"))]
    sections: [Biquad<F>; N],
}

/// State of an `N`-section cascade: one [`Df2tState`] per section. `Default` is rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SosState<F, const N: usize> {
    sections: [Df2tState<F>; N],
}

impl<F: Float, const N: usize> Default for SosState<F, N> {
    fn default() -> Self {
        Self {
            sections: [Df2tState::default(); N],
        }
    }
}

impl<F: Float, const N: usize> SosState<F, N> {
    /// Back to the zero (rest) state.
    #[inline]
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The per-section states, in processing order.
    pub fn sections(&self) -> &[Df2tState<F>] {
        &self.sections
    }

    /// Largest register magnitude over all sections (NaN-propagating).
    pub fn max_abs(&self) -> F {
        max_abs(&self.sections)
    }

    /// `true` if every register is finite.
    pub fn is_finite(&self) -> bool {
        self.sections.iter().all(Df2tState::is_finite)
    }

    pub(crate) fn sections_mut(&mut self) -> &mut [Df2tState<F>; N] {
        &mut self.sections
    }
}

impl<F: Float, const N: usize> SosCascade<F, N> {
    /// A cascade `gain · sections[0] · sections[1] · ...`.
    ///
    /// Errors: [`FilterError::NonFinite`] (`what = "gain"`) for a NaN/inf gain.
    ///
    /// ```
    /// use afc_core::{Biquad, SosCascade};
    /// let lp = Biquad::first_order([0.5, 0.0], [1.0, -0.5]).unwrap(); // DC gain 1
    /// let sos = SosCascade::new(3.0, [lp, lp]).unwrap();
    /// assert_eq!(sos.gain(), 3.0);
    /// assert_eq!(sos.sections().len(), 2);
    /// assert!(SosCascade::new(f64::NAN, [lp]).is_err());
    /// ```
    pub fn new(gain: F, sections: [Biquad<F>; N]) -> Result<Self, FilterError> {
        if !gain.is_finite() {
            return Err(FilterError::NonFinite {
                what: "gain",
                index: 0,
            });
        }
        Ok(Self { gain, sections })
    }

    /// The sections, in processing order.
    pub fn sections(&self) -> &[Biquad<F>; N] {
        &self.sections
    }

    /// The overall gain (dimensionless), applied at the output.
    pub fn gain(&self) -> F {
        self.gain
    }

    /// Largest pole magnitude over all sections (0 for `N = 0`).
    pub fn max_pole_magnitude(&self) -> F {
        max_pole_magnitude(&self.sections)
    }

    /// Filters one sample through all sections; returns `gain · y_last`.
    ///
    /// Non-finite samples (crate policy): a NaN/±inf `x` is treated as 0; if the update would
    /// leave a non-finite value in any section's state or the output, the whole state is
    /// reset to zero and 0 is returned for this tick.
    ///
    /// ```
    /// use afc_core::{sos::SosState, Biquad, SosCascade};
    /// let delay = Biquad::new([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
    /// let sos = SosCascade::new(2.0, [delay, delay]).unwrap();
    /// let mut s = SosState::default();
    /// let y: Vec<f64> = [1.0, 0.0, 0.0].iter().map(|&x| sos.process(&mut s, x)).collect();
    /// assert_eq!(y, [0.0, 0.0, 2.0]);
    /// ```
    #[inline]
    pub fn process(&self, state: &mut SosState<F, N>, x: F) -> F {
        cascade_process(self.gain, &self.sections, &mut state.sections, x)
    }
}

impl<F: Float, const N: usize> FrequencyResponse<F> for SosCascade<F, N> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        cascade_response(self.gain, &self.sections, omega_t)
    }
}

/// Runs `x` through `sections` (paired with `states` by position), applies `gain`, and
/// enforces the non-finite policy on the whole cascade.
#[inline]
pub(crate) fn cascade_process<F: Float>(
    gain: F,
    sections: &[Biquad<F>],
    states: &mut [Df2tState<F>],
    x: F,
) -> F {
    let mut y = finite_or_zero(x);
    // Sum of every register and the output: non-finite iff any of them is (or the sum
    // overflows, within a factor of ~2N+1 of F::MAX). One predicted branch per tick.
    let mut check = F::zero();
    for (section, state) in sections.iter().zip(states.iter_mut()) {
        y = section.step(state, y);
        let [s1, s2] = state.registers();
        check = check + s1 + s2;
    }
    let y = gain * y;
    if (check + y).is_finite() {
        y
    } else {
        recover(states)
    }
}

/// The overflow branch of [`cascade_process`] (cold, see `Biquad::process`).
#[cold]
#[inline]
fn recover<F: Float>(states: &mut [Df2tState<F>]) -> F {
    states.iter_mut().for_each(Df2tState::reset);
    F::zero()
}

pub(crate) fn cascade_response<F: Float>(
    gain: F,
    sections: &[Biquad<F>],
    omega_t: F,
) -> Complex<F> {
    sections
        .iter()
        .fold(Complex::new(gain, F::zero()), |acc, s| {
            acc * s.freq_response(omega_t)
        })
}

pub(crate) fn max_pole_magnitude<F: Float>(sections: &[Biquad<F>]) -> F {
    sections
        .iter()
        .map(Biquad::max_pole_magnitude)
        .fold(F::zero(), |m, p| if p.is_nan() || p > m { p } else { m })
}

pub(crate) fn max_abs<F: Float>(states: &[Df2tState<F>]) -> F {
    states
        .iter()
        .map(Df2tState::max_abs)
        .fold(F::zero(), |m, p| if p.is_nan() || p > m { p } else { m })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use crate::testing::{dft_of_impulse_response, isclose};
    use std::vec::Vec;

    fn sections() -> [Biquad<f64>; 2] {
        let r1: f64 = 0.9;
        let r2: f64 = 0.7;
        [
            Biquad::new([1.0, 2.0, 1.0], [1.0, -2.0 * r1 * 0.5_f64.cos(), r1 * r1]).unwrap(),
            Biquad::new([0.3, -0.1, 0.05], [1.0, -2.0 * r2 * 1.5_f64.cos(), r2 * r2]).unwrap(),
        ]
    }

    #[test]
    fn sos_output_equals_sections_run_one_after_another_times_gain() {
        let [s0, s1] = sections();
        let sos = SosCascade::new(0.5, [s0, s1]).unwrap();
        let mut st = SosState::default();
        let (mut a, mut b) = (Df2tState::default(), Df2tState::default());
        for k in 0..300 {
            let x = (k as f64 * 0.13).sin() + 0.2;
            let y_ref = 0.5 * s1.process(&mut b, s0.process(&mut a, x));
            assert!(isclose(sos.process(&mut st, x), y_ref, 1e-15, 1e-15));
        }
    }

    #[test]
    fn sos_frequency_response_matches_impulse_response_dft() {
        let sos = SosCascade::new(0.5, sections()).unwrap();
        let mut st = SosState::default();
        let h: Vec<f64> = (0..3000)
            .map(|k| sos.process(&mut st, if k == 0 { 1.0 } else { 0.0 }))
            .collect();
        for i in 0..64 {
            let w = i as f64 * 0.049;
            let hw = sos.freq_response(w);
            assert!((dft_of_impulse_response(&h, w) - hw).norm() <= 1e-10 * hw.norm().max(1e-3));
        }
    }

    #[test]
    fn sos_max_pole_magnitude_is_worst_section() {
        let sos = SosCascade::new(1.0, sections()).unwrap();
        assert!(isclose(sos.max_pole_magnitude(), 0.9, 1e-14, 0.0));
        let empty = SosCascade::<f64, 0>::new(1.0, []).unwrap();
        assert_eq!(empty.max_pole_magnitude(), 0.0);
    }

    fn check_policy<F: Float + core::fmt::Debug>(sos: SosCascade<F, 2>, huge: F) {
        let input = |k: usize| F::from((k as f64 * 0.29).sin()).unwrap();
        let (mut st, mut st_ref) = (SosState::default(), SosState::default());
        for k in 0..100 {
            let bad = [F::nan(), F::infinity(), F::neg_infinity()];
            let (x, x_ref) = match k {
                10..=12 => (bad[k - 10], F::zero()),
                _ => (input(k), input(k)),
            };
            assert_eq!(sos.process(&mut st, x), sos.process(&mut st_ref, x_ref));
        }
        let mut st = SosState::default();
        for _ in 0..500 {
            sos.process(&mut st, huge);
            assert!(st.is_finite());
        }
        let mut st = SosState::default();
        let mut reset = false;
        for _ in 0..500 {
            sos.process(&mut st, F::max_value());
            assert!(st.is_finite());
            if st == SosState::default() {
                reset = true;
                break;
            }
        }
        assert!(reset);
        let mut fresh = SosState::default();
        for k in 0..50 {
            assert_eq!(
                sos.process(&mut st, input(k)),
                sos.process(&mut fresh, input(k))
            );
        }
    }

    #[test]
    fn sos_non_finite_input_is_zero_and_overflow_resets_f64() {
        check_policy(SosCascade::new(0.5, sections()).unwrap(), 1e300);
    }

    #[test]
    fn sos_non_finite_input_is_zero_and_overflow_resets_f32() {
        let [a, b] = sections();
        let sos = SosCascade::new(0.5_f32, [a.cast().unwrap(), b.cast().unwrap()]).unwrap();
        check_policy(sos, 1e38);
    }
}
