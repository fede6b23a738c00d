"""DCF 2-DOF design (DCF paper, Section III-B) against numpy eigenvalues and a closed loop
assembled here from the returned matrices; PTOS (eqs. (38)–(41)) against the formula written
out in numpy."""

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import nanoservo as ns

U32 = 2.0**-24


@pytest.fixture(scope="module")
def design():
    return ns.DcfDesign()


def hz(p):
    return np.sort(np.abs(p) / (2 * np.pi))


def match(a, b):
    """Max relative distance of the best one-to-one pairing of two lists of poles."""
    d = np.abs(a[:, None] - b[None, :]) / np.maximum(np.abs(b[None, :]), 1.0)
    i, j = linear_sum_assignment(d)
    return np.max(d[i, j])


def test_state_feedback_and_observer_poles_match_numpy_and_the_paper(design):
    # eig of 4×4 matrices with distinct eigenvalues: ~1e-14 relative; 1e-9.
    a, b, c, _ = design.plant_state_space()
    f, l = design.gains
    sf, ob = design.state_feedback_poles(), design.observer_poles()
    assert match(sf, np.linalg.eigvals(a - b @ f)) <= 1e-9
    assert match(ob, np.linalg.eigvals(a - l @ c)) <= 1e-9
    # paper: LM pair 30 Hz, PA pair 60 Hz (±1 Hz, the printed 2–3 digit gains); the coupled
    # observer's pairs at 208 and 238 Hz (the crate's recorded values, ±1 Hz)
    f_sf, f_ob = hz(sf), hz(ob)
    print(f"state feedback {f_sf} Hz, observer {f_ob} Hz")
    assert np.all(np.abs(f_sf - [30, 30, 60, 60]) < 1.0)
    assert abs(f_ob[0] - 208) < 1.0 and abs(f_ob[3] - 238) < 1.0
    assert np.all(sf.real < 0) and np.all(ob.real < 0)


def closed_loop(design):
    """Plant + controller with uᵃ = u, assembled in numpy: state [x (4), z (12)], input r,
    output y. The controller's D has no uᵃ columns (asserted), so the loop is well posed."""
    a, b, c, _ = design.plant_state_space()
    ac, bc, cc, dc = design.controller_state_space()
    assert ac.shape == (12, 12) and bc.shape == (12, 4) and np.all(dc[:, 2:] == 0)
    bc_r, bc_y, bc_u = bc[:, :1], bc[:, 1:2], bc[:, 2:]
    dc_r, dc_y = dc[:, :1], dc[:, 1:2]
    # u = cc z + dc_r r + dc_y c x
    acl = np.block([
        [a + b @ dc_y @ c, b @ cc],
        [bc_y @ c + bc_u @ dc_y @ c, ac + bc_u @ cc],
    ])
    bcl = np.vstack([b @ dc_r, bc_r + bc_u @ dc_r])
    ccl = np.hstack([c, np.zeros((1, 12))])
    return acl, bcl, ccl


def test_closed_loop_poles_are_the_factorizations_poles(design):
    # Youla/DCF: the closed-loop poles are those of A − BF, A − LC and of the stable
    # parameters R, Q: R carries X's poles (A − BF again) and the double lag −1/η, Q the LM
    # model's (A₁ − B₁F₁). So the 16 eigenvalues are eig(A−BF) ×2, eig(A−LC), eig(A₁−B₁F₁),
    # −1/η ×2. The repeated eigenvalues of a non-normal 16×16 matrix (entries up to 4e7) are
    # computed to ~sqrt(ε)·|λ| (a double root splits by √(ε‖A‖|λ|)): 1e-5 relative.
    acl, _, _ = closed_loop(design)
    a, b, c, _ = design.plant_state_space()
    f, l = design.gains
    eta, _, _ = design.parameters
    expected = np.r_[
        np.linalg.eigvals(a - b @ f),
        np.linalg.eigvals(a - b @ f),
        np.linalg.eigvals(a - l @ c),
        np.linalg.eigvals(a[:2, :2] - b[:2, :1] @ f[:1, :2]),
        [-1 / eta, -1 / eta],
    ]
    got = np.linalg.eigvals(acl)
    err = match(got, expected)
    print(f"closed-loop eigenvalues vs the factorization's: {err:.3e} relative")
    assert err <= 1e-5
    assert np.max(got.real) < 0


