"""Design and analysis against independent references: scipy.signal (freqz,
cont2discrete, bilinear), python-control (margin), numpy (matched pole-zero by hand), and
the command line (`design notch --json`, `analyze c2d --json`)."""

import numpy as np
import pytest
import scipy.signal as ss
from scipy.optimize import minimize_scalar

import control
import nanoservo as ns

# AFC-DISO paper, Table 3a/3b (fs = 2 kHz): notch (f0, zeta_num, zeta_den) and the paper's
# 3-digit coefficients of row 1.
NOTCHES = [(112.0, 0.02, 0.4), (395.0, 0.02, 0.3), (610.0, 0.01, 0.2), (950.0, 0.05, 0.5)]


def matched_notch_by_hand(fs, f0, zn, zd):
    """z = e^{sT} for the roots of the analog numerator and denominator, DC gain 1."""
    w0, t = 2 * np.pi * f0, 1.0 / fs
    zeros = np.exp(np.roots([1.0, 2 * zn * w0, w0**2]) * t)
    poles = np.exp(np.roots([1.0, 2 * zd * w0, w0**2]) * t)
    b, a = np.real(np.poly(zeros)), np.real(np.poly(poles))
    return b * np.sum(a) / np.sum(b), a


def test_design_notch_equals_cli(cli_json):
    for f0, zn, zd in NOTCHES[:3]:
        b, a = ns.design_notch(2000.0, f0, zn, zd)
        j = cli_json("design", "notch", "--fs", 2000, "--f0", f0, "--zeta-num", zn, "--zeta-den", zd)
        assert list(b) == j["b"] and list(a) == j["a"]


def test_design_notch_paper_table3b_row1():
    b, a = ns.design_notch(2000.0, 112.0, 0.02, 0.4)
    np.testing.assert_allclose(b, [0.878, -1.64, 0.866], atol=0.005)  # 3 digits in the paper
    np.testing.assert_allclose(a, [1.0, -1.65, 0.755], atol=0.005)


def test_design_notch_response_matches_matched_z_by_hand():
    # The same analog notch discretized independently (numpy roots, exp, poly). Both
    # compute the same few roundings of exp/cos of ω0·T, so coefficients agree to ~1e-15
    # and the responses (freqz) to 1e-9 relative with margin, including at the notch where
    # |H| is smallest (the relative error is referred to max|H| = 1 near DC / Nyquist).
    rng = np.random.default_rng(10)
    cases = [(2000.0, *n) for n in NOTCHES] + [
        (fs, rng.uniform(0.01, 0.45) * fs, rng.uniform(0.001, 0.2), rng.uniform(0.2, 1.0))
        for fs in rng.uniform(1e3, 5e4, 20)
    ]
    worst = 0.0
    for fs, f0, zn, zd in cases:
        b, a = ns.design_notch(fs, f0, zn, zd)
        rb, ra = matched_notch_by_hand(fs, f0, zn, zd)
        w = np.linspace(0, np.pi, 2001)
        _, h = ss.freqz(b, a, worN=w)
        _, hr = ss.freqz(rb, ra, worN=w)
        worst = max(worst, np.max(np.abs(h - hr)) / np.max(np.abs(hr)))
    print(f"design_notch vs matched-z by hand (freqz): {worst:.3e}")
    assert worst <= 1e-9


def random_stable_tf(rng, order):
    """Real-coefficient stable G(s) with poles between 5 and 300 Hz (fs = 2 kHz below),
    relative degree ≥ 1."""
    poles = []
    while len(poles) < order:
        w, z = 2 * np.pi * rng.uniform(5, 300), rng.uniform(0.05, 0.9)
        if order - len(poles) >= 2:
            poles += [complex(-z * w, w * np.sqrt(1 - z * z)), complex(-z * w, -w * np.sqrt(1 - z * z))]
        else:
            poles.append(complex(-w, 0))
    den = np.real(np.poly(poles))
    num = rng.uniform(-1, 1, order) * den[-1]
    return num, den


def rel(x, ref):
    return np.max(np.abs(np.asarray(x) - ref)) / np.max(np.abs(ref))


