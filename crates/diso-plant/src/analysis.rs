//! Frequency-domain analysis of discrete loops (design time, `f64`).
//!
//! Everything here is written against [`afc_core::FrequencyResponse<f64>`] only, so any block
//! (a biquad, a discretized plant, a whole loop built with `Series`/`Parallel`/`FnResponse`)
//! can be analysed. Frequencies are in Hz; `fs_hz` is the sample rate of the loop.
//!
//! # Definitions (negative feedback on the loop `L`)
//! - **Gain crossover**: a frequency where `|L| = 1` (0 dB). The **phase margin** is measured
//!   there: `PM = 180° + ∠L`, reported in `(−180°, 180°]`.
//! - **Phase crossover**: a frequency where `∠L = −180°` (mod 360°). The **gain margin** is
//!   measured there: `GM = −20·log10|L|` dB.
//! - With several crossings, [`Margins`] lists all of them and reports the **worst** one: the
//!   margin of smallest magnitude (closest to the critical point `−1`). When all margins are
//!   positive this is simply the smallest one. A negative gain margin at a phase crossover where
//!   `|L| > 1` means the loop loses stability if the gain is *reduced* by that much.
//! - No crossing of a kind: the margin is `f64::INFINITY` and the frequency `None`.
//!
//! # Phase unwrapping
//! There is one unwrapping function, [`unwrap_deg`]. Phases are unwrapped *from low frequency*:
//! the response is evaluated on an internal dense logarithmic grid that starts just above 0 Hz
//! (at [`LOW_FREQ_FRACTION`] × the highest frequency of interest), the first point takes its
//! principal value in `(−180°, 180°]`, and every later point is moved by a multiple of 360° to
//! be within 180° of its predecessor. Requested frequencies are merged into that grid, so even
//! a sparse request such as `10, 100, 300 Hz` gets the phase that is continuous from 0 Hz.

use crate::continuous::ContinuousResponse;
use afc_core::FrequencyResponse;
use num_complex::Complex;

/// The internal dense grids start at this fraction of their highest frequency (for a discrete
/// loop, of Nyquist): `1e-5 × 1000 Hz = 0.01 Hz` at `fs = 2 kHz`.
pub const LOW_FREQ_FRACTION: f64 = 1e-5;

/// Number of points of the logarithmic grid scanned by [`margins`] for crossings.
pub const MARGIN_GRID_POINTS: usize = 40_000;

/// Points per decade of the internal unwrapping grid of [`bode`] and [`bode_continuous`].
pub const BODE_POINTS_PER_DECADE: usize = 4_000;

/// Number of points of the linear grid scanned by [`sensitivity_peak`] before refining.
pub const SENSITIVITY_GRID_POINTS: usize = 20_001;

/// Tolerance (deg or dB) under which a grid point is taken to lie exactly on a crossing, e.g.
/// a phase of exactly −180° at Nyquist.
const ON_CROSSING_TOL: f64 = 1e-9;

/// One crossing of a loop's frequency response and the margin measured there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Frequency of the crossing, Hz.
    pub freq_hz: f64,
    /// The margin there: dB for a phase crossover (gain margin), degrees for a gain crossover
    /// (phase margin).
    pub margin: f64,
}

/// Stability margins of a negative-feedback loop `L` (see the module docs for definitions).
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Worst gain margin, dB: `−20·log10|L|` at the phase crossover of smallest `|GM|`.
    /// `f64::INFINITY` if the phase never crosses −180°.
    pub gain_margin_db: f64,
    /// Phase crossover (∠L = −180°) where [`Self::gain_margin_db`] is measured, Hz.
    pub phase_crossover_hz: Option<f64>,
    /// Worst phase margin, degrees in `(−180, 180]`: `180° + ∠L` at the gain crossover of
    /// smallest `|PM|`. `f64::INFINITY` if `|L|` never crosses 1.
    pub phase_margin_deg: f64,
    /// Gain crossover (|L| = 1) where [`Self::phase_margin_deg`] is measured, Hz.
    pub gain_crossover_hz: Option<f64>,
    /// Every phase crossover found, ascending in frequency, with its gain margin (dB).
    pub phase_crossovers: Vec<Crossing>,
    /// Every gain crossover found, ascending in frequency, with its phase margin (deg).
    pub gain_crossovers: Vec<Crossing>,
}

