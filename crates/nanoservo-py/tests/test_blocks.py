"""Run-time blocks on numpy arrays against scipy.signal (lfilter, sosfilt) and against an
exact float32 emulation of afc_core's transposed direct form II."""

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns

U32 = 2.0**-24  # unit roundoff of float32


def random_biquads(rng, n):
    """Stable sections: a complex pole pair of radius 0.5..0.995 at a random angle, a random
    numerator; plus the AFC-DISO paper's notch (Table 3b, row 1)."""
    out = [ns.design_notch(2000.0, 112.0, 0.02, 0.4)]
    for _ in range(n):
        r, th = rng.uniform(0.5, 0.995), rng.uniform(0.01, np.pi - 0.01)
        a = np.array([1.0, -2 * r * np.cos(th), r * r])
        b = rng.uniform(-1, 1, 3)
        out.append((b, a))
    return out


def rel_err(y, ref):
    return np.max(np.abs(y - ref)) / np.max(np.abs(ref))


def test_biquad_f64_matches_lfilter():
    # Both are transposed direct form II in f64; only the association of the additions may
    # differ, so the outputs agree to a few ulps of the largest state (1e-11 is the issue's
    # bound, far above that).
    rng = np.random.default_rng(1)
    x = rng.standard_normal(20_000)
    worst = 0.0
    for b, a in random_biquads(rng, 20):
        y = ns.Biquad(b, a).process(x)
        assert y.dtype == np.float64
        worst = max(worst, rel_err(y, ss.lfilter(b, a, x)))
    print(f"Biquad f64 vs lfilter: max relative deviation {worst:.3e}")
    assert worst <= 1e-11


def df2t_f32(b, a, x):
    """afc_core's Biquad::step in numpy float32 scalars, same association:
    y = s1 + b0 x; s1 = (s2 + b1 x) - a1 y; s2 = b2 x - a2 y (each op rounded once)."""
    b0, b1, b2 = (np.float32(v) for v in b)
    _, a1, a2 = (np.float32(v) for v in a)
    s1 = s2 = np.float32(0)
    y = np.empty(len(x), np.float32)
    for k, xk in enumerate(x.astype(np.float32)):
        yk = s1 + b0 * xk
        s1 = (s2 + b1 * xk) - a1 * yk
        s2 = b2 * xk - a2 * yk
        y[k] = yk
    return y


def test_biquad_f32_is_the_firmware_arithmetic():
    # Bit for bit the f32 tick (Rust does not contract a*b+c into an FMA, numpy's float32
    # scalars round every operation once, as the MCU's FPU does).
    rng = np.random.default_rng(2)
    x = rng.standard_normal(3000)
    for b, a in random_biquads(rng, 5):
        bq = ns.Biquad(b, a, dtype=np.float32)
        y = bq.process(x)
        assert y.dtype == np.float32
        np.testing.assert_array_equal(y, df2t_f32(bq.b, bq.a, x))


def test_biquad_f32_within_f32_rounding_of_lfilter():
    # Reference: lfilter in f64 with the block's own (f32-rounded) coefficients on the
    # f32-rounded input, so the only difference is the f32 arithmetic. Every intermediate of
    # a tick (y, s1, s2 and their partial sums) is bounded by
    # M = max|y|·(1 + |a1| + |a2|) + Σ|b|·max|x|; a tick rounds 8 operations, each by at most
    # u·M, and an error injected into the state reaches the output through 1/A(z), so
    # |e| ≤ 8·u·M·(1 + ‖g‖₁), g the impulse response of 1/A(z).
    rng = np.random.default_rng(3)
    x = rng.standard_normal(20_000).astype(np.float32).astype(np.float64)
    worst = 0.0
    for b, a in random_biquads(rng, 20):
        bq = ns.Biquad(b, a, dtype="float32")
        bb, aa = bq.b, bq.a
        ref = ss.lfilter(bb, aa, x)
        g = ss.lfilter([1.0], aa, np.r_[1.0, np.zeros(20_000)])
        m = np.max(np.abs(ref)) * (1 + np.sum(np.abs(aa[1:]))) + np.sum(np.abs(bb)) * np.max(np.abs(x))
        bound = 8 * U32 * m * (1 + np.sum(np.abs(g)))
        err = np.max(np.abs(bq.process(x).astype(np.float64) - ref))
        assert 0 < err <= bound, (err, bound)
        worst = max(worst, err / bound)
    print(f"Biquad f32 vs lfilter: worst error / bound = {worst:.3f}")