def test_c2d_zoh_matches_cont2discrete():
    # Same algorithm (exp of the augmented matrix by scaling-and-squaring Padé); the
    # state-space -> polynomial step differs (Faddeev-LeVerrier vs scipy's ss2tf), costing
    # ~cond·1e-16 at these orders (measured up to ~1e-11): 1e-9 has margin.
    rng = np.random.default_rng(11)
    fs, worst = 2000.0, 0.0
    for order in (1, 2, 3, 4, 2, 3, 4, 4):
        num, den = random_stable_tf(rng, order)
        nd, dd = ns.c2d(num, den, fs, method="zoh")
        rn, rd, _ = ss.cont2discrete((num, den), 1 / fs, method="zoh")
        rn = np.ravel(rn)
        assert len(nd) == len(rn) and len(dd) == len(rd)
        worst = max(worst, rel(nd, rn / rd[0]), rel(dd, rd / rd[0]))
    print(f"c2d zoh vs cont2discrete: {worst:.3e}")
    assert worst <= 1e-9


def tustin_exact(num, den, k):
    """s = k (1 − w)/(1 + w), times (1 + w)^n, in exact rational arithmetic, normalized by
    the leading denominator coefficient; w = z^-1, ascending powers."""
    from fractions import Fraction

    n, k = len(den) - 1, Fraction(k)

    def mul(p, q):
        r = [Fraction(0)] * (len(p) + len(q) - 1)
        for i, x in enumerate(p):
            for j, y in enumerate(q):
                r[i + j] += x * y
        return r

    def subst(desc):
        acc = [Fraction(0)] * (n + 1)
        for i, c in enumerate(desc):
            j = len(desc) - 1 - i  # power of s
            p = [Fraction(c) * k**j]
            for _ in range(j):
                p = mul(p, [1, -1])
            for _ in range(n - j):
                p = mul(p, [1, 1])
            for m, v in enumerate(p):
                acc[m] += v
        return acc

    nn, dd = subst([float(v) for v in num]), subst([float(v) for v in den])
    return np.array([float(v / dd[0]) for v in nn]), np.array([float(v / dd[0]) for v in dd])


def test_c2d_tustin_matches_exact_substitution_and_scipy():
    # Against the exact (rational) substitution: ours is the same polynomial substitution in
    # f64, measured within a few ulps: 1e-12 relative. scipy.signal.bilinear (the same
    # substitution) within 1e-9. scipy.signal.cont2discrete(method="bilinear") goes through
    # the state space and is itself off the exact result by up to ~2e-9 on the 4th-order
    # cases here, so it is not the reference for Tustin.
    rng = np.random.default_rng(11)
    fs, worst = 2000.0, 0.0
    for order in (1, 2, 3, 4, 2, 3, 4, 4):
        num, den = random_stable_tf(rng, order)
        for fp in (None, 150.0):
            k = 2 * fs if fp is None else 2 * np.pi * fp / np.tan(np.pi * fp / fs)
            nd, dd = ns.c2d(num, den, fs, method="tustin", prewarp_hz=fp)
            en, ed = tustin_exact(num, den, k)
            worst = max(worst, rel(nd, en), rel(dd, ed))
            rn, rd = ss.bilinear(num, den, fs=k / 2)
            rn = np.r_[np.zeros(len(rd) - len(rn)), rn]
            assert rel(nd, rn / rd[0]) <= 1e-9 and rel(dd, rd / rd[0]) <= 1e-9
    print(f"c2d tustin vs exact substitution: {worst:.3e}")
    assert worst <= 1e-12


def test_c2d_matched_matches_by_hand():
    # G(s) built from known, well separated zeros and poles (5-400 Hz at fs = 2 kHz), so the
    # reference needs no root finding: z = e^{sT} of each, the zeros at s = ∞ at z = −1, the
    # DC gain matched. Ours finds the roots of the polynomials (backward-stable, well
    # conditioned here): 1e-9 relative on the coefficients.
    rng = np.random.default_rng(13)
    fs = 2000.0
    for n_poles, n_zeros in ((1, 0), (2, 0), (2, 1), (3, 1), (4, 2), (4, 3)):
        w = 2 * np.pi * np.sort(rng.uniform(5, 400, n_poles))
        poles = -w * rng.uniform(0.3, 1.5, n_poles)
        zeros = -2 * np.pi * rng.uniform(5, 400, n_zeros)
        num, den = 1e3 * np.atleast_1d(np.poly(zeros)), np.poly(poles)
        nd, dd = ns.c2d(num, den, fs, method="matched")
        pd_ = np.exp(poles / fs)
        zd = np.r_[np.exp(zeros / fs), -np.ones(n_poles - n_zeros)]
        rb, ra = np.atleast_1d(np.poly(zd)), np.poly(pd_)
        rb = rb * (np.polyval(num, 0) / np.polyval(den, 0)) * np.sum(ra) / np.sum(rb)
        assert rel(dd, ra) <= 1e-9, (n_poles, n_zeros)
        assert rel(nd, rb) <= 1e-9, (n_poles, n_zeros)


