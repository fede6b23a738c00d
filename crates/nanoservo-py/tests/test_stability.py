"""closed_loop_stability against numpy.linalg.eigvals of an independent closed-loop
realization and python-control's feedback poles."""

import control
import numpy as np
import pytest

import nanoservo as ns

FS = 1000.0


def closed_loop_poles(num, den):
    """Roots in z of the characteristic polynomial den(z^-1) + num(z^-1) (ascending powers of
    z^-1, padded to one length), as eigenvalues of its companion matrix (numpy)."""
    n = max(len(num), len(den))
    chi = np.pad(den, (0, n - len(den))) + np.pad(num, (0, n - len(num)))
    chi = chi / chi[0]
    if n == 1:
        return np.array([])
    comp = np.zeros((n - 1, n - 1))
    comp[0, :] = -chi[1:]
    comp[1:, :-1] = np.eye(n - 2)
    return np.linalg.eigvals(comp)


def random_loop(rng):
    """A strictly proper loop L = k z^-1 b(z^-1)/a(z^-1) of order 2..6 with a stable a and a
    gain that makes the closed loop stable or unstable."""
    order = int(rng.integers(2, 7))
    poles = rng.uniform(0.2, 0.98, order) * np.exp(1j * rng.uniform(0, np.pi, order))
    poles = np.r_[poles[: order // 2], np.conj(poles[: order // 2])]
    if order % 2:
        poles = np.r_[poles, rng.uniform(-0.9, 0.9)]
    den = np.real(np.poly(poles))
    num = np.r_[0.0, rng.uniform(-1, 1, order)] * rng.uniform(0.05, 3.0)
    return num, den


def test_verdict_and_max_pole_match_numpy_and_python_control():
    # Both the library's criteria and the references compute roots of the same polynomial of
    # degree ≤ 6 with well-separated roots: |z| agrees to ~1e-12; 1e-9 relative. Loops with a
    # pole within 1e-4 of the circle are skipped (near the 1e-6 marginal band the expected
    # verdict would hinge on the roots' last digits; the band is tested separately).
    rng = np.random.default_rng(1717)
    seen = {"stable": 0, "unstable": 0}
    for _ in range(200):
        num, den = random_loop(rng)
        ref = closed_loop_poles(num, den)
        rmax = np.max(np.abs(ref))
        if abs(rmax - 1.0) < 1e-4:
            continue
        r = ns.closed_loop_stability(num, den, FS)
        expected = "stable" if rmax < 1.0 else "unstable"
        assert r["verdict"] == expected, (num, den, r)
        seen[expected] += 1
        assert abs(r["max_pole_magnitude"] - rmax) <= 1e-9 * rmax
        np.testing.assert_allclose(np.sort(np.abs(r["eigenvalues"])), np.sort(np.abs(ref)), rtol=1e-9)
        assert r["argument_principle_counts"] == r["eigenvalue_counts"]
        beyond = int(np.sum(np.abs(ref) > 1 + 1e-6))
        assert r["eigenvalue_counts"][1] == beyond
        # python-control: feedback(L, 1) of the same loop, poles in z (descending powers:
        # num/den in z^-1 padded to one length n are num(z)/den(z) of degree n−1)
        n = max(len(num), len(den))
        lz = control.tf(np.pad(num, (0, n - len(num))), np.pad(den, (0, n - len(den))), 1 / FS)
        pc = control.poles(control.feedback(lz, 1))
        assert abs(np.max(np.abs(pc)) - rmax) <= 1e-9 * rmax
        assert r["max_pole_hz"] == pytest.approx(abs(np.angle(r["max_pole"])) * FS / (2 * np.pi))
    print(f"closed_loop_stability: {seen}")
    assert seen["stable"] > 20 and seen["unstable"] > 20


def test_marginal_loop_with_an_integrator_left_in_the_closed_loop():
    # L = 0.3 z^-1 (1 − z^-1)/((1 − z^-1)(1 − 0.5 z^-1)), written without cancelling the
    # common (1 − z^-1): den + num = (1 − z^-1)(1 − 0.2 z^-1) keeps the root z = 1 exactly,
    # a hidden mode on the unit circle: "marginal" by both criteria.
    num = np.convolve([0.0, 0.3], [1.0, -1.0])
    den = np.convolve([1.0, -0.5], [1.0, -1.0])
    r = ns.closed_loop_stability(num, den, FS)
    assert r["verdict"] == "marginal"
    assert abs(r["max_pole_magnitude"] - 1.0) < 1e-9


def test_errors_are_value_errors():
    with pytest.raises(ValueError, match="invalid model"):
        ns.closed_loop_stability([1.0], [0.0, 1.0], FS)
    with pytest.raises(ValueError):
        ns.closed_loop_stability([-1.0], [1.0], FS)  # 1 + L(∞) = 0: algebraic loop


@pytest.mark.parametrize("delay", [1, 10, 16, 25])
@pytest.mark.parametrize("gain", [0.5, 0.95, 1.2])
def test_pure_delay_loop_poles_all_on_one_circle(delay, gain):
    """L = gain z^-delay: every closed-loop pole on |z| = gain^(1/delay) (the case where the
    QR iteration stalls without a shift); stable below gain 1, unstable above."""
    num = np.r_[np.zeros(delay), gain]
    r = ns.closed_loop_stability(num, [1.0], FS)
    expected = gain ** (1.0 / delay)
    assert r["max_pole_magnitude"] == pytest.approx(expected, rel=1e-9)
    assert r["verdict"] == ("stable" if gain < 1.0 else "unstable")
    np.testing.assert_allclose(
        np.sort(np.abs(r["eigenvalues"])), np.full(delay, expected), rtol=1e-9
    )
