//! Periodic feed-forward playback: a fixed-capacity table read one sample per tick.
//!
//! The run-time half of iterative learning control (e.g. the MIIC of the MIIC paper, eq. 12):
//! the learned one-period signal is computed between trials (design time) and loaded into a
//! [`Playback`]; each tick returns the next sample and wraps at the period. `O(1)` per tick,
//! no allocation, never panics.

use crate::kernel::Sample;
use core::fmt;

/// Why a [`Playback`] table could not be loaded.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum PlaybackError {
    /// The table is empty (a period of 0 samples).
    Empty,
    /// The table is longer than the capacity `N`.
    TooLong {
        /// requested length, samples
        len: usize,
        /// capacity `N`, samples
        capacity: usize,
    },
    /// A sample is NaN or infinite.
    NonFinite {
        /// its index
        index: usize,
    },
}

impl fmt::Display for PlaybackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "playback table is empty: the period must be >= 1 sample"),
            Self::TooLong { len, capacity } => write!(
                f,
                "playback table of {len} samples exceeds the capacity N = {capacity}"
            ),
            Self::NonFinite { index } => {
                write!(f, "playback sample [{index}] is not finite (NaN or ±inf)")
            }
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for PlaybackError {}

/// A periodic table of `len ≤ N` samples (the period), played back from index 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback<F, const N: usize> {
    table: [F; N],
    len: usize,
}

/// Read position of a [`Playback`] (the index of the next sample). `Default` starts at the
/// beginning of the period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlaybackState {
    idx: usize,
}

impl PlaybackState {
    /// The index of the sample the next [`Playback::process`] returns.
    pub fn index(&self) -> usize {
        self.idx
    }
    /// Back to the start of the period.
    pub fn reset(&mut self) {
        self.idx = 0;
    }
}

impl<F: Sample, const N: usize> Playback<F, N> {
    /// A table holding `samples` (one period, `1 ≤ len ≤ N`, all finite).
    ///
    /// ```
    /// use afc_core::playback::{Playback, PlaybackState};
    /// let p = Playback::<f32, 8>::new(&[1.0, 2.0, 3.0]).unwrap();
    /// let mut s = PlaybackState::default();
    /// let y: Vec<f32> = (0..7).map(|_| p.process(&mut s, ())).collect();
    /// assert_eq!(y, [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0]);
    /// assert!(Playback::<f32, 2>::new(&[1.0, 2.0, 3.0]).is_err());
    /// ```
    pub fn new(samples: &[F]) -> Result<Self, PlaybackError> {
        let mut p = Self {
            table: [F::zero(); N],
            len: 1,
        };
        p.load(samples)?;
        Ok(p)
    }

    /// Replaces the table (between trials). On error the table is unchanged. A running
    /// [`PlaybackState`] beyond the new length wraps to 0 at its next read.
    pub fn load(&mut self, samples: &[F]) -> Result<(), PlaybackError> {
        if samples.is_empty() {
            return Err(PlaybackError::Empty);
        }
        if samples.len() > N {
            return Err(PlaybackError::TooLong {
                len: samples.len(),
                capacity: N,
            });
        }
        if let Some(index) = samples.iter().position(|v| !v.is_finite()) {
            return Err(PlaybackError::NonFinite { index });
        }
        for (t, &s) in self.table.iter_mut().zip(samples) {
            *t = s;
        }
        self.len = samples.len();
        Ok(())
    }

    /// The period, samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false` (a table holds at least one sample); for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The sample at `state`'s index; advances it (wrapping at the period).
    #[inline]
    pub fn process(&self, state: &mut PlaybackState, (): ()) -> F {
        if state.idx >= self.len {
            state.idx = 0;
        }
        let v = self.table.get(state.idx).copied().unwrap_or_else(F::zero);
        state.idx += 1;
        v
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn playback_wraps_at_the_period_and_reload_keeps_running() {
        let mut p = Playback::<f64, 4>::new(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        let mut s = PlaybackState::default();
        for _ in 0..3 {
            p.process(&mut s, ());
        }
        p.load(&[7.0, 8.0]).unwrap();
        // index 3 is beyond the new period: wraps
        assert_eq!(
            [
                p.process(&mut s, ()),
                p.process(&mut s, ()),
                p.process(&mut s, ())
            ],
            [7.0, 8.0, 7.0]
        );
    }

    #[test]
    fn playback_rejects_bad_tables_with_named_values() {
        assert_eq!(
            Playback::<f64, 4>::new(&[]).unwrap_err(),
            PlaybackError::Empty
        );
        let e = Playback::<f64, 2>::new(&[0.0; 3]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "playback table of 3 samples exceeds the capacity N = 2"
        );
        let mut p = Playback::<f64, 4>::new(&[1.0]).unwrap();
        assert_eq!(
            p.load(&[0.0, f64::NAN]).unwrap_err(),
            PlaybackError::NonFinite { index: 1 }
        );
        assert_eq!(p.len(), 1); // unchanged
    }
}