def test_freqresp_matches_freqz():
    rng = np.random.default_rng(14)
    fs = 2000.0
    f = np.r_[0.0, np.sort(rng.uniform(0.1, 1000.0, 200)), 1000.0]
    for b, a in [ns.design_notch(fs, 112.0, 0.02, 0.4)] + [
        ns.c2d(*random_stable_tf(rng, n), fs) for n in (2, 3, 4)
    ]:
        mag_db, phase_deg = ns.freqresp(b, a, fs, f)
        _, h = ss.freqz(b, a, worN=f, fs=fs)
        # |H| e^{j∠H} rebuilt from dB and degrees (ours unwrapped from 0 Hz) against freqz's
        # complex response. Evaluating B and A in f64 (n terms each) errs by at most
        # ~n·ε·Σ|b_k| and n·ε·Σ|a_k|, so H by (Σ|b| + |H|·Σ|a|)·n·ε / |A|: both
        # implementations stay within 4× that (a phase compared alone would be off by
        # rounding / |H| where |H| is tiny, a notch or a roll-off).
        ours = 10 ** (mag_db / 20) * np.exp(1j * np.radians(phase_deg))
        _, den_resp = ss.freqz(a, [1.0], worN=f, fs=fs)
        n = max(len(a), len(b))
        eps = np.finfo(float).eps
        bound = 4 * n * eps * (np.sum(np.abs(b)) + np.abs(h) * np.sum(np.abs(a))) / np.abs(den_resp)
        assert np.all(np.abs(ours - h) <= bound)


def to_control(num, den, fs):
    """num(z^-1)/den(z^-1) (ascending z^-1) as a python-control discrete tf (descending z)."""
    n = max(len(num), len(den))
    pad = lambda p: np.r_[p, np.zeros(n - len(p))]
    return control.tf(pad(num), pad(den), 1 / fs)


def loops():
    """Discrete loops at 2 kHz, `k·(1−p)·z^-d / ((1 − z^-1)(1 − p z^-1))` (an integrator, a
    first-order lag, d samples of delay): one gain crossover, one or two phase crossovers,
    all margins positive; the ZOH of an integrator with a 200 Hz lag (no phase crossover:
    GM infinite in both); the README's notch loop. Only loops for which python-control's exact ('poly')
    method applies: where it falls back to a frequency grid ('frd', with a warning) the
    reference is not exact, and the test turns that warning into a failure."""
    fs = 2000.0
    out = []
    for p, k, d in [(0.5, 0.05, 2), (0.5, 0.2, 2), (0.8, 0.2, 2), (0.5, 0.05, 3), (0.8, 0.2, 3)]:
        out.append((np.r_[np.zeros(d), k * (1 - p)], np.polymul([1.0, -1.0], [1.0, -p]), fs))
    for k in (0.05, 0.2, 0.5):
        out.append((np.array([0.0, 0.0, k]), np.array([1.0, -1.0]), fs))  # k z^-2 / (1 − z^-1)
    pn, pd = ns.c2d([1.0], [1 / (2 * np.pi * 200), 1.0], fs)
    out.append((np.convolve([0.0, 0.2], pn), np.convolve([1.0, -1.0], pd), fs))
    # the README's loop: k z^-2 / (1 − z^-1) with the paper's 112 Hz notch (three phase
    # crossovers)
    b, a = ns.design_notch(fs, 112.0, 0.02, 0.4)
    for k in (0.1, 0.2):
        out.append((np.convolve([0.0, 0.0, k], b), np.convolve([1.0, -1.0], a), fs))
    return out


