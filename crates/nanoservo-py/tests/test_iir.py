"""Iir (host realization by diso_plant::iir, run by afc_core's SosCascade) against
scipy.signal.lfilter / sosfilt / freqz."""

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns

U32 = 2.0**-24  # unit roundoff of float32
# C_mlp of the AFC-DISO paper, eq. (4), ascending powers of z^-1: shares (1 − z^-1)
C_MLP = ([1.86, -1.14, -1.86, 1.14], [1.0, -2.52, 2.04, -0.52])


def random_tf(rng, order):
    """A stable real TF of the given (even) order: conjugate pole pairs of radius 0.3..0.95,
    zeros anywhere in |z| < 1.5, gain in [0.5, 2]."""
    poles, zeros = [], []
    for _ in range(order // 2):
        r, th = rng.uniform(0.3, 0.95), rng.uniform(0.05, np.pi - 0.05)
        poles += [r * np.exp(1j * th), r * np.exp(-1j * th)]
        rz, tz = rng.uniform(0.1, 1.5), rng.uniform(0.0, np.pi)
        zeros += [rz * np.exp(1j * tz), rz * np.exp(-1j * tz)]
    return rng.uniform(0.5, 2.0) * np.real(np.poly(zeros)), np.real(np.poly(poles))


def test_f64_matches_lfilter_on_random_filters():
    # Sections vs direct form: different roundings of the same LTI map. The direct form's
    # error is amplified by the sensitivity of its high-order polynomial roots; at order ≤ 8
    # with |p| ≤ 0.95 both stay within ~1e-12 of the exact output (measured below); 1e-9
    # relative to max|y| leaves three orders of margin.
    rng = np.random.default_rng(170)
    x = rng.standard_normal(5000)
    worst = 0.0
    for order in (2, 4, 6, 8):
        for _ in range(5):
            num, den = random_tf(rng, order)
            f = ns.Iir(num, den)
            assert f.order == order and f.cancelled == 0 and f.dtype == np.float64
            y, ref = f.process(x), ss.lfilter(num, den, x)
            worst = max(worst, np.max(np.abs(y - ref)) / np.max(np.abs(ref)))
            # the sections reported are the filter: sosfilt of them (DF2T per section like
            # the run-time block) reproduces the output to a few ulps
            np.testing.assert_allclose(ss.sosfilt(f.sos, x), y, rtol=0, atol=1e-12 * np.max(np.abs(y)))
            # and its frequency response is freqz of num/den
            w = np.linspace(0, np.pi, 257)
            _, h_ref = ss.freqz(num, den, worN=w)
            _, h = ss.sosfreqz(f.sos, worN=w)
            assert np.max(np.abs(h - h_ref)) <= 1e-9 * np.max(np.abs(h_ref))
    print(f"Iir f64 vs lfilter: max relative deviation {worst:.3e}")
    assert worst <= 1e-9


def test_paper_controller_cancels_the_common_integrator_factor():
    # C_mlp = 1.86 (1 − z^-1)(...)/((1 − z^-1)(...)): the realization removes the shared
    # (1 − z^-1) (order 3 → 2) and keeps the exact integrator [1, −1, 0] as its own section.
    # Reference: lfilter of the TF with the factor divided out by numpy.polydiv (exact
    # division: remainder ~1e-16).
    num, den = C_MLP
    f = ns.Iir(num, den)
    assert (f.order, f.cancelled, f.gain) == (2, 1, 1.86)
    assert any(np.array_equal(row[3:], [1.0, -1.0, 0.0]) for row in f.sos)
    nr, rem_n = np.polydiv(num, [1.0, -1.0])
    dr, rem_d = np.polydiv(den, [1.0, -1.0])
    assert np.max(np.abs(rem_n)) < 1e-12 and np.max(np.abs(rem_d)) < 1e-12
    x = np.random.default_rng(171).standard_normal(4000)
    y, ref = f.process(x), ss.lfilter(nr, dr, x)
    # the remaining integrator (a pole on the unit circle) accumulates the per-tick rounding
    # differences (a few ε of the signals' size) linearly: ≤ n · 16 ε · max|y| over n ticks
    err = np.max(np.abs(y - ref))
    bound = len(x) * 16 * np.finfo(float).eps * np.max(np.abs(ref))
    print(f"C_mlp Iir vs lfilter of the reduced TF: {err:.3e} (bound {bound:.3e})")
    assert err <= bound


def test_f32_within_float32_rounding():
    # float32: coefficients rounded once (relative U32) and every operation rounded (U32).
    # Each error enters one section and passes through the rest of the cascade, so
    # |y32 − y64| ≤ k · U32 · ‖h‖₁ · max|x| with ‖h‖₁ the impulse response's l1 norm of the
    # whole filter (an upper bound of every tail's) and k = 16 per section (5 coefficient
    # roundings + 5 operations per tick, with margin).
    rng = np.random.default_rng(172)
    x = rng.standard_normal(5000)
    for order in (2, 4, 8):
        num, den = random_tf(rng, order)
        f64, f32 = ns.Iir(num, den), ns.Iir(num, den, dtype=np.float32)
        y64, y32 = f64.process(x), f32.process(x)
        assert y32.dtype == np.float32
        imp = np.zeros(4000)
        imp[0] = 1.0
        h1 = np.sum(np.abs(ss.lfilter(num, den, imp)))
        n = len(f64.sos)
        bound = 16 * n * U32 * h1 * np.max(np.abs(x))
        err = np.max(np.abs(y32 - y64))
        print(f"Iir f32 vs f64, order {order}: {err:.3e} (bound {bound:.3e})")
        assert 0 < err <= bound


def test_state_persists_and_reset():
    num, den = random_tf(np.random.default_rng(173), 4)
    x = np.random.default_rng(174).standard_normal(1000)
    whole = ns.Iir(num, den).process(x)
    f = ns.Iir(num, den)
    np.testing.assert_array_equal(np.r_[f.process(x[:400]), f.process(x[400:])], whole)
    f.reset()
    np.testing.assert_array_equal(f.process(x), whole)


@pytest.mark.parametrize(
    "num, den, message",
    [
        ([1.0], [0.0, 1.0], "den"),
        ([1.0, np.nan], [1.0, -0.5], "num"),
        ([1.0], [], "denominator"),
        ([1.0], np.r_[1.0, np.zeros(32), 0.5], "order"),
    ],
)
def test_bad_coefficients_raise_value_error(num, den, message):
    with pytest.raises(ValueError, match=message):
        ns.Iir(num, den)
