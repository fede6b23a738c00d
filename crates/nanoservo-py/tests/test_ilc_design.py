"""MIIC paper design functions: ETFE and DFDC FIR against an independent numpy computation
(numpy.fft), and the MIIC iteration (eq. (12)) against numpy and on a simulated loop."""

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns


def test_etfe_is_the_ratio_of_the_dfts():
    # rustfft vs numpy's pocketfft: each bin to ~N·ε relative of the record's energy; with
    # an MLS input every |IN(k)| = √(N+1) (flat), so the ratio is accurate to ~1e-12; 1e-9.
    x = ss.max_len_seq(12)[0] * 2.0 - 1.0  # 4095 samples of ±1
    y = ss.lfilter([0.0, 0.3, 0.2], [1.0, -0.7], np.tile(x, 3))[-len(x):]  # periodic steady state
    p = ns.etfe(y, x)
    ref = np.fft.fft(y) / np.fft.fft(x)
    assert p.dtype == np.complex128 and len(p) == len(x)
    assert np.max(np.abs(p - ref) / np.abs(ref)) <= 1e-9
    # in periodic steady state the ETFE is the transfer function at the bins
    _, h = ss.freqz([0.0, 0.3, 0.2], [1.0, -0.7], worN=2 * np.pi * np.arange(len(x)) / len(x))
    assert np.max(np.abs(p - h)) <= 1e-9 * np.max(np.abs(h))


