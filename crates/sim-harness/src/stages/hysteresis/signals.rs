//! Reference signals of Section IV.A of the hysteresis paper and a deterministic noise source.

use crate::scenario_file::hysteresis::PrbsSettings;
use crate::stages::StageError;
use afc_core::{Biquad, Df2tState};
use diso_plant::{c2d, Tf};

/// A triangle wave of amplitude `amp` (µm) and frequency `freq` (Hz), starting at 0 going up,
/// with the windows `±blend·T` around each extremum replaced by the even quartic (the quintic
/// with zero odd coefficients) matching value, slope and curvature of the linear parts at the
/// window ends. Decision (the paper only says "10 % replaced by a smooth polynomial"): the
/// linear parts reach `amp (1 − 4·blend)` (4.5 µm of 5.0, as in the Fig. 4 caption), and the
/// smoothed peak is `amp (1 − 1.5·blend)` (4.8125 µm), below the nominal amplitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothedTriangle {
    /// Nominal amplitude, µm.
    pub amp: f64,
    /// Frequency, Hz.
    pub freq: f64,
    /// Half-window per extremum, fraction of the period (0 = sharp triangle).
    pub blend: f64,
}

impl SmoothedTriangle {
    /// The reference at time `t` (s), µm.
    pub fn value(&self, t: f64) -> f64 {
        let period = 1.0 / self.freq;
        let s = 4.0 * self.amp / period; // slope of the linear parts, µm/s
                                         // phase relative to the positive extremum at T/4: q in [−1/4, 3/4)
        let q = (t * self.freq).rem_euclid(1.0) - 0.25;
        // x: time from the nearest extremum (|x| ≤ T/4), sgn: which extremum
        let (x, sgn) = if q < 0.25 {
            (q * period, 1.0)
        } else {
            ((q - 0.5) * period, -1.0)
        };
        let d = self.blend * period;
        let v = if x.abs() < d && d > 0.0 {
            let c4 = s / (8.0 * d * d * d);
            let c2 = -3.0 * s / (4.0 * d);
            let c0 = self.amp - 3.0 * s * d / 8.0;
            c0 + c2 * x * x + c4 * x * x * x * x
        } else {
            self.amp - s * x.abs()
        };
        sgn * v
    }

    /// The smoothed peak, µm.
    pub fn peak(&self) -> f64 {
        self.amp * (1.0 - 1.5 * self.blend)
    }

    /// Samples per period at the sample rate `fs_hz` (rounded).
    pub fn period_samples(&self, fs_hz: f64) -> usize {
        (fs_hz / self.freq).round() as usize
    }
}

/// One stationary period of the filtered PRBS reference (µm) of `[hysteresis.prbs]` at sample
/// time `ts` (s): the Fibonacci LFSR `x^n + Σ x^t + 1` (taps `t`, bit `n − t` of the register
/// fed back), `2^n − 1` bits of `±amplitude` held `samples_per_bit` samples each, through the
/// second-order Butterworth at `filter_hz` discretized by Tustin (pre-warped at `filter_hz`),
/// run for `settle_periods + 1` periods so the returned one is the periodic steady state. The
/// paper's: `x^5 + x^3 + 1`, all ones, 1250 samples per bit (40 Hz at 50 kHz), 38 750 samples.
pub fn prbs_period(p: &PrbsSettings, ts: f64) -> Result<Vec<f64>, StageError> {
    let n_bits = (1usize << p.order) - 1;
    let mask: u32 = (1u32 << p.order) - 1;
    let mut reg: u32 = p.seed & mask;
    let mut bits = Vec::with_capacity(n_bits);
    for _ in 0..n_bits {
        let out = reg & 1;
        bits.push(if out == 1 {
            p.amplitude_um
        } else {
            -p.amplitude_um
        });
        let fb = p
            .taps
            .iter()
            .fold(0, |acc, &t| acc ^ (reg >> (p.order - t)))
            & 1;
        reg = (reg >> 1) | (fb << (p.order - 1));
    }
    let wn = std::f64::consts::TAU * p.filter_hz;
    let g = Tf::new(
        vec![wn * wn],
        vec![1.0, std::f64::consts::SQRT_2 * wn, wn * wn],
    )?;
    let d = c2d::tustin_tf(&g, ts, Some(p.filter_hz))?;
    let coef = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
    let (n, m) = (d.num(), d.den());
    let bq = Biquad::new(
        [coef(n, 0), coef(n, 1), coef(n, 2)],
        [coef(m, 0), coef(m, 1), coef(m, 2)],
    )
    .map_err(StageError::Filter)?;
    let mut st = Df2tState::default();
    let len = n_bits * p.samples_per_bit;
    let mut out = vec![0.0; len];
    for pass in 0..=p.settle_periods {
        for (k, o) in out.iter_mut().enumerate() {
            let x = bits[k / p.samples_per_bit];
            let y = bq.process(&mut st, x);
            if pass == p.settle_periods {
                *o = y;
            }
        }
    }
    Ok(out)
}

/// Deterministic Gaussian noise (xorshift64* and Box–Muller), standard deviation `sigma`.
#[derive(Clone, Debug)]
pub struct Gauss {
    state: u64,
    sigma: f64,
    spare: Option<f64>,
}

impl Gauss {
    /// Noise of standard deviation `sigma` from `seed` (nonzero seeds differ).
    pub fn new(sigma: f64, seed: u64) -> Self {
        Self {
            state: seed | 1,
            sigma,
            spare: None,
        }
    }
    fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        let v = self.state.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// The next sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt() * self.sigma;
        let th = std::f64::consts::TAU * u2;
        self.spare = Some(r * th.sin());
        r * th.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blended triangle (5 µm, 5 Hz, blend 0.025, sampled at 50 kHz): linear part reaches
    /// amp(1 − 4 blend), peak amp(1 − 1.5 blend), continuous at the window ends (the quartic
    /// matches value there).
    #[test]
    fn smoothed_triangle_shape() {
        const FS_HZ: f64 = 50_000.0;
        const TS: f64 = 1.0 / FS_HZ;
        let tri = SmoothedTriangle {
            amp: 5.0,
            freq: 5.0,
            blend: 0.025,
        };
        assert!(tri.value(0.0).abs() < 1e-12);
        assert!((tri.value(0.05) - tri.peak()).abs() < 1e-12);
        assert!((tri.value(0.15) + tri.peak()).abs() < 1e-12);
        let t_end = 0.05 + 0.025 * 0.2;
        let lin = 5.0 - 100.0 * (t_end - 0.05);
        assert!((tri.value(t_end) - lin).abs() < 1e-9);
        assert!((lin - 4.5).abs() < 1e-12);
        let n = tri.period_samples(FS_HZ);
        let max = (0..n)
            .map(|k| tri.value(k as f64 * TS))
            .fold(f64::MIN, f64::max);
        assert!((max - 4.8125).abs() < 1e-9);
    }

    #[test]
    fn gauss_has_the_requested_sigma() {
        let mut g = Gauss::new(5e-3, 7);
        let n = 200_000;
        let v: Vec<f64> = (0..n).map(|_| g.sample()).collect();
        let sd = crate::metrics::std_dev(&v);
        // standard error of a sample sd: sigma/sqrt(2n) = 0.16 %; allow 1 %
        assert!((sd / 5e-3 - 1.0).abs() < 0.01, "{sd}");
    }
}