/// Magnitude (dB) and unwrapped phase (deg) at a list of frequencies.
#[derive(Clone, Debug, PartialEq)]
pub struct Bode {
    /// The requested frequencies, Hz, in the order given.
    pub freq_hz: Vec<f64>,
    /// `20·log10|H|`, dB.
    pub mag_db: Vec<f64>,
    /// `∠H`, degrees, unwrapped from 0 Hz (see the module docs).
    pub phase_deg: Vec<f64>,
}

/// Wraps an angle in degrees into `(−180, 180]`.
///
/// ```
/// use diso_plant::analysis::wrap_deg;
/// assert_eq!((wrap_deg(-180.0), wrap_deg(190.0), wrap_deg(-540.0)), (180.0, -170.0, 180.0));
/// ```
pub fn wrap_deg(deg: f64) -> f64 {
    let w = deg - 360.0 * (deg / 360.0).round();
    if w <= -180.0 {
        w + 360.0
    } else if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}

/// Unwraps a sequence of phases in degrees in place: every element after the first is moved by
/// a multiple of 360° so that it lies within 180° of its (already unwrapped) predecessor.
/// The first element is left as it is. This is the only unwrapping code of the crate.
///
/// ```
/// use diso_plant::analysis::unwrap_deg;
/// let mut p = [170.0, -170.0, -150.0, 175.0];
/// unwrap_deg(&mut p);
/// assert_eq!(p, [170.0, 190.0, 210.0, 175.0]);
/// ```
pub fn unwrap_deg(phases: &mut [f64]) {
    let mut prev: Option<f64> = None;
    for p in phases.iter_mut() {
        if let Some(q) = prev {
            *p = unwrap_near(*p, q);
        }
        prev = Some(*p);
    }
}

/// The angle congruent to `deg` (mod 360°) nearest to `reference`.
fn unwrap_near(deg: f64, reference: f64) -> f64 {
    reference + wrap_deg(deg - reference)
}

fn phase_deg(h: Complex<f64>) -> f64 {
    h.im.atan2(h.re).to_degrees()
}

fn mag_db(h: Complex<f64>) -> f64 {
    20.0 * h.norm().log10()
}

