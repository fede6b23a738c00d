"""AFC phase design (eqs. (15), (20), (21) of the AFC-DISO paper) against the formulas as
printed, evaluated here in numpy at z = e^{−jωT}, and the convergence criterion against a
closed-loop run of AfcBank."""

import json

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns
from conftest import ROOT

FS = 2000.0
FREQS = [10.0, 30.0, 50.0, 70.0, 110.0, 210.0]


def h_at(num, den, w):
    """num(z^-1)/den(z^-1) at z = e^{jw} (numpy polyval in z^-1)."""
    zi = np.exp(-1j * np.asarray(w))
    return np.polyval(num[::-1], zi) / np.polyval(den[::-1], zi)


def random_tf(rng, order):
    poles = rng.uniform(0.3, 0.9, order // 2) * np.exp(1j * rng.uniform(0.1, 3.0, order // 2))
    den = np.real(np.poly(np.r_[poles, np.conj(poles)]))
    num = np.r_[0.0, rng.uniform(-1, 1, order)]
    return num, den


def wrap_deg(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


def test_eq15_is_the_printed_formula():
    # θ = −∠[L/(1 + L)](e^{−jωT}) in numpy; both sides evaluate the same rational function
    # at the same points (Horner in z^-1 vs polyval): ~1e-13 rad; 1e-9 degrees.
    rng = np.random.default_rng(150)
    w = 2 * np.pi * np.asarray(FREQS) / FS
    for _ in range(20):
        num, den = random_tf(rng, 4)
        lneg = h_at(num, den, -w)
        ref = -np.degrees(np.angle(lneg / (1 + lneg)))
        got = ns.afc_theta_eq15((num, den), FS, FREQS)
        assert np.max(np.abs(wrap_deg(got - ref))) <= 1e-9
        # and it equals +∠T(e^{+jωT}) (real coefficients: conjugate symmetry)
        l = h_at(num, den, w)
        assert np.max(np.abs(wrap_deg(got - np.degrees(np.angle(l / (1 + l)))))) <= 1e-9


def test_eq20_is_the_printed_formula():
    # θ = −∠[P/(1 + L_own)](e^{−jωT}); tolerance as above
    rng = np.random.default_rng(151)
    w = 2 * np.pi * np.asarray(FREQS) / FS
    for _ in range(20):
        pn, pd = random_tf(rng, 2)
        ln, ld = random_tf(rng, 4)
        p, l = h_at(pn, pd, -w), h_at(ln, ld, -w)
        ref = -np.degrees(np.angle(p / (1 + l)))
        got = ns.afc_theta_eq20((pn, pd), (ln, ld), FS, FREQS)
        assert np.max(np.abs(wrap_deg(got - ref))) <= 1e-9


def test_theta_for_path_and_mismatch():
    rng = np.random.default_rng(152)
    w = 2 * np.pi * np.asarray(FREQS) / FS
    num, den = random_tf(rng, 4)
    ref = np.degrees(np.angle(h_at(num, den, w)))
    got = ns.afc_theta_for_path((num, den), FS, FREQS)
    assert np.max(np.abs(wrap_deg(got - ref))) <= 1e-9
    thetas = rng.uniform(-180, 180, len(FREQS))
    mm = ns.afc_phase_mismatch((num, den), FS, FREQS, thetas)
    assert np.max(np.abs(wrap_deg(mm - (thetas - ref)))) <= 1e-9
    assert np.all((mm >= -180) & (mm < 180))


# The AFC-DISO paper's loop (Tables 1–4, eqs. (4), (6); sample rate 2 kHz): modal plants
# discretized here by scipy (exact ZOH per mode), notches by design_notch (Tables 3a/4a),
# controllers as printed (C_mup with the z^-3 reading of the typo, see diso_plant presets).
TABLE1 = [(112.0, 1500.0, 0.015), (387.0, 240000.0, 0.025), (425.0, -100000.0, 0.05), (467.0, 150000.0, 0.02)]
TABLE2 = [(55.0, 50.0, 0.5), (225.0, 1000.0, 0.01), (395.0, -5000.0, 0.01), (450.0, -15000.0, 0.01), (470.0, 60000.0, 0.02)]
TABLE3A = [(112.0, 0.02, 0.4), (387.0, 0.02, 0.5), (467.0, 0.02, 0.5), (230.0, 0.01, 0.5)]
TABLE4A = [(225.0, 0.005, 0.5), (395.0, 0.03, 0.5), (470.0, 0.02, 0.5), (160.0, 0.1, 0.5)]
C_MLP = ([1.86, -1.14, -1.86, 1.14], [1.0, -2.52, 2.04, -0.52])
C_MUP = ([74.85, -59.07, -74.85, 59.07], [1.0, -2.1, 1.45, -0.33])
TABLE5_H = [1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21]  # harmonics of 10 Hz
TABLE5_DEG = [-11.23, -43.26, -50.04, -46.72, -55.16, -70.19, -94.56, -117.16, -119.38, -128.45, -150.4]


def zoh_modes(table):
    """Each mode α/(s² + 2ζω s + ω²) ZOH-discretized by scipy, as (num, den) in z^-1."""
    out = []
    for f, alpha, zeta in table:
        w = 2 * np.pi * f
        num, den, _ = ss.cont2discrete(([alpha], [1.0, 2 * zeta * w, w * w]), 1 / FS, "zoh")
        out.append((np.ravel(num), np.ravel(den)))
    return out


def continuous_modes(table):
    """Each mode α/(s² + 2ζω s + ω²) as a continuous factor ("s", num, den)."""
    return [("s", [alpha], [1.0, 2 * zeta * 2 * np.pi * f, (2 * np.pi * f) ** 2]) for f, alpha, zeta in table]


def paper_branches(plant=zoh_modes):
    """L_tp = C_mlp N_lp P_lp + C_mup N_up P_up as branches of factors (one branch per mode
    so that P = Σ modes stays a sum)."""
    branches = []
    for c, notches, modes in ((C_MLP, TABLE3A, TABLE1), (C_MUP, TABLE4A, TABLE2)):
        n = [ns.design_notch(FS, f0, zn, zd) for f0, zn, zd in notches]
        branches += [[c, *n, mode] for mode in plant(modes)]
    return branches


def test_eq15_with_the_continuous_plant_matches_table5_to_3_degrees():
    # The papers README: Table 5 is matched to about 3° rms by the plant evaluated without
    # the ZOH delay (P(jω) of eqs. (1)–(2)). Reference in numpy: the same product, the modes
    # evaluated at s = j2πf (the conjugate point −ωT ↔ −jω), ~1e-13 rad; 1e-9°. Asserted:
    # < 4° rms from Table 5, and the recorded reproduction's value (1e-6°).
    branches = paper_branches(continuous_modes)
    f = 10.0 * np.asarray(TABLE5_H)
    got = ns.afc_theta_eq15(branches, FS, f)
    w = 2 * np.pi * f / FS

    def factor_at(fac, w):
        if isinstance(fac[0], str):
            s = 1j * w * FS
            return np.polyval(fac[1], s) / np.polyval(fac[2], s)
        return h_at(np.asarray(fac[0]), np.asarray(fac[1]), w)

    l = sum(np.prod([factor_at(fac, -w) for fac in b], axis=0) for b in branches)
    ref = -np.degrees(np.angle(l / (1 + l)))
    assert np.max(np.abs(wrap_deg(got - ref))) <= 1e-9
    rms = np.sqrt(np.mean(wrap_deg(got - np.asarray(TABLE5_DEG)) ** 2))
    print(f"eq. (15), continuous plant, vs Table 5: {rms:.2f} deg rms")
    assert rms < 4.0
    golden = json.loads((ROOT / "crates/nanoservo-cli/tests/data/reproduce_all.json").read_text())
    recorded = golden["afc-diso"]["closed_loop"]["theta_eq15_deg"]
    assert np.max(np.abs(wrap_deg(got - np.asarray(recorded)))) <= 1e-6


def test_eq15_on_the_papers_loop_against_numpy_and_table5():
    # The paper's loop evaluated in numpy factor by factor (polyval) vs the library's
    # branches (Horner per factor): the same products in another order, ~1e-13 rad; 1e-9°.
    # Against Table 5 with this ZOH plant: the papers README reports about 14° rms (3° with
    # the continuous plant, not expressible as a discrete loop): asserted < 20° rms, with
    # every sign (phase lag) as printed.
    branches = paper_branches()
    f = 10.0 * np.asarray(TABLE5_H)
    got = ns.afc_theta_eq15(branches, FS, f)
    w = 2 * np.pi * f / FS
    l = sum(np.prod([h_at(np.asarray(n), np.asarray(d), -w) for n, d in b], axis=0) for b in branches)
    ref = -np.degrees(np.angle(l / (1 + l)))
    assert np.max(np.abs(wrap_deg(got - ref))) <= 1e-9
    rms = np.sqrt(np.mean(wrap_deg(got - np.asarray(TABLE5_DEG)) ** 2))
    print(f"eq. (15), ZOH plant, vs Table 5: {rms:.2f} deg rms; θ = {np.round(got, 2)}")
    assert rms < 20.0 and np.all(got < 0)
    # and it is the loop of `nanoservo reproduce afc-diso` (its ZOH θ, recorded in the golden
    # snapshot of the reproductions): both are exact per-mode ZOH, computed by different code
    # (scipy's expm vs diso_plant's modal ZOH), ~1e-12; 1e-6°.
    golden = json.loads((ROOT / "crates/nanoservo-cli/tests/data/reproduce_all.json").read_text())
    recorded = golden["afc-diso"]["closed_loop"]["theta_eq15_zoh_deg"]
    assert np.max(np.abs(wrap_deg(got - np.asarray(recorded)))) <= 1e-6


TABLE6_LOWER_H, TABLE6_UPPER_H = [1, 3, 5, 7, 9, 21], [11, 13, 15, 17, 19]


def test_eq20_21_on_the_papers_loop_is_the_recorded_reproduction():
    # Eqs. (20)/(21) as printed, per actuator x: θ = ∠[P_x/(1 + L_x)], L_x = C_mx N_x P_x of
    # that actuator alone, continuous plant. The reproduction records these θ (and that they
    # are ≈ 91° rms from Table 6: the printed equations are not what Table 6 was designed
    # with, see diso_plant::afc); the same loop built here must give the same θ (1e-6°) and
    # equal the numpy formula (1e-9°).
    got = []
    refs = []
    for c, notches, modes, harmonics in (
        (C_MLP, TABLE3A, TABLE1, TABLE6_LOWER_H),
        (C_MUP, TABLE4A, TABLE2, TABLE6_UPPER_H),
    ):
        n = [ns.design_notch(FS, f0, zn, zd) for f0, zn, zd in notches]
        plant = [[m] for m in continuous_modes(modes)]
        l_own = [[c, *n, m] for m in continuous_modes(modes)]
        f = 10.0 * np.asarray(harmonics)
        got += list(ns.afc_theta_eq20(plant, l_own, FS, f))
        s_ = 1j * 2 * np.pi * f
        p = sum(np.polyval(m[1], -s_) / np.polyval(m[2], -s_) for m in continuous_modes(modes))
        w = -2 * np.pi * f / FS
        cn = h_at(np.asarray(c[0]), np.asarray(c[1]), w) * np.prod([h_at(b, a, w) for b, a in n], axis=0)
        refs += list(-np.degrees(np.angle(p / (1 + cn * p))))
    assert np.max(np.abs(wrap_deg(np.asarray(got) - refs))) <= 1e-9
    golden = json.loads((ROOT / "crates/nanoservo-cli/tests/data/reproduce_all.json").read_text())
    recorded = golden["afc-diso"]["closed_loop"]["theta_eq20_21_deg"]
    assert np.max(np.abs(wrap_deg(np.asarray(got) - recorded))) <= 1e-6


def run_loop(theta_deg, n=20000):
    """e = d − G u, u = AfcBank(e): G = 0.8 z^-3 (a pure delay), d a 50 Hz sinusoid at 2 kHz.
    Returns |e| over the last 200 samples (2 periods of the 10 Hz base)."""
    period, harm = ns.afc_period([50.0], FS)
    bank = ns.AfcBank.from_harmonics(harm, period, [2e-2], [theta_deg])
    k = np.arange(n)
    d = np.sin(2 * np.pi * 50.0 * k / FS + 0.3)
    u_hist = [0.0, 0.0, 0.0]
    e = np.empty(n)
    for i in range(n):
        e[i] = d[i] - 0.8 * u_hist[-3]
        u_hist.append(float(bank.process([e[i]])[0]))
    return np.max(np.abs(e[-200:]))


def test_designed_theta_converges_and_its_opposite_diverges():
    # The criterion of diso_plant::afc: a channel converges iff cos(θ − ∠G) > 0. With θ from
    # afc_theta_for_path on G = 0.8 z^-3 the 50 Hz disturbance is cancelled (residual < 1e-6
    # of its amplitude after 10 s); with θ + 180° the channel's loop is unstable and the
    # error grows above the disturbance.
    theta = ns.afc_theta_for_path(([0, 0, 0, 0.8], [1.0]), FS, [50.0])[0]
    assert theta == pytest.approx(-3 * 360 * 50 / FS, abs=1e-9)
    good, bad = run_loop(theta), run_loop(theta + 180.0)
    print(f"AFC 50 Hz through 0.8 z^-3: residual {good:.3e} (θ designed), {bad:.3e} (θ + 180°)")
    assert good < 1e-6
    assert bad > 1.0


def test_from_harmonics_equals_the_frequency_constructor():
    e = np.random.default_rng(153).standard_normal(2000)
    a = ns.AfcBank([10.0, 30.0], FS, [1e-3, 2e-3], [-10.0, -40.0]).process(e)
    b = ns.AfcBank.from_harmonics([1, 3], 200, [1e-3, 2e-3], [-10.0, -40.0]).process(e)
    np.testing.assert_array_equal(a, b)


def test_errors():
    with pytest.raises(ValueError, match="freqs_hz"):
        ns.afc_theta_eq15(([0.0, 1.0], [1.0]), FS, [1500.0])
    with pytest.raises(ValueError):
        ns.AfcBank.from_harmonics([1], 200, [0.0], [0.0])  # λ ≤ 0
    with pytest.raises(ValueError):
        ns.AfcBank.from_harmonics([150], 200, [1e-3], [0.0])  # above Nyquist
    assert ns.afc_period([20.0, 60.0, 100.0], 10_000.0) == (500, [1, 3, 5])
    with pytest.raises(ValueError, match="1500"):
        ns.afc_period([1500.0], FS)  # above fs/2