def test_reference_response_eq35_equals_the_assembled_closed_loop(design):
    # T_yr(jω) from the closed forms (eq. (35), N Q) vs C (jωI − A_cl)^-1 B_cl of the loop
    # assembled above: two computations of the same LTI map; the 16×16 solve with entries
    # up to 4e7 could lose up to cond × ε; measured 3e-12, asserted 1e-9 relative. Its DC gain
    # is 1 (y tracks r).
    acl, bcl, ccl = closed_loop(design)
    freqs = np.logspace(0, 4, 41)
    ref = np.array([(ccl @ np.linalg.solve(2j * np.pi * f * np.eye(16) - acl, bcl))[0, 0] for f in freqs])
    got = design.tyr(list(freqs))
    err = np.max(np.abs(got - ref) / np.abs(ref))
    print(f"T_yr eq. (35) vs assembled closed loop: {err:.3e} relative")
    assert err <= 1e-9
    dc = (ccl @ np.linalg.solve(-acl, bcl))[0, 0]
    assert dc == pytest.approx(1.0, abs=1e-9)
    peak, at = design.tyr_peak()
    assert peak >= np.max(np.abs(ref)) - 1e-9


def test_dsa_margins_match_python_control(design):
    # L = −G K₂ (negative-feedback form of the paper's positive feedback), K₂ the y → u map
    # of the controller with uᵃ = u; python-control's margin on the same 16-state loop. Both
    # refine the crossings to ~1e-9 (bisection vs polynomial roots); 1e-6 relative.
    a, b, c, d = design.plant_state_space()
    ac, bc, cc, dc = design.controller_state_space()
    k2 = control.ss(ac + bc[:, 2:] @ cc, bc[:, 1:2] + bc[:, 2:] @ dc[:, 1:2], cc, dc[:, 1:2])
    g = control.ss(a, b, c, d)
    loop = -g * k2
    gm, pm, wcg, wcp = control.margin(loop)
    m = design.margins()["dsa"]
    print(f"DSA: PM {m['phase_margin_deg']:.4f}° at {m['gain_crossover_hz']:.3f} Hz (control {pm:.4f}° at {wcp / 2 / np.pi:.3f} Hz)")
    assert m["phase_margin_deg"] == pytest.approx(pm, rel=1e-6)
    assert m["gain_crossover_hz"] == pytest.approx(wcp / (2 * np.pi), rel=1e-6)
    if np.isfinite(gm):
        assert m["gain_margin_db"] == pytest.approx(20 * np.log10(gm), rel=1e-6)


def test_runtime_coefficients_shapes_and_tustin(design):
    # Φ = (I − A T/2)^-1 (I + A T/2) of the controller, written out here in numpy; the
    # library zeroes entries outside the run-time block structure (round-off residue ≤ 1e-12
    # of the row), so 1e-9 of the largest entry.
    ts = 2e-4
    raw = design.runtime_coefficients(ts)
    ac, bc, cc, dc = design.controller_state_space()
    m = np.eye(12) - ac * ts / 2
    phi = np.linalg.solve(m, np.eye(12) + ac * ts / 2)
    gam = np.linalg.solve(m, bc * ts / 2)
    assert raw["phi"].shape == (12, 12) and raw["gamma"].shape == (12, 4)
    assert np.max(np.abs(raw["phi"] - phi)) <= 1e-9 * np.max(np.abs(phi))
    assert np.max(np.abs(raw["gamma"] - gam)) <= 1e-9 * np.max(np.abs(gam))
    np.testing.assert_array_equal(raw["u_max"], [1.0, 5.0])
    np.testing.assert_array_equal(raw["ptos"], [0.0024, 2.2e-5, 1.5e7, 1.0])


def test_bad_design_raises_value_error():
    with pytest.raises(ValueError, match="eta > 0"):
        ns.DcfDesign(eta=-1.0)
    with pytest.raises(ValueError, match="A - BF has the eigenvalue 165"):
        ns.DcfDesign(f1=[0.0024, -2.2e-5])


def ptos_reference(e, v, h1, h2, k1, u_max):
    """Eqs. (38)–(41) as printed (with v the velocity), in numpy."""
    alpha = 2 * h1 / (k1 * h2**2)
    y_l = u_max / h1
    f = np.where(np.abs(e) <= y_l, h1 / h2 * e,
                 np.sign(e) * (np.sqrt(2 * u_max * k1 * alpha * np.abs(e)) - u_max / h2))
    return np.clip(h2 * (f - v), -u_max, u_max), f


PAPER_PTOS = (0.0024, 2.2e-5, 1.5e7, 1.0)