def test_state_persists_between_calls_and_reset_clears_it():
    b, a = ns.design_notch(2000.0, 112.0, 0.02, 0.4)
    x = np.random.default_rng(4).standard_normal(1000)
    for dtype in (np.float32, np.float64):
        whole = ns.Biquad(b, a, dtype=dtype).process(x)
        bq = ns.Biquad(b, a, dtype=dtype)
        parts = np.concatenate([bq.process(x[:1]), bq.process(x[1:377]), bq.process(x[377:])])
        np.testing.assert_array_equal(parts, whole)
        bq.reset()
        np.testing.assert_array_equal(bq.process(x), whole)


def test_nonfinite_input_counts_as_zero():
    b, a = ns.design_notch(2000.0, 112.0, 0.02, 0.4)
    x = np.random.default_rng(5).standard_normal(200)
    bad, zero = x.copy(), x.copy()
    bad[[17, 90]] = [np.nan, np.inf]
    zero[[17, 90]] = 0.0
    for dtype in (np.float32, np.float64):
        np.testing.assert_array_equal(
            ns.Biquad(b, a, dtype=dtype).process(bad), ns.Biquad(b, a, dtype=dtype).process(zero)
        )


def test_sos_cascade_matches_sosfilt():
    rng = np.random.default_rng(6)
    x = rng.standard_normal(20_000)
    designs = [
        ss.butter(6, 0.1, output="sos"),
        ss.cheby1(8, 1.0, [0.05, 0.3], btype="band", output="sos"),
        ss.ellip(5, 0.5, 40, 0.2, output="sos"),
        np.array([np.r_[b, a] for b, a in random_biquads(rng, 9)]),  # 10 sections
    ]
    for sos in designs:
        y = ns.SosCascade(sos).process(x)
        e = rel_err(y, ss.sosfilt(sos, x))
        print(f"SosCascade f64 ({len(sos)} sections) vs sosfilt: {e:.3e}")
        assert e <= 1e-11
        # f32: against sosfilt (f64) with the block's own rounded sections on the rounded
        # input. Section i injects at most 8·u·M_i per tick (the biquad bound, M_i from its
        # input and output in the reference), which reaches the output through 1/A_i(z) and
        # the sections after it: |e| ≤ Σ_i 8·u·M_i·(1 + ‖g_i‖₁), g_i the impulse response of
        # (1/A_i)·H_{i+1}···H_n.
        c32 = ns.SosCascade(sos, dtype=np.float32)
        x32 = x.astype(np.float32).astype(np.float64)
        ref = ss.sosfilt(c32.sos, x32)
        bound, v = 0.0, x32
        imp = np.r_[1.0, np.zeros(20_000)]
        for i, s in enumerate(c32.sos):
            w = ss.sosfilt(s[None, :], v)
            m = np.max(np.abs(w)) * (1 + np.sum(np.abs(s[4:]))) + np.sum(np.abs(s[:3])) * np.max(np.abs(v))
            g = ss.lfilter([1.0], s[3:], imp)
            if i + 1 < len(c32.sos):
                g = ss.sosfilt(c32.sos[i + 1 :], g)
            bound += 8 * U32 * m * (1 + np.sum(np.abs(g)))
            v = w
        err = np.max(np.abs(c32.process(x32).astype(np.float64) - ref))
        print(f"SosCascade f32 ({len(sos)} sections) vs sosfilt: {err / np.max(np.abs(ref)):.3e} relative, error / bound {err / bound:.3f}")
        assert 0 < err <= bound


def test_sos_gain_is_folded_into_the_first_section():
    sos = ss.butter(4, 0.2, output="sos")
    x = np.random.default_rng(7).standard_normal(500)
    c = ns.SosCascade(sos, gain=2.5)
    assert c.sos[0, 0] == pytest.approx(2.5 * sos[0, 0], rel=1e-15)
    assert rel_err(c.process(x), 2.5 * ss.sosfilt(sos, x)) <= 1e-12