def test_decoupler_etfe_and_fir_match_numpy():
    rng = np.random.default_rng(230)
    x = ss.max_len_seq(10)[0] * 2.0 - 1.0  # 1023
    direct = ss.lfilter([0.5, 0.2], [1.0, -0.5], np.tile(x, 3))[-len(x):]
    cross = ss.lfilter([0.0, 0.0, 0.1], [1.0, -0.3], np.tile(x, 3))[-len(x):]
    d = ns.decoupler_etfe(direct, x, cross, x)
    ref = (np.fft.fft(cross) / np.fft.fft(x)) / (np.fft.fft(direct) / np.fft.fft(x))
    assert np.max(np.abs(d - ref) / np.abs(ref)) <= 1e-9
    # eqs. (19)–(23): h(n) = w(n) · idft(D̂)((n − M/2) mod N), w periodic Hann of length M
    m = 60
    h = ns.decoupler_fir(d, m)
    di = np.real(np.fft.ifft(ref))
    w = 0.5 * (1 - np.cos(2 * np.pi * np.arange(m) / m))
    h_ref = w * di[(np.arange(m) - m // 2) % len(x)]
    assert np.max(np.abs(h - h_ref)) <= 1e-12
    # a flat D̂ = 0.5 gives the window-weighted delay of M/2: 0.5 at n = 30, 0 elsewhere
    flat = ns.decoupler_fir(np.full(256, 0.5 + 0j), m)
    assert flat[m // 2] == pytest.approx(0.5, abs=1e-14) and np.max(np.abs(np.delete(flat, m // 2))) < 1e-14
    with pytest.raises(ValueError, match="window length"):
        ns.decoupler_fir(d[:30], m)


def test_prbs_is_a_maximal_length_sequence():
    # the defining properties, checked in numpy: period 2^n − 1 with 2^(n−1) ones; circular
    # autocorrelation N at lag 0 and −1 at every other lag (so |DFT| = √(N+1) at every
    # nonzero bin: each ETFE bin excited equally).
    for bits in (8, 10, 12):
        s = ns.prbs(bits, 2.0)
        n = 2**bits - 1
        assert len(s) == n and np.sum(s > 0) == 2 ** (bits - 1) and set(np.unique(s)) == {-2.0, 2.0}
        b = s / 2.0
        acf = np.real(np.fft.ifft(np.abs(np.fft.fft(b)) ** 2))
        np.testing.assert_allclose(acf, np.r_[n, -np.ones(n - 1)], rtol=0, atol=1e-9)
        mag = np.abs(np.fft.fft(b))[1:]
        np.testing.assert_allclose(mag, np.sqrt(n + 1), rtol=1e-12)
    with pytest.raises(ValueError, match="bits"):
        ns.prbs(9)


def test_synchronous_average():
    r = np.r_[np.full(4, 9.0), np.tile([1.0, 2.0, 3.0, 4.0], 3) + np.r_[np.zeros(4), 0.3 * np.ones(4), -0.3 * np.ones(4)]]
    np.testing.assert_allclose(ns.synchronous_average(r, 4, 1, 3), [1, 2, 3, 4], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="record"):
        ns.synchronous_average(r, 4, 1, 10)
    # period · (skip + periods) beyond usize: refused, not wrapped into a huge allocation
    with pytest.raises(ValueError, match="record"):
        ns.synchronous_average(r, 2**40, 2**40, 2**30)


def miic_reference(r, u_prev, y_prev, fs, noise_rms, alpha=1.0, f_max=1000.0, nsr=1 - np.sqrt(0.5)):
    """Eq. (12) with the documented reading (Hann window of 2P, even bins, NSR selection)."""
    p = len(r)
    w = 0.5 * (1 - np.cos(2 * np.pi * np.arange(2 * p) / (2 * p)))
    uw, yw, rp = np.fft.fft(w * u_prev), np.fft.fft(w * y_prev), np.fft.fft(r)
    noise_bin = noise_rms * np.sqrt(np.sum(w * w))
    spec = np.zeros(p, complex)
    for m in range(p // 2 + 1):
        sel = m * fs / p <= f_max and abs(yw[2 * m]) > 0 and abs(rp[m]) > 0 and noise_bin < nsr * abs(rp[m])
        spec[m] = uw[2 * m] / yw[2 * m] * rp[m] if sel else alpha * rp[m]
    spec[p // 2 + 1:] = np.conj(spec[1:(p + 1) // 2][::-1])
    return np.real(np.fft.ifft(spec))


def triangle(p):
    t = np.arange(p) / p
    return np.where(t < 0.5, 4 * t - 1, 3 - 4 * t)


def loop(u, periods=40):
    """A closed loop y(k) = 0.8 y(k−1) + 0.2 u(k−1) (DC gain 1) driven by the periodic u to
    steady state; the last two periods."""
    y = ss.lfilter([0.0, 0.2], [1.0, -0.8], np.tile(u, periods))
    return np.tile(u, 2), y[-2 * len(u):]


def test_miic_update_equals_the_equation_in_numpy():
    # FFTs of 400 points, one division per bin: ~1e-13 of max|u|; 1e-10.
    fs, p = 10_000.0, 200
    r = triangle(p)
    u2, y2 = loop(r)
    y2 = y2 + np.random.default_rng(231).normal(0, 1e-3, len(y2))
    got = ns.miic_update(r, u2, y2, fs, noise_rms=1e-3)
    ref = miic_reference(r, u2, y2, fs, 1e-3)
    assert np.max(np.abs(got["u"] - ref)) <= 1e-10 * np.max(np.abs(ref))
    assert 0 < got["bins_updated"] < got["bins_total"] == p // 2 + 1


def test_miic_iterations_reduce_the_tracking_error():
    # MIIC paper / ilc tests: without noise one step inverts an LTI loop at every updated
    # harmonic (≤ 1 kHz here: 20 of 101 bins), so the error's in-band part drops to round-off
    # (1e-9 of |r|) after the first iteration and stays there; the total error drops to the
    # part of r above 1 kHz, which feedback alone tracks (≥ 5× smaller here).
    fs, p = 10_000.0, 200
    r = triangle(p)
    u = r.copy()  # u_0 = α r
    errs, inband = [], []
    for _ in range(4):
        u2, y2 = loop(u)
        e = r - y2[-p:]
        errs.append(np.sqrt(np.mean(e**2)))
        spec = np.fft.rfft(e)
        inband.append(np.max(np.abs(spec[: int(1000 * p / fs) + 1])) / np.max(np.abs(np.fft.rfft(r))))
        u = ns.miic_update(r, u2, y2, fs)["u"]
    print(f"MIIC rms error per iteration: {np.array(errs)}; in-band {np.array(inband)}")
    assert errs[1] < errs[0] / 5
    assert all(b <= a * (1 + 1e-9) for a, b in zip(errs[1:], errs[2:]))
    assert max(inband[1:]) <= 1e-9


def test_miic_bad_lengths():
    with pytest.raises(ValueError, match="u_prev"):
        ns.miic_update(np.ones(10), np.ones(10), np.ones(20), 1000.0)