def test_margins_match_control_margin():
    # python-control finds discrete crossings as roots of polynomials on the unit circle
    # (exact to ~1e-13); ours refines grid brackets by bisection to the last bit of the
    # frequency. Both report the worst margin, python-control the smallest gm and pm, ours
    # the one of smallest magnitude: the same crossing when all margins are positive (as
    # here, asserted). So the two agree to rounding: 1e-9 relative has wide margin.
    import warnings

    worst = 0.0
    for num, den, fs in loops():
        m = ns.margins(num, den, fs)
        assert len(m["gain_crossovers"]) == 1
        assert all(c[1] > 0 for c in m["gain_crossovers"] + m["phase_crossovers"])
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            gm, pm, wcg, wcp = control.margin(to_control(num, den, fs))
        pairs = [(m["phase_margin_deg"], pm), (2 * np.pi * m["gain_crossover_hz"], wcp)]
        if m["phase_crossovers"]:
            pairs += [
                (m["gain_margin_db"], 20 * np.log10(gm)),
                (2 * np.pi * m["phase_crossover_hz"], wcg),
            ]
        else:
            assert m["gain_margin_db"] == np.inf and gm == np.inf
        for ours, ref in pairs:
            worst = max(worst, abs(ours - ref) / abs(ref))
    print(f"margins vs control.margin: max relative deviation {worst:.3e}")
    assert worst <= 1e-9


def test_sensitivity_peak_matches_dense_search():
    # Reference: |S| on a 200 001-point grid, refined by a bounded scalar search (xatol 1e-10
    # Hz). At a smooth maximum the peak value is second order in the frequency error, so the
    # values agree to 1e-9 relative; the frequency itself to 1e-6 relative.
    for num, den, fs in loops():
        peak_db, at_hz = ns.sensitivity_peak(num, den, fs, 1.0, 0.99 * fs / 2)
        s = lambda f: -20 * np.log10(np.abs(1 + ss.freqz(num, den, worN=[f], fs=fs)[1][0]))
        f = np.linspace(1.0, 0.99 * fs / 2, 200_001)
        _, h = ss.freqz(num, den, worN=f, fs=fs)
        i = int(np.argmax(-20 * np.log10(np.abs(1 + h))))
        r = minimize_scalar(lambda v: -s(v), bounds=(f[max(i - 1, 0)], f[min(i + 1, len(f) - 1)]),
                            method="bounded", options={"xatol": 1e-10})
        assert abs(peak_db - (-r.fun)) <= 1e-9 * abs(r.fun)
        assert abs(at_hz - r.x) <= 1e-6 * r.x


def test_nyquist_is_freqz():
    b, a = ns.design_notch(2000.0, 112.0, 0.02, 0.4)
    f = np.linspace(0, 1000, 101)
    _, h = ss.freqz(b, a, worN=f, fs=2000.0)
    assert np.max(np.abs(ns.nyquist(b, a, 2000.0, f) - h)) <= 1e-12


def test_analyze_c2d_equals_cli(cli_json):
    modes = [(-1.0e5, 0.02, 395.0), (3.0e5, 0.05, 120.5)]
    freqs = [10.0, 100.0, 395.0, 800.0]
    for method in ("zoh", "matched", "tustin"):
        ours = ns.analyze_c2d(2000.0, method, modes, freqs)
        modal = ",".join(f"{a!r}:{z!r}:{f0!r}" for a, z, f0 in modes)
        ref = cli_json("analyze", "c2d", "--fs", 2000.0, "--method", method,
                       f"--modal={modal}", "--freqs", ",".join(map(repr, freqs)))
        assert ours == ref


def test_design_errors_are_value_errors_with_the_cli_message(cli):
    with pytest.raises(ValueError) as e:
        ns.design_notch(2000.0, 1200.0, 0.02, 0.4)
    code, _, err = cli("design", "notch", "--fs", 2000.0, "--f0", 1200.0, "--zeta-num", 0.02, "--zeta-den", 0.4)
    assert code == 2 and err.strip() == f"nanoservo: error: {e.value}"
    with pytest.raises(ValueError, match="invalid model"):
        ns.c2d([1.0, 0.0, 0.0], [1.0, 1.0], 1000.0)  # improper
    with pytest.raises(ValueError, match="unknown method"):
        ns.c2d([1.0], [1.0, 1.0], 1000.0, method="foh")
    with pytest.raises(ValueError, match="fs_hz must be positive"):
        ns.margins([1.0], [1.0], 0.0)
    with pytest.raises(ValueError, match="invalid model"):
        ns.freqresp([1.0], [0.0, 1.0], 1000.0, [1.0])
    with pytest.raises(ValueError, match="freqs_hz"):
        ns.freqresp([1.0], [1.0], 1000.0, [-1.0])
    with pytest.raises(ValueError, match="unknown method"):
        ns.analyze_c2d(2000.0, "foh", [(1.0, 0.1, 10.0)], [1.0])