def test_fir_matches_lfilter():
    rng = np.random.default_rng(8)
    x = rng.standard_normal(10_000)
    for n in (1, 3, 4, 5, 33, 200, 1024):
        h = rng.uniform(-1, 1, n)
        assert rel_err(ns.Fir(h).process(x), ss.lfilter(h, [1.0], x)) <= 1e-12
        # f32: the dot product of n terms, error ≤ γ_n Σ|h_i x_i| with γ_n = n u / (1 − n u)
        # (Higham, Accuracy and Stability, eq. 3.5), on the rounded taps and input.
        f = ns.Fir(h, dtype=np.float32)
        x32 = x.astype(np.float32).astype(np.float64)
        ref = ss.lfilter(f.taps, [1.0], x32)
        gamma = n * U32 / (1 - n * U32)
        bound = gamma * ss.lfilter(np.abs(f.taps), [1.0], np.abs(x32))
        err = np.abs(f.process(x32).astype(np.float64) - ref)
        assert np.all(err <= bound + 1e-300), n


def test_bad_inputs_raise_value_error_with_the_library_message():
    with pytest.raises(ValueError, match=r"^coefficient b\[1\] is not finite \(NaN or ±inf\)$"):
        ns.Biquad([1.0, np.nan, 0.0], [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="^leading denominator coefficient a0 is zero$"):
        ns.Biquad([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="not representable"):
        ns.Biquad([1e300, 0.0, 0.0], [1.0, 0.0, 0.0], dtype=np.float32)
    with pytest.raises(ValueError, match="at most|1 to 3"):
        ns.Biquad([1.0, 0.0, 0.0, 0.0], [1.0])
    with pytest.raises(ValueError, match="dtype"):
        ns.Biquad([1.0], [1.0], dtype=np.int32)
    with pytest.raises(ValueError, match="1-D"):
        ns.Biquad([1.0], [1.0]).process(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"shape \(n, 6\)"):
        ns.SosCascade(np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"^section 1: leading denominator coefficient a0 is zero$"):
        ns.SosCascade([[1, 0, 0, 1, 0, 0], [1, 0, 0, 0, 0, 0]])
    with pytest.raises(ValueError, match="exceed the capacity"):
        ns.SosCascade(np.tile([1.0, 0, 0, 1, 0, 0], (33, 1)))
    with pytest.raises(ValueError, match=r"^coefficient taps\[2\] is not finite"):
        ns.Fir([1.0, 0.0, np.inf])
    with pytest.raises(ValueError, match="1 to 1024"):
        ns.Fir([])
    with pytest.raises(ValueError, match="not an array of numbers"):
        ns.Fir(["a", "b"])


def test_throughput_benchmark_printed(capsys):
    """A benchmark, printed (never a timed assertion): Biquad.process on 10^6 samples against
    scipy.signal.lfilter, same output asserted."""
    import time

    b, a = ns.design_notch(2000.0, 112.0, 0.02, 0.4)
    x = np.random.default_rng(9).standard_normal(1_000_000)
    rows = []
    for name, run in [
        ("nanoservo Biquad f64", lambda: ns.Biquad(b, a).process(x)),
        ("nanoservo Biquad f32", lambda: ns.Biquad(b, a, dtype=np.float32).process(x)),
        ("scipy lfilter f64", lambda: ss.lfilter(b, a, x)),
    ]:
        best = min(timed(run, time) for _ in range(5))
        rows.append((name, best))
    with capsys.disabled():
        print("\nthroughput, 10^6 samples (best of 5):")
        for name, t in rows:
            print(f"  {name:22s} {t * 1e3:8.2f} ms  {1e6 / t / 1e6:7.1f} Msamples/s")
    assert rel_err(ns.Biquad(b, a).process(x), ss.lfilter(b, a, x)) <= 1e-11


def timed(run, time):
    t0 = time.perf_counter()
    run()
    return time.perf_counter() - t0