/// `n` logarithmically spaced points from `lo` to `hi` (both included, `lo, hi > 0`).
fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    let (l0, l1) = (lo.ln(), hi.ln());
    (0..n)
        .map(|i| {
            if i == n - 1 {
                hi
            } else {
                (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect()
}

/// Bisection for a sign change of `g` on `[a, b]` (`g(a)`, `g(b)` of opposite signs or one of
/// them zero). Returns the root to machine precision in `f`.
fn bisect(mut a: f64, mut b: f64, g: impl Fn(f64) -> f64) -> f64 {
    let mut ga = g(a);
    let gb = g(b);
    if ga == 0.0 {
        return a;
    }
    if gb == 0.0 {
        return b;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let gm = g(m);
        if gm == 0.0 {
            return m;
        }
        if (gm < 0.0) == (ga < 0.0) {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Picks the crossing of smallest `|margin|` (first one on ties).
fn worst(crossings: &[Crossing]) -> (f64, Option<f64>) {
    crossings
        .iter()
        .fold(None::<Crossing>, |best, c| match best {
            Some(b) if b.margin.abs() <= c.margin.abs() => Some(b),
            _ => Some(*c),
        })
        .map_or((f64::INFINITY, None), |c| (c.margin, Some(c.freq_hz)))
}

/// Gain and phase margins of the negative-feedback loop `l` sampled at `fs_hz`.
///
/// Scans [`MARGIN_GRID_POINTS`] log-spaced frequencies from `LOW_FREQ_FRACTION × fs/2` to
/// Nyquist (included), with the phase unwrapped from the lowest one, and refines every
/// crossing by bisection. A phase of exactly −180° at Nyquist (a real negative `L(−1)`) counts
/// as a phase crossover. Crossings below the grid's lowest frequency are not seen.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::analysis::margins;
/// // L = 0.5 z^-2: the phase reaches -180° at fs/4 where |L| = 0.5, so GM = 6.02 dB;
/// // |L| never crosses 1, so there is no phase margin.
/// let l = FnResponse(|w: f64| Complex::from_polar(0.5, -2.0 * w));
/// let m = margins(&l, 2000.0);
/// assert!((m.gain_margin_db - 20.0 * 2f64.log10()).abs() < 1e-9);
/// assert!((m.phase_crossover_hz.unwrap() - 500.0).abs() < 1e-6);
/// assert!(m.phase_margin_deg.is_infinite() && m.gain_crossover_hz.is_none());
/// ```
pub fn margins(l: &impl FrequencyResponse<f64>, fs_hz: f64) -> Margins {
    let nyq = 0.5 * fs_hz;
    let grid = log_grid(LOW_FREQ_FRACTION * nyq, nyq, MARGIN_GRID_POINTS);
    let resp: Vec<Complex<f64>> = grid.iter().map(|&f| l.freq_response_hz(f, fs_hz)).collect();
    let mut phase: Vec<f64> = resp.iter().map(|&h| phase_deg(h)).collect();
    unwrap_deg(&mut phase);
    let mag: Vec<f64> = resp.iter().map(|&h| mag_db(h)).collect();

    // Unwrapped phase at f, continued from a nearby grid phase `reference`.
    let phase_at =
        |f: f64, reference: f64| unwrap_near(phase_deg(l.freq_response_hz(f, fs_hz)), reference);
    let mag_at = |f: f64| mag_db(l.freq_response_hz(f, fs_hz));

    let mut gain_crossovers = Vec::new();
    let mut phase_crossovers = Vec::new();

    for i in 0..grid.len() {
        // --- gain crossovers: sign change of 20 log10 |L| on (f_{i-1}, f_i], or on f_0.
        let m1 = mag[i];
        let fc = if i == 0 {
            (m1.abs() < ON_CROSSING_TOL).then_some(grid[0])
        } else {
            let m0 = mag[i - 1];
            if m1.abs() < ON_CROSSING_TOL {
                Some(grid[i])
            } else if m0.abs() >= ON_CROSSING_TOL
                && (m0 < 0.0) != (m1 < 0.0)
                && m0.is_finite()
                && m1.is_finite()
            {
                Some(bisect(grid[i - 1], grid[i], mag_at))
            } else {
                None
            }
        };
        if let Some(fc) = fc {
            let pm = wrap_deg(180.0 + phase_at(fc, phase[i]));
            gain_crossovers.push(Crossing {
                freq_hz: fc,
                margin: pm,
            });
        }

        // --- phase crossovers: the unwrapped phase passes 360 n − 180 on (f_{i-1}, f_i].
        let p1 = phase[i];
        let on_target = |p: f64| {
            let t = 360.0 * ((p + 180.0) / 360.0).round() - 180.0;
            ((p - t).abs() < ON_CROSSING_TOL).then_some(t)
        };
        let fp = if i == 0 {
            on_target(p1).map(|_| grid[0])
        } else {
            let p0 = phase[i - 1];
            if on_target(p1).is_some() {
                Some(grid[i])
            } else if on_target(p0).is_some() {
                None
            } else {
                // the largest target 360n-180 below max(p0, p1); crossing if it exceeds min.
                let (lo, hi) = if p0 < p1 { (p0, p1) } else { (p1, p0) };
                let t = 360.0 * ((hi + 180.0) / 360.0).floor() - 180.0;
                if t > lo && t < hi {
                    let (f0, f1) = (grid[i - 1], grid[i]);
                    Some(bisect(f0, f1, |f| phase_at(f, p0) - t))
                } else {
                    None
                }
            }
        };
        if let Some(fp) = fp {
            let gm = -mag_at(fp);
            phase_crossovers.push(Crossing {
                freq_hz: fp,
                margin: gm,
            });
        }
    }

    let (gain_margin_db, phase_crossover_hz) = worst(&phase_crossovers);
    let (phase_margin_deg, gain_crossover_hz) = worst(&gain_crossovers);
    Margins {
        gain_margin_db,
        phase_crossover_hz,
        phase_margin_deg,
        gain_crossover_hz,
        phase_crossovers,
        gain_crossovers,
    }
}

/// Peak of the sensitivity `|S| = |1/(1 + L)|` over `[f_lo_hz, f_hi_hz]`: `(peak_db, at_hz)`.
///
/// Scans [`SENSITIVITY_GRID_POINTS`] linearly spaced frequencies and refines the largest one by
/// golden-section search between its grid neighbours. The band may be given in either order.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::analysis::sensitivity_peak;
/// // L = 0.5 z^-2: |S| peaks at 1/(1 - 0.5) = 2 (6.02 dB) where z^-2 = -1, i.e. at fs/4.
/// let l = FnResponse(|w: f64| Complex::from_polar(0.5, -2.0 * w));
/// let (db, at) = sensitivity_peak(&l, 2000.0, 100.0, 900.0);
/// assert!((db - 20.0 * 2f64.log10()).abs() < 1e-9 && (at - 500.0).abs() < 1e-4);
/// ```
pub fn sensitivity_peak(
    l: &impl FrequencyResponse<f64>,
    fs_hz: f64,
    f_lo_hz: f64,
    f_hi_hz: f64,
) -> (f64, f64) {
    let (lo, hi) = if f_lo_hz <= f_hi_hz {
        (f_lo_hz, f_hi_hz)
    } else {
        (f_hi_hz, f_lo_hz)
    };
    let s_db = |f: f64| {
        -20.0
            * (Complex::new(1.0, 0.0) + l.freq_response_hz(f, fs_hz))
                .norm()
                .log10()
    };
    let n = SENSITIVITY_GRID_POINTS;
    let step = (hi - lo) / (n - 1) as f64;
    let grid = |i: usize| if i == n - 1 { hi } else { lo + step * i as f64 };
    let (mut best_i, mut best) = (0, f64::NEG_INFINITY);
    for i in 0..n {
        let v = s_db(grid(i));
        if v > best || best.is_nan() {
            best = v;
            best_i = i;
        }
    }
    if step == 0.0 {
        return (best, lo);
    }
    // Golden-section maximisation on the bracket around the best grid point.
    let mut a = grid(best_i.saturating_sub(1));
    let mut b = grid((best_i + 1).min(n - 1));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (s_db(c), s_db(d));
    for _ in 0..100 {
        if (b - a).abs() <= 1e-12 * hi.max(1.0) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = s_db(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = s_db(d);
        }
    }
    let (f_ref, v_ref) = if fc > fd { (c, fc) } else { (d, fd) };
    // The grid point (possibly a band edge) wins if the refinement did not beat it.
    if v_ref >= best {
        (v_ref, f_ref)
    } else {
        (best, grid(best_i))
    }
}

/// Magnitude and phase of `eval(f)` at `freqs_hz`, the phase unwrapped along a dense log grid
/// from `LOW_FREQ_FRACTION × max(freqs)` merged with the requested frequencies.
fn bode_from(eval: impl Fn(f64) -> Complex<f64>, freqs_hz: &[f64]) -> Bode {
    let f_max = freqs_hz.iter().copied().fold(0.0_f64, f64::max);
    // Dense grid (frequency, index of the request or None), sorted by frequency.
    let mut pts: Vec<(f64, Option<usize>)> = Vec::new();
    if f_max > 0.0 {
        let lo = LOW_FREQ_FRACTION * f_max;
        let decades = (f_max / lo).log10();
        let n = (decades * BODE_POINTS_PER_DECADE as f64).ceil() as usize + 1;
        pts.extend(log_grid(lo, f_max, n).into_iter().map(|f| (f, None)));
    }
    pts.extend(freqs_hz.iter().enumerate().map(|(i, &f)| (f, Some(i))));
    pts.sort_by(|x, y| x.0.total_cmp(&y.0));

    let resp: Vec<Complex<f64>> = pts.iter().map(|&(f, _)| eval(f)).collect();
    let mut phase: Vec<f64> = resp.iter().map(|&h| phase_deg(h)).collect();
    // Requests at or below 0 Hz keep their principal phase; the unwrap starts above 0 Hz.
    let first_pos = pts.iter().position(|&(f, _)| f > 0.0).unwrap_or(pts.len());
    if let Some(tail) = phase.get_mut(first_pos..) {
        unwrap_deg(tail);
    }

    let mut mag_db_out = vec![f64::NAN; freqs_hz.len()];
    let mut phase_out = vec![f64::NAN; freqs_hz.len()];
    for ((&(_, req), &h), &p) in pts.iter().zip(&resp).zip(&phase) {
        if let Some(i) = req {
            if let (Some(m), Some(q)) = (mag_db_out.get_mut(i), phase_out.get_mut(i)) {
                *m = mag_db(h);
                *q = p;
            }
        }
    }
    Bode {
        freq_hz: freqs_hz.to_vec(),
        mag_db: mag_db_out,
        phase_deg: phase_out,
    }
}

/// Bode data of the discrete block `h` (sampled at `fs_hz`) at `freqs_hz`, phase unwrapped from
/// 0 Hz (see the module docs: an internal grid of [`BODE_POINTS_PER_DECADE`] points per decade
/// from `LOW_FREQ_FRACTION × max(freqs)` is merged with the requests). The requested
/// frequencies may be sparse and in any order.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::analysis::bode;
/// // Three samples of delay: the phase is -3·360°·f/fs, unwrapped well past -180°.
/// let h = FnResponse(|w: f64| Complex::from_polar(1.0, -3.0 * w));
/// let b = bode(&h, 2000.0, &[10.0, 100.0, 300.0, 900.0]);
/// assert!((b.phase_deg[3] - (-486.0)).abs() < 1e-9);
/// assert!(b.mag_db.iter().all(|m| m.abs() < 1e-12));
/// ```
pub fn bode(h: &impl FrequencyResponse<f64>, fs_hz: f64, freqs_hz: &[f64]) -> Bode {
    bode_from(|f| h.freq_response_hz(f, fs_hz), freqs_hz)
}

/// Bode data of the continuous model `g` at `freqs_hz` (Hz), phase unwrapped from 0 Hz by the
/// same code as [`bode`] (internal grid from `LOW_FREQ_FRACTION × max(freqs)`).
///
/// ```
/// use diso_plant::analysis::bode_continuous;
/// use diso_plant::Tf;
/// // 1/(s+1)^3: the phase passes -180° (at √3 rad/s) and tends to -270°.
/// let g = Tf::new(vec![1.0], vec![1.0, 3.0, 3.0, 1.0])?;
/// let b = bode_continuous(&g, &[0.01, 100.0]);
/// assert!(b.phase_deg[1] < -269.0 && b.phase_deg[1] > -270.0);
/// # Ok::<(), diso_plant::PlantError>(())
/// ```
pub fn bode_continuous(g: &impl ContinuousResponse, freqs_hz: &[f64]) -> Bode {
    bode_from(|f| g.response_hz(f), freqs_hz)
}

/// Nyquist data: `H(e^{j 2π f / fs})` at each of `freqs_hz`.
///
/// ```
/// use afc_core::{frequency::FnResponse, Complex};
/// use diso_plant::analysis::nyquist;
/// let h = FnResponse(|w: f64| Complex::from_polar(1.0, -w)); // one sample of delay
/// let v = nyquist(&h, 2000.0, &[500.0]);
/// assert!((v[0] - Complex::new(0.0, -1.0)).norm() < 1e-12);
/// ```
pub fn nyquist(h: &impl FrequencyResponse<f64>, fs_hz: f64, freqs_hz: &[f64]) -> Vec<Complex<f64>> {
    freqs_hz
        .iter()
        .map(|&f| h.freq_response_hz(f, fs_hz))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use afc_core::frequency::{poly_z_inv, FnResponse};
    use std::f64::consts::PI;

    const FS: f64 = 2000.0;

    /// L = k z^-1 / (1 - z^-1).
    fn integrator(k: f64) -> impl FrequencyResponse<f64> {
        FnResponse(move |w: f64| poly_z_inv(&[0.0, k], w) / poly_z_inv(&[1.0, -1.0], w))
    }

    /// Closed forms for L = k z^-1/(1 - z^-1): since 1 - e^{-jω} = 2j sin(ω/2) e^{-jω/2},
    /// L = k e^{-jω/2} / (2j sin(ω/2)), so |L| = k / (2 sin(ω/2)) and ∠L = -90° - ω/2.
    /// Phase crossover: ∠L = -180° at ω = π (Nyquist), |L| = k/2, GM = 20 log10(2/k).
    /// Gain crossover: sin(ω_c/2) = k/2, PM = 180° - 90° - ω_c/2 = 90° - asin(k/2).
    /// (The closed-loop pole is z = 1 - k: stable for 0 < k < 2, consistent with GM > 0.)
    #[test]
    fn discrete_integrator_margins_match_closed_form() {
        for k in [0.1, 0.5, 1.0, 1.5] {
            let m = margins(&integrator(k), FS);
            let gm = 20.0 * (2.0 / k).log10();
            let wc = 2.0 * (k / 2.0).asin();
            let pm = 90.0 - (k / 2.0).asin().to_degrees();
            assert!((m.gain_margin_db - gm).abs() < 1e-9, "k={k}: {m:?}");
            assert!((m.phase_crossover_hz.unwrap() - FS / 2.0).abs() < 1e-9);
            assert!((m.phase_margin_deg - pm).abs() < 1e-9, "k={k}: {m:?}");
            assert!((m.gain_crossover_hz.unwrap() - wc * FS / (2.0 * PI)).abs() < 1e-8);
            assert_eq!(m.gain_crossovers.len(), 1);
            assert_eq!(m.phase_crossovers.len(), 1);
        }
    }

    /// L = k z^-3: ∠L = -3ω reaches -180° at ω = π/3 and -540° at ω = π, |L| = k everywhere,
    /// so GM = -20 log10 k at both, the worst (first on a tie) at fs/6; no gain crossover.
    #[test]
    fn gain_delay_loop_has_known_gain_margin() {
        let l = FnResponse(|w: f64| Complex::from_polar(0.25, -3.0 * w));
        let m = margins(&l, FS);
        let gm = -20.0 * 0.25f64.log10();
        assert_eq!(m.phase_crossovers.len(), 2, "{m:?}");
        assert!((m.phase_crossovers[0].freq_hz - FS / 6.0).abs() < 1e-8);
        assert!((m.phase_crossovers[1].freq_hz - FS / 2.0).abs() < 1e-8);
        assert!((m.gain_margin_db - gm).abs() < 1e-9);
        assert!((m.phase_crossover_hz.unwrap() - FS / 6.0).abs() < 1e-8);
        assert!(m.phase_margin_deg == f64::INFINITY && m.gain_crossover_hz.is_none());
    }

    /// L = 2 z^-1: |L| = 2 everywhere (no gain crossover) and ∠L = -180° at Nyquist, so
    /// GM = -20 log10 2 = -6.02 dB: negative, as the closed-loop pole z = -2 is unstable.
    #[test]
    fn negative_gain_margin_is_reported_for_unstable_gain() {
        let l = FnResponse(|w: f64| Complex::from_polar(2.0, -w));
        let m = margins(&l, FS);
        assert!((m.gain_margin_db + 20.0 * 2f64.log10()).abs() < 1e-9);
        assert!((m.phase_crossover_hz.unwrap() - FS / 2.0).abs() < 1e-9);
    }

    /// A resonant loop with several gain crossovers: L = k z^-1/(1-z^-1) · R where R is a
    /// lightly damped resonance; the worst phase margin must be the smallest |PM| of the list.
    #[test]
    fn worst_margin_is_the_smallest_of_several_crossings() {
        let r = afc_core::Biquad::new([1.0, 0.0, 0.0], [1.0, -1.6, 0.95]).unwrap();
        let l = afc_core::frequency::Series(integrator(0.05), r);
        let m = margins(&l, FS);
        assert!(m.gain_crossovers.len() >= 2, "{m:?}");
        let min_abs = m
            .gain_crossovers
            .iter()
            .map(|c| c.margin.abs())
            .fold(f64::INFINITY, f64::min);
        assert_eq!(m.phase_margin_deg.abs(), min_abs);
        // every reported crossover really has |L| = 1 and the PM equals 180 + ∠L (mod 360)
        for c in &m.gain_crossovers {
            let h = l.freq_response_hz(c.freq_hz, FS);
            assert!((h.norm() - 1.0).abs() < 1e-9);
            assert!(wrap_deg(180.0 + phase_deg(h) - c.margin).abs() < 1e-9);
        }
        for c in &m.phase_crossovers {
            let h = l.freq_response_hz(c.freq_hz, FS);
            assert!(wrap_deg(phase_deg(h) + 180.0).abs() < 1e-7, "{c:?}");
            assert!((c.margin + mag_db(h)).abs() < 1e-9);
        }
    }

    /// For L = k z^-1/(1-z^-1), S = (1 - z^-1)/(1 - (1-k) z^-1); |S| grows monotonically to
    /// 2/(2-k) at Nyquist (band edge).
    #[test]
    fn sensitivity_peak_of_integrator_loop_is_at_nyquist() {
        let k = 0.5;
        let (db, at) = sensitivity_peak(&integrator(k), FS, 10.0, 1000.0);
        assert!((db - 20.0 * (2.0 / (2.0 - k)).log10()).abs() < 1e-9);
        assert!((at - 1000.0).abs() < 1e-6);
    }

    /// For L = k z^-2, |S| = 1/|1 + k e^{-2jω}| peaks at 1/(1-k) where ω = π/2 (fs/4).
    #[test]
    fn sensitivity_peak_of_delay_loop_is_interior_and_refined() {
        let k = 0.7;
        let l = FnResponse(move |w: f64| Complex::from_polar(k, -2.0 * w));
        let (db, at) = sensitivity_peak(&l, FS, 423.1, 611.7);
        assert!((db + 20.0 * (1.0 - k).log10()).abs() < 1e-9);
        assert!((at - FS / 4.0).abs() < 1e-4, "{at}");
    }

    #[test]
    fn unwrap_crosses_minus_180_continuously() {
        // principal values of a phase falling linearly from -100° to -400°
        let truth: Vec<f64> = (0..31).map(|i| -100.0 - 10.0 * i as f64).collect();
        let mut p: Vec<f64> = truth.iter().map(|&x| wrap_deg(x)).collect();
        assert!(p.iter().all(|&x| x > -180.0 && x <= 180.0));
        unwrap_deg(&mut p);
        for (a, b) in p.iter().zip(&truth) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    /// A lightly damped pole pair (phase falls through -90° to -180°) followed by two samples
    /// of delay: at sparse frequencies the phase must continue below -180°, not jump to +180°.
    #[test]
    fn bode_unwraps_sparse_frequencies_from_zero_hz() {
        let fs = FS;
        // z^-2 · (1 + a1 + a2) / (1 + a1 z^-1 + a2 z^-2), poles at r e^{±jθ}
        let (r, th): (f64, f64) = (0.99, 2.0 * PI * 200.0 / fs);
        let (a1, a2) = (-2.0 * r * th.cos(), r * r);
        let h = FnResponse(move |w: f64| {
            Complex::from_polar(1.0, -2.0 * w) * (1.0 + a1 + a2) / poly_z_inv(&[1.0, a1, a2], w)
        });
        let freqs = [10.0, 100.0, 300.0, 900.0];
        let b = bode(&h, fs, &freqs);
        // reference: unwrap along a very fine linear grid from 0 Hz
        let n = 200_000;
        let fine: Vec<f64> = (0..=n).map(|i| 1000.0 * i as f64 / n as f64).collect();
        let mut ph: Vec<f64> = fine
            .iter()
            .map(|&f| phase_deg(h.freq_response_hz(f, fs)))
            .collect();
        unwrap_deg(&mut ph);
        for (k, &f) in freqs.iter().enumerate() {
            let j = (f / 1000.0 * n as f64).round() as usize;
            assert!(
                (b.phase_deg[k] - ph[j]).abs() < 1e-9,
                "{f} Hz: {} vs {}",
                b.phase_deg[k],
                ph[j]
            );
            assert!((b.mag_db[k] - mag_db(h.freq_response_hz(f, fs))).abs() < 1e-12);
        }
        assert!(b.phase_deg[2] < -180.0 && b.phase_deg[3] < -300.0, "{b:?}");
        // unsorted requests give the same values
        let b2 = bode(&h, fs, &[900.0, 10.0, 300.0, 100.0]);
        assert_eq!(b2.phase_deg[0], b.phase_deg[3]);
        assert_eq!(b2.phase_deg[3], b.phase_deg[1]);
    }

    /// A continuous lightly damped mode times 1/(s+a)²: the phase falls past -180° at the
    /// resonance and tends to -360°; sparse requests agree with a fine unwrapped grid.
    #[test]
    fn bode_continuous_unwraps_past_minus_180() {
        let w0 = 2.0 * PI * 100.0;
        let a = 2.0 * PI * 20.0;
        let g = crate::Tf::new(
            vec![w0 * w0 * a * a],
            crate::poly::mul(&[1.0, 2.0 * 0.01 * w0, w0 * w0], &[1.0, 2.0 * a, a * a]),
        )
        .unwrap();
        let b = bode_continuous(&g, &[1.0, 150.0, 5000.0]);
        let truth = |f: f64| {
            let w = 2.0 * PI * f;
            let ph_mode = -(2.0 * 0.01 * w0 * w).atan2(w0 * w0 - w * w).to_degrees();
            let ph_pole = -2.0 * (w / a).atan().to_degrees();
            ph_mode + ph_pole
        };
        for (k, f) in [1.0, 150.0, 5000.0].into_iter().enumerate() {
            assert!((b.phase_deg[k] - truth(f)).abs() < 1e-9, "{f}: {b:?}");
        }
        assert!(b.phase_deg[2] < -350.0);
    }

    #[test]
    fn nyquist_is_the_plain_response() {
        let l = integrator(0.5);
        let v = nyquist(&l, FS, &[1000.0]);
        assert!((v[0] - Complex::new(-0.25, 0.0)).norm() < 1e-12);
    }
}
