//! Pseudo-random binary sequences (maximal-length LFSR) for the two-run ETFE experiment of
//! Fig. 3 ("PRBS with white spectrum"). A maximal-length sequence of `2^n − 1` samples has a
//! flat magnitude spectrum at every nonzero DFT bin of its period, so each bin of the ETFE
//! (eqs. 14–16) is excited equally and none is zero.

use super::DesignError;
use std::vec::Vec;

/// Feedback taps (1-based bit positions) of maximal-length Fibonacci LFSRs (Xilinx XAPP052).
const TAPS: [(u32, [u32; 4]); 5] = [
    (8, [8, 6, 5, 4]),
    (10, [10, 7, 0, 0]),
    (12, [12, 6, 4, 1]),
    (14, [14, 5, 3, 1]),
    (16, [16, 15, 13, 4]),
];

/// One period (`2^bits − 1` samples) of a ±`amplitude` maximal-length sequence, from the
/// all-ones seed. `bits` ∈ {8, 10, 12, 14, 16}; the paper's design uses a 12-bit sequence
/// (4095 samples, 0.41 s at 10 kHz) in our reproduction.
///
/// ```
/// let s = ilc::design::prbs::mls(12, 2.0)?;
/// assert_eq!(s.len(), 4095);
/// assert_eq!(s.iter().filter(|&&v| v > 0.0).count(), 2048); // 2^(n-1) ones
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn mls(bits: u32, amplitude: f64) -> Result<Vec<f64>, DesignError> {
    let taps = TAPS
        .iter()
        .find(|(b, _)| *b == bits)
        .map(|(_, t)| *t)
        .ok_or(DesignError::InvalidParameter {
            what: "bits",
            value: f64::from(bits),
            rule: "must be one of 8, 10, 12, 14, 16",
        })?;
    if !amplitude.is_finite() || amplitude <= 0.0 {
        return Err(DesignError::InvalidParameter {
            what: "amplitude",
            value: amplitude,
            rule: "must be finite and > 0",
        });
    }
    let len = (1usize << bits) - 1;
    let mask = (1u32 << bits) - 1;
    let mut s: u32 = mask;
    let mut out = Vec::with_capacity(len);
    for _ in 0..len {
        out.push(if s & 1 == 1 { amplitude } else { -amplitude });
        let fb = taps
            .iter()
            .filter(|&&t| t > 0)
            .fold(0, |acc, &t| acc ^ (s >> (bits - t)));
        s = ((s >> 1) | ((fb & 1) << (bits - 1))) & mask;
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::design::dft;

    /// Maximal length: the sequence's period is exactly 2^n − 1 (its circular
    /// autocorrelation is N at lag 0 and −1 at every other lag, times amplitude²), and the
    /// spectrum is flat: |X(k)|² = (N + 1) a² for every k ≠ 0.
    #[test]
    fn mls_is_maximal_length_with_flat_spectrum() {
        for bits in [8, 10, 12] {
            let s = mls(bits, 1.0).unwrap();
            let n = s.len();
            for lag in [1, 2, 3, n / 2, n - 1] {
                let r: f64 = (0..n).map(|i| s[i] * s[(i + lag) % n]).sum();
                assert_eq!(r, -1.0, "bits {bits} lag {lag}");
            }
            let x = dft(&s);
            for v in &x[1..] {
                assert!((v.norm_sqr() - (n + 1) as f64).abs() < 1e-6 * n as f64);
            }
        }
    }
}
