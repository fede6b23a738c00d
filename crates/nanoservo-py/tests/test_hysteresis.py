"""HysteresisCompensator against the exact solution of eq. (17) of the hysteresis paper."""

import numpy as np
import pytest
from scipy.optimize import brentq

import nanoservo as ns

# (alpha [1/V], beta [µm/V], gamma [µm/V²]): admissible (beta < gamma/alpha <= 2 beta)
ALPHA, BETA, GAMMA = 2.10e-2, 1.47e-1, 4.29e-3
A, C = ALPHA, GAMMA / ALPHA
B = C - BETA


def exact_w_h(r):
    """ŵ_h along the path r (ŵ_h(r[0]) = 0), from the implicit solution of eq. (17): with
    n = ∓a ŵ_h − b (upper sign while r rises), n + c ln|n| = ∓a r + const on each monotone
    run; n stays in [−2b, 0) where n + c ln|n| is monotone, so brentq brackets it."""
    w = np.zeros(len(r))
    for k in range(1, len(r)):
        dr = r[k] - r[k - 1]
        s = -1.0 if dr >= 0 else 1.0  # n = s·a·w − b
        n0 = s * A * w[k - 1] - B
        const = n0 + C * np.log(-n0) - s * A * r[k - 1]
        f = lambda n: n + C * np.log(-n) - s * A * r[k] - const
        n = n0 if dr == 0 else brentq(f, -2 * B - 1e-12, -1e-300, xtol=1e-15, rtol=1e-15)
        w[k] = (n + B) / (s * A)
    return w


def triangle(h):
    """0 → 8 → −8 → 8 µm in steps of h µm."""
    up = np.arange(0.0, 8.0 + h / 2, h)
    down = np.arange(8.0, -8.0 - h / 2, -h)
    return np.r_[up, down[1:], down[-2::-1]]


def test_f64_matches_the_exact_solution_to_rk3_accuracy():
    # RK3 (Bogacki–Shampine): local error O(h^4), global O(h^3) along the path. Halving the
    # increment must shrink the error ~8× (asserted > 5×, i.e. order > 2.3), and at 0.01 µm
    # per tick it is a tiny fraction of the hysteretic range b/a.
    errs = []
    for h in (0.04, 0.02, 0.01):
        r = triangle(h)
        comp = ns.HysteresisCompensator(ALPHA, BETA, GAMMA)
        u = comp.process(r)
        w = exact_w_h(r)
        errs.append(np.max(np.abs(u - (r - w) / C)) * C)  # error of ŵ_h, µm
    print(f"HysteresisCompensator f64 vs exact eq. (17): max |Δŵ_h| {errs} µm")
    assert errs[0] / errs[1] > 5 and errs[1] / errs[2] > 5
    assert errs[2] <= 1e-6 * B / A


def test_f32_within_rounding_of_f64():
    # Each tick rounds ~20 f32 operations on values ≤ max(|r|, b/a); the error dynamics of
    # eq. (17) are contractive (d(δn)/dr = −a c δn/(n + c)², of the same sign as −|dr|), so
    # per-tick errors add at most linearly: |Δu| ≤ ticks · 20 · u_f32 · max(|r|, b/a) / c.
    r = triangle(0.01)
    u64 = ns.HysteresisCompensator(ALPHA, BETA, GAMMA).process(r)
    comp32 = ns.HysteresisCompensator(ALPHA, BETA, GAMMA, dtype=np.float32)
    u32 = comp32.process(r)
    assert u32.dtype == np.float32
    bound = len(r) * 20 * 2.0**-24 * max(np.max(np.abs(r)), B / A) / C
    err = np.max(np.abs(u32 - u64))
    print(f"HysteresisCompensator f32 vs f64: {err:.3e} V (bound {bound:.3e} V)")
    assert 0 < err <= bound


def test_state_persists_tick_equals_process_and_reset():
    r = triangle(0.05)
    whole = ns.HysteresisCompensator(ALPHA, BETA, GAMMA).process(r)
    comp = ns.HysteresisCompensator(ALPHA, BETA, GAMMA)
    parts = np.r_[comp.process(r[:100]), [comp.tick(v) for v in r[100:150]], comp.process(r[150:])]
    np.testing.assert_array_equal(parts, whole)
    assert comp.w_h == pytest.approx(exact_w_h(r)[-1], abs=1e-6)
    comp.reset()
    assert comp.w_h == 0.0
    np.testing.assert_array_equal(comp.process(r), whole)


def test_propose_accepts_admissible_and_holds_on_inadmissible():
    comp = ns.HysteresisCompensator(ALPHA, BETA, GAMMA)
    assert comp.status == "initial"
    assert comp.propose(ALPHA, BETA, 1.1 * GAMMA)
    assert comp.status == "accepted" and comp.coefficients["gamma"] == pytest.approx(1.1 * GAMMA)
    assert not comp.propose(-ALPHA, BETA, GAMMA)
    assert comp.status.startswith("holding last valid: ") and comp.rejected_count == 1
    assert comp.coefficients["gamma"] == pytest.approx(1.1 * GAMMA)  # the last valid set


def test_inadmissible_parameters_raise_value_error():
    with pytest.raises(ValueError, match="alpha"):
        ns.HysteresisCompensator(-1.0, BETA, GAMMA)
    with pytest.raises(ValueError):
        ns.HysteresisCompensator(ALPHA, BETA, 3 * ALPHA * BETA)  # gamma/alpha > 2 beta
    with pytest.raises(ValueError, match="dtype"):
        ns.HysteresisCompensator(ALPHA, BETA, GAMMA, dtype="int8")