def test_ptos_matches_the_formula_and_the_paper():
    # f64: the same formula, rounded differently (sqrt(c·|e|) with c precomputed): 1e-12
    # relative to the scale h2·|f| + h2·|v| of the subtraction.
    rng = np.random.default_rng(380)
    e = rng.uniform(-3000, 3000, 10000)
    v = rng.uniform(-5e4, 5e4, 10000)
    p = ns.Ptos(*PAPER_PTOS)
    ref, f = ptos_reference(e, v, *PAPER_PTOS)
    u = p.output(e, v)
    scale = PAPER_PTOS[1] * (np.abs(f) + np.abs(v)) + 1e-300
    assert np.max(np.abs(u - ref) / scale) <= 1e-12
    np.testing.assert_allclose(p.target_velocity(e), f, rtol=1e-12)
    # DCF paper, Section III-C: α = 0.661 (printed), y_l = 416 µm (printed, = 1/0.0024)
    assert p.alpha == pytest.approx(0.661, abs=5e-4)
    assert p.linear_region == pytest.approx(416.67, abs=0.01)
    # continuity of u at |e| = y_l (eq. (41) matches value and slope)
    yl = p.linear_region
    for s in (1.0, -1.0):
        lo, hi = p.output([s * yl * (1 - 1e-9)], [0.0])[0], p.output([s * yl * (1 + 1e-9)], [0.0])[0]
        assert abs(hi - lo) <= 1e-8
    # a NaN input gives no drive
    assert p.output([np.nan], [0.0])[0] == 0.0


def test_ptos_f32_within_rounding():
    # float32: each of the ~6 operations and the 4 constants rounded once: |Δu| ≤
    # 16 U32 · (h2·|f| + h2·|v|) · (1 + slack for the sqrt's halving of relative error).
    rng = np.random.default_rng(381)
    e = rng.uniform(-3000, 3000, 10000).astype(np.float32).astype(float)
    v = rng.uniform(-5e4, 5e4, 10000).astype(np.float32).astype(float)
    u32 = ns.Ptos(*PAPER_PTOS, dtype=np.float32).output(e, v)
    assert u32.dtype == np.float32
    ref, f = ptos_reference(e, v, *PAPER_PTOS)
    bound = 16 * U32 * PAPER_PTOS[1] * (np.abs(f) + np.abs(v))
    assert np.all(np.abs(u32 - ref) <= bound + 1e-30)


def test_ptos_errors():
    with pytest.raises(ValueError, match="h2"):
        ns.Ptos(0.0024, 0.0, 1.5e7, 1.0)
    with pytest.raises(ValueError, match="e must be 1-D"):
        ns.Ptos(*PAPER_PTOS).output(np.ones((2, 2)), 0.0)


def run_closed_loop(ctl, design, r_um, n, ts=2e-4):
    """The run-time controller on the plant of eq. (6) discretized exactly (ZOH, scipy) at
    ts: y_k read, (u1, u2) = tick(r, y_k), x_{k+1} = Ad x_k + Bd u_k. Returns y and modes."""
    from scipy.signal import cont2discrete
    a, b, c, d = design.plant_state_space()
    ad, bd, _, _, _ = cont2discrete((a, b, c, d), ts, "zoh")
    x = np.zeros(4)
    ys, modes = [], []
    for _ in range(n):
        y = float((c @ x)[0])
        u1, u2, mode = ctl.tick(r_um, y)
        ys.append(y)
        modes.append(mode)
        x = ad @ x + bd @ np.array([u1, u2])
    return np.array(ys), modes


def test_runtime_controller_tracks_steps_in_both_modes(design):
    # Fig. 7 behaviour on the exactly discretized plant: a 5 µm step is inside the PA range
    # (2-DOF mode from the first tick) and a 100 µm step starts in PTOS mode and hands over to
    # the 2-DOF mode; both settle on r (the LM is a double integrator, so a stable loop has no
    # steady-state error to a step: measured ~1e-12 µm after 0.2 s, asserted 1e-4 µm).
    for step in (5.0, 100.0):
        ctl = design.controller(2e-4)
        y, modes = run_closed_loop(ctl, design, step, 1000)
        print(f"{step} µm step: first mode {modes[0]}, last {modes[-1]}, final error {abs(step - y[-1]):.2e} µm")
        assert modes[0] == ("two_dof" if step <= 15.0 else "ptos")
        assert modes[-1] == "two_dof"
        assert abs(step - y[-1]) < 1e-4
    ctl.reset()
    assert ctl.mode == "ptos"


def test_runtime_controller_f32_within_rounding_of_f64(design):
    # f32 coefficients and arithmetic in a stable loop: the difference stays at the level of
    # f32 rounding of the signals (U32 · |r| amplified by the closed loop's gain, ≲ 10):
    # asserted 1e-4 of the step.
    y64, _ = run_closed_loop(design.controller(2e-4), design, 5.0, 500)
    y32, _ = run_closed_loop(design.controller(2e-4, dtype=np.float32), design, 5.0, 500)
    err = np.max(np.abs(y32 - y64))
    print(f"DSA controller f32 vs f64, 5 µm step: {err:.2e} µm")
    assert 0 < err < 1e-4 * 5.0


def test_single_stage_baseline_keeps_the_pa_off(design):
    ctl = design.controller(2e-4, single_stage=True)
    for _ in range(10):
        u1, u2, mode = ctl.tick(5.0, 0.0)
        assert u2 == 0.0 and mode == "ptos"
    with pytest.raises(ValueError):
        design.controller(2e-4, enter_um=30.0, leave_um=20.0)
