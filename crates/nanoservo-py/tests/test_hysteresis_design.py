"""Coleman-Hodgdon closed form against scipy.integrate.solve_ivp of the model's ODE, and the
online RLS identification against a simulated plant with known parameters."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import nanoservo as ns

# Table I, set "5.0 um @ 5.0 Hz" (α 1/V, β µm/V, γ µm/V²)
ALPHA, BETA, GAMMA = 0.021, 0.147, 0.00429
U_AMP = 32.0  # V


def ode_loop(alpha, beta, gamma, u_amp, half_cycles=60, points=201):
    """Integrates eq. (1), dw/du = β − α w s + γ s u (s = sign u̇), with solve_ivp (DOP853,
    rtol 1e-13) over monotone segments: 0 → U, then `half_cycles` sweeps ±U. Returns
    (u grid, w on the last ascending sweep, w on the last descending sweep, w at the last
    top). The loop converges geometrically, by e^{−2αU} per sweep (e^{−81} after 60)."""
    def sweep(w0, u0, u1, grid=None):
        s = 1.0 if u1 > u0 else -1.0
        f = lambda u, w: [beta - alpha * w[0] * s + gamma * s * u]
        sol = solve_ivp(f, (u0, u1), [w0], method="DOP853", rtol=1e-13, atol=1e-15, t_eval=grid)
        assert sol.success
        return sol.y[0]
    w = sweep(0.0, 0.0, u_amp)[-1]
    grid_up = np.linspace(-u_amp, u_amp, points)
    up = down = None
    for i in range(half_cycles):
        if i % 2 == 0:  # down from +U
            ws = sweep(w, u_amp, -u_amp, grid_up[::-1])
            down = ws[::-1]
        else:
            ws = sweep(w, -u_amp, u_amp, grid_up)
            up = ws
        w = ws[-1]
    return grid_up, up, down, up[-1]


def test_closed_form_equals_the_integrated_ode():
    # The ODE solution's error: DOP853 at rtol 1e-13 over 60 sweeps, each starting from the
    # last (errors do not grow: the loop contracts) → ~1e-12 of |w| ≤ 5 µm; the residual
    # transient e^{−2αU·59} ≈ 1e-35. 1e-9 µm leaves a wide margin.
    u, up, down, top = ode_loop(ALPHA, BETA, GAMMA, U_AMP)
    cf = ns.ch_stationary_loop(ALPHA, BETA, GAMMA, U_AMP, u)
    e_up = np.max(np.abs(cf["ascending"] - up))
    e_down = np.max(np.abs(cf["descending"] - down))
    print(f"closed form vs solve_ivp: ascending {e_up:.3e} µm, descending {e_down:.3e} µm")
    assert e_up <= 1e-9 and e_down <= 1e-9
    assert abs(cf["peak"] - top) <= 1e-9
    mid = len(u) // 2  # u = 0
    assert abs(cf["half_width_at_zero"] - (down[mid] - up[mid]) / 2) <= 1e-9


def test_extremal_gain_maps_the_reference_onto_the_loop_peak():
    # K = A/U with W(U) = A, checked on the integrated loop at U = A/K (bisection to ~1e-16
    # relative in the library; ODE error as above)
    for amplitude in (2.5, 5.0, 7.5):
        k = ns.ch_extremal_gain(ALPHA, BETA, GAMMA, amplitude)
        _, _, _, top = ode_loop(ALPHA, BETA, GAMMA, amplitude / k, half_cycles=40, points=3)
        assert abs(top - amplitude) <= 1e-9


def test_linear_feedforward_error_equals_the_loops_maximum_deviation():
    # max |K u − w(u)| over the integrated loop on a 4001-point grid: the grid misses the
    # interior maximum by at most max|e''|·h²/8 ≈ a·b·h² ≈ 1e-5 µm; 1e-4 relative.
    u, up, down, _ = ode_loop(ALPHA, BETA, GAMMA, U_AMP, points=4001)
    k = 0.155
    ref = max(np.max(np.abs(k * u - up)), np.max(np.abs(k * u - down)))
    got = ns.ch_linear_ff_max_error(ALPHA, BETA, GAMMA, k, U_AMP)
    assert got == pytest.approx(ref, rel=1e-4)
    assert got >= ref - 1e-12  # the closed form finds the true maximum, the grid a lower one


def plant_step(w0, u0, u1, alpha, beta, gamma):
    """The exact w after the input moves linearly from u0 to u1 (eq. (1)): on a monotone step
    (direction s) the ODE is linear in u, w = wp + (w0 − wp(u0)) e^{−sα(u−u0)} with the
    particular solution wp(u) = (γ/α) u + s (β − γ/α)/α."""
    s = 1.0 if u1 >= u0 else -1.0
    c = gamma / alpha
    wp = lambda v: c * v + s * (beta - c) / alpha
    return wp(u1) + (w0 - wp(u0)) * np.exp(-s * alpha * (u1 - u0))


def plant_response(u, alpha, beta, gamma):
    """The exact response w(u[k]) of eq. (1) from rest to an input moving linearly between
    samples (plant_step over each sample)."""
    w = np.empty(len(u))
    w_prev, u_prev = 0.0, 0.0
    for k, uk in enumerate(u):
        w_prev = plant_step(w_prev, u_prev, uk, alpha, beta, gamma)
        u_prev = uk
        w[k] = w_prev
    return w


@pytest.fixture(scope="module")
def identification_record():
    # the crate's identification experiment: a 32 V, 5 Hz triangle at 50 kHz for 30 s
    n, quarter = 1_500_000, 2500
    q = (np.arange(n) % (4 * quarter)) / quarter
    u = U_AMP * np.where(q < 1, q, np.where(q < 3, 2 - q, q - 4))
    # the response is periodic once the loop is stationary: the transient decays by e^{−2αU}
    # = e^{−1.34} per sweep, below 1e-13 µm after 16 periods (32 sweeps); simulate those
    # exactly and tile the last period
    period, first = 4 * quarter, 16
    w16 = plant_response(u[: first * period], ALPHA, BETA, GAMMA)
    w = np.r_[w16, np.tile(w16[-period:], n // period - first)]
    return u, w


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_rls_recovers_the_parameters(identification_record, dtype):
    # hysteresis crate: after 30 s the f64 chain is at 0.9 % parameter error, f32 within 2 %
    # (crates/hysteresis tests, sim-harness identification series). Asserted: 2 % for both,
    # and the error after 30 s is below the error after 10 s (it decreases).
    u, x = identification_record
    idf = ns.HysteresisIdentifier(
        theta0=(1e-2, 1e-1, 1.5e-3), p0=(1e-4, 1e-4, 1e-4), lambda_=0.1, r0=1e-2, ts=2e-5,
        fc_hz=2500.0, dtype=dtype,
    )
    truth = np.array([ALPHA, BETA, GAMMA])
    rel = lambda: np.max(np.abs((np.array(idf.theta) - truth) / truth))
    start = rel()
    eps = idf.process(u[:500_000], x[:500_000])
    assert eps.dtype == dtype and len(eps) == 500_000
    at10 = rel()
    idf.process(u[500_000:], x[500_000:])
    at30 = rel()
    print(f"RLS {np.dtype(dtype).name}: max relative parameter error {start:.3f} → {at10:.4f} (10 s) → {at30:.4f} (30 s)")
    assert at30 < 0.02 and at30 < at10 < start
    assert not idf.is_frozen
    p = idf.covariance
    assert p.shape == (3, 3) and np.allclose(p, p.T)
    idf.reset()
    assert rel() == pytest.approx(start)


def test_bad_parameters_raise_value_error():
    with pytest.raises(ValueError):
        ns.ch_stationary_loop(-1.0, BETA, GAMMA, U_AMP, [0.0])
    with pytest.raises(ValueError, match="amplitude"):
        ns.ch_extremal_gain(ALPHA, BETA, GAMMA, -1.0)
    with pytest.raises(ValueError, match="lambda"):
        ns.HysteresisIdentifier((1e-2, 1e-1, 1e-3), (1e-4,) * 3, 0.0, 1e-2, 2e-5)
    with pytest.raises(ValueError):
        ns.HysteresisIdentifier((1e-2, 1e-1, 1e-3), (-1.0, 1e-4, 1e-4), 0.1, 1e-2, 2e-5)


def test_adaptive_compensator_is_the_identifier_feeding_the_compensator():
    # The on-line scheme against its parts composed here in Python: identifier on
    # (u[k−1], x[k]) every tick, θ̂ proposed every 50th tick, then the compensator's command;
    # the plant (true parameters ≠ θ0) simulated exactly (plant_response, one step at a time).
    # Same f64 operations in the same order: equal bit for bit.
    theta0, truth = (0.0191, 0.149, 0.00405), (ALPHA, BETA, GAMMA)
    kw = dict(p0=(1e-4, 1e-4, 1e-4), lambda_=0.2, r0=1.7e-3, ts=2e-5, fc_hz=2500.0)
    ad = ns.AdaptiveHysteresisCompensator(theta0, propose_every=50, **kw)
    idf = ns.HysteresisIdentifier(theta0, **kw)
    comp = ns.HysteresisCompensator(*theta0)
    n = 3000
    r = 5.0 * np.sin(2 * np.pi * 5.0 * np.arange(n) * 2e-5)
    u_prev, x, us, refs = 0.0, 0.0, [], []
    for k in range(n):
        u = ad.tick(r[k], x)
        idf.process([u_prev], [x])
        if (k + 1) % 50 == 0:
            comp.propose(*idf.theta)
        us.append(u)
        refs.append(comp.tick(r[k]))
        x = plant_step(x, u_prev, u, *truth)  # the response to this command, read next tick
        u_prev = u
    np.testing.assert_array_equal(us, refs)
    assert ad.theta == idf.theta
    assert ad.status == comp.status == "accepted"
    ad.reset()
    assert ad.theta == pytest.approx(theta0) and ad.status == "initial"
