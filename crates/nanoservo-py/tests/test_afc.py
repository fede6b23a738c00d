"""AfcBank against its LTI equivalent, eq. (14) of the AFC-DISO paper, written out here in
numpy and run by scipy.signal.lfilter (exact for leakage 0, no amplitude limit, zero state)."""

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns

FS = 2000.0
# Table 5 of the AFC-DISO paper (previous scheme): 10, 30, 50 Hz; λ, θ as printed
FREQS, LAMBDAS, THETAS = [10.0, 30.0, 50.0], [2.5e-3, 2.5e-3, 2.5e-3], [-11.23, -43.26, -71.9]


def lti_equivalent(f_hz, lam, theta_deg):
    """λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos ωT z^-1 + z^-2)."""
    w, th = 2 * np.pi * f_hz / FS, np.radians(theta_deg)
    return lam * np.array([np.cos(th), -np.cos(w + th), 0.0]), np.array([1.0, -2 * np.cos(w), 1.0])


def reference(e):
    return sum(ss.lfilter(*lti_equivalent(f, l, t), e) for f, l, t in zip(FREQS, LAMBDAS, THETAS))


def test_f64_bank_equals_its_lti_equivalent():
    # The time-varying channel and its LTI equivalent compute the same output by different
    # roundings; with the poles on the unit circle the rounding errors add up (do not decay),
    # at most linearly: |Δu| ≤ n · 16 ε · Σλ · Σ|e| over n samples. Measured far below.
    e = np.random.default_rng(20).standard_normal(4000)
    bank = ns.AfcBank(FREQS, FS, LAMBDAS, THETAS)
    assert bank.period == 200 and bank.harmonics == [1, 3, 5]
    u, ref = bank.process(e), reference(e)
    bound = len(e) * 16 * np.finfo(float).eps * sum(LAMBDAS) * np.sum(np.abs(e))
    err = np.max(np.abs(u - ref))
    print(f"AfcBank f64 vs LTI equivalent: {err:.3e} (bound {bound:.3e}, max|u| {np.max(np.abs(ref)):.3e})")
    assert err <= bound


def test_f32_bank_within_rounding_of_f64():
    # The same linear accumulation with u_f32 = 2^-24 and the f32-rounded constants (relative
    # 2^-24 each, through the same marginally stable dynamics).
    e = np.random.default_rng(21).standard_normal(4000)
    u64 = ns.AfcBank(FREQS, FS, LAMBDAS, THETAS).process(e)
    b32 = ns.AfcBank(FREQS, FS, LAMBDAS, THETAS, dtype=np.float32)
    u32 = b32.process(e)
    assert u32.dtype == np.float32
    bound = len(e) * 16 * 2.0**-24 * sum(LAMBDAS) * np.sum(np.abs(e.astype(np.float32)))
    err = np.max(np.abs(u32 - u64))
    print(f"AfcBank f32 vs f64: {err:.3e} (bound {bound:.3e})")
    assert 0 < err <= bound


def test_state_persists_and_reset():
    e = np.random.default_rng(22).standard_normal(1000)
    whole = ns.AfcBank(FREQS, FS, LAMBDAS, THETAS).process(e)
    bank = ns.AfcBank(FREQS, FS, LAMBDAS, THETAS)
    np.testing.assert_array_equal(np.r_[bank.process(e[:333]), bank.process(e[333:])], whole)
    p, q = bank.coefficients
    assert len(p) == 3 and np.all(np.isfinite(p)) and np.any(p != 0)
    bank.reset()
    assert not np.any(bank.coefficients[0]) and not np.any(bank.coefficients[1])
    np.testing.assert_array_equal(bank.process(e), whole)


def test_bad_banks_raise_value_error():
    with pytest.raises(ValueError, match="same length"):
        ns.AfcBank([10.0, 20.0], FS, [1e-3], [0.0, 0.0])
    with pytest.raises(ValueError):
        ns.AfcBank([1000.0], FS, [1e-3], [0.0])  # at Nyquist
    with pytest.raises(ValueError):
        ns.AfcBank([10.0], FS, [0.0], [0.0])  # λ must be > 0


@pytest.mark.parametrize("f_hz, lam, theta", [(10.0, 2.5e-3, -11.23), (137.5, 1e-2, 60.0)])
def test_single_channel_equals_its_lti_equivalent(f_hz, lam, theta):
    # The same bound as the bank's: |Δu| ≤ n · 16 ε · λ · Σ|e|.
    e = np.random.default_rng(7).standard_normal(3000)
    ch = ns.AfcChannel(f_hz, FS, lam, theta)
    h, m = ch.harmonic_of_period
    assert h * FS / m == pytest.approx(f_hz, rel=1e-12)
    u = ch.process(e)
    ref = ss.lfilter(*lti_equivalent(f_hz, lam, theta), e)
    bound = len(e) * 16 * np.finfo(float).eps * lam * np.abs(e).sum()
    assert np.max(np.abs(u - ref)) <= bound
    # f32: the firmware's arithmetic, within its rounding of the f64 channel
    u32 = ns.AfcChannel(f_hz, FS, lam, theta, dtype=np.float32).process(e)
    assert u32.dtype == np.float32
    assert np.max(np.abs(u32 - u)) <= len(e) * 16 * np.finfo(np.float32).eps * lam * np.abs(e).sum()
    # state persists between calls and reset() clears it
    ch.reset()
    np.testing.assert_array_equal(np.r_[ch.process(e[:1000]), ch.process(e[1000:])], u)
    with pytest.raises(ValueError, match="AFC"):
        ns.AfcChannel(1500.0, FS, lam, theta)
