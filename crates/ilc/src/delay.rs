//! The period ring of the period-preview decoupler: a fixed-capacity delay line of `C`
//! channels sharing one write position (one channel in [`crate::FirDecoupler`], both axes'
//! commands in [`crate::CoupledLoop`]), and the delay the preview form needs.

use crate::decoupler::DecouplerError;

/// `C` channels delayed by a run-time `delay ≤ L` samples. `Default` is rest (all zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DelayLine<F, const C: usize, const L: usize> {
    slots: [[F; C]; L],
    pos: usize,
}

impl<F: afc_core::Sample, const C: usize, const L: usize> Default for DelayLine<F, C, L> {
    fn default() -> Self {
        Self {
            slots: [[F::zero(); C]; L],
            pos: 0,
        }
    }
}

impl<F: afc_core::Sample, const C: usize, const L: usize> DelayLine<F, C, L> {
    /// Pushes `x` and returns the sample pushed `delay` calls earlier (zeros until then);
    /// `x` itself for `delay = 0`. The slot at `pos` holds `x(k − delay)`. The constructors
    /// keep `delay ≤ L`; a longer one would read zeros, never out of bounds.
    #[inline(always)]
    pub(crate) fn push(&mut self, delay: usize, x: [F; C]) -> [F; C] {
        if delay == 0 {
            return x;
        }
        let old = match self.slots.get_mut(self.pos) {
            Some(slot) => core::mem::replace(slot, x),
            None => [F::zero(); C],
        };
        self.pos += 1;
        if self.pos >= delay {
            self.pos = 0;
        }
        old
    }

    /// `true` if every stored sample is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.slots.as_flattened().iter().all(|v| v.is_finite())
    }
}

/// The delay of the period-preview form for an `m`-tap FIR and a trajectory of `period`
/// samples, `period − m/2`, checked against the capacity `l`.
///
/// Errors: [`DecouplerError::PeriodTooShort`] (`period ≤ m/2`),
/// [`DecouplerError::DelayTooLong`] (`period − m/2 > l`).
pub(crate) fn preview_delay(m: usize, l: usize, period: usize) -> Result<usize, DecouplerError> {
    let half = m / 2;
    if period <= half {
        return Err(DecouplerError::PeriodTooShort {
            period,
            min: half + 1,
        });
    }
    checked_delay(l, period - half)
}

/// `delay` if it fits the capacity `l`, else [`DecouplerError::DelayTooLong`].
pub(crate) fn checked_delay(l: usize, delay: usize) -> Result<usize, DecouplerError> {
    if delay > l {
        return Err(DecouplerError::DelayTooLong { delay, capacity: l });
    }
    Ok(delay)
}
