"""MisoController (the N-actuator controller of an [[actuator]] scenario) against the closed
loop of `nanoservo run --out DIR`: fed the recorded error e, it returns exactly the recorded
commands u (the simulator rounds e once to the controller's float type and records exactly
what the controller saw and returned; trace.csv writes shortest round-trip decimals)."""

import csv

import numpy as np
import pytest
import scipy.signal as ss

import nanoservo as ns
from conftest import SCENARIOS

ACTUATOR_FILES = [p for p in SCENARIOS if p.name in ("afc_diso.toml", "piezo_two_mode.toml")]


def trace(cli, path, float_type, out):
    code, _, err = cli("run", path, "--float", float_type, "--set", "duration_s=0.5", "--out", out)
    assert code == 0, err
    with open(out / "trace.csv") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    u_cols = [i for i, h in enumerate(head) if h.startswith("u_")]
    return [h[2:] for h in np.array(head)[u_cols]], data[:, head.index("e")], data[:, u_cols]


@pytest.mark.parametrize("float_type", ["f64", "f32"])
@pytest.mark.parametrize("path", ACTUATOR_FILES, ids=lambda p: p.name)
def test_commands_equal_the_simulated_closed_loop(cli, tmp_path, path, float_type):
    names, e, u = trace(cli, path, float_type, tmp_path / "out")
    dtype = np.float32 if float_type == "f32" else np.float64
    ctl = ns.MisoController.from_scenario(path, overrides={"duration_s": 0.5}, dtype=dtype)
    assert ctl.actuators == names
    got = ctl.process(e)
    assert got.dtype == dtype and got.shape == u.shape
    np.testing.assert_array_equal(got.astype(np.float64), u)
    # state persists across calls and tick() is the same tick; reset() starts over
    ctl.reset()
    k = len(e) // 3
    parts = np.vstack([ctl.process(e[:k]), [ctl.tick(v) for v in e[k : k + 5]], ctl.process(e[k + 5 :])])
    np.testing.assert_array_equal(parts.astype(np.float64), u)


def test_scenario_without_actuator_stage_is_a_value_error():
    dcf = next(p for p in SCENARIOS if p.name == "dcf.toml")
    with pytest.raises(ValueError, match=r"\[\[actuator\]\]"):
        ns.MisoController.from_scenario(dcf)
    with pytest.raises(ValueError, match="cannot read the file"):
        ns.MisoController.from_scenario("no/such/file.toml")


def test_from_chains_equals_the_chain_written_out_in_scipy():
    # Two chains without limits: actuator i's command is N_i(C_i e) (lfilter of the main
    # controller, then sosfilt of the notches), plus for chain 0 an own AFC bank before the
    # notch, u = N (C e + a), a = AfcBank(e). Sections vs direct form, a few ε of the signal
    # amplified by the integrator of C_mlp over 3000 ticks: 1e-9 relative to max|u|.
    fs = 2000.0
    c_mlp = ([1.86, -1.14, -1.86, 1.14], [1.0, -2.52, 2.04, -0.52])
    c_up = ([0.5, 0.1], [1.0, -0.3])
    notches = [ns.design_notch(fs, 112.0, 0.02, 0.4), ns.design_notch(fs, 387.0, 0.02, 0.5)]
    bank = {"freqs_hz": [10.0, 30.0], "lambdas": [2e-3, 2e-3], "thetas_deg": [-11.0, -43.0]}
    ctl = ns.MisoController.from_chains(
        [
            {"controller": c_mlp, "notches": notches, "bank": bank, "injection": "before_notch"},
            {"controller": c_up},
        ],
        fs_hz=fs,
    )
    e = np.random.default_rng(171).standard_normal(3000) * 0.1
    u = ctl.process(e)
    assert u.shape == (3000, 2) and ctl.actuators == ["actuator 0", "actuator 1"]
    a = ns.AfcBank(bank["freqs_hz"], fs, bank["lambdas"], bank["thetas_deg"]).process(e)
    sos = np.array([np.r_[b, a_] for b, a_ in notches])
    ref0 = ss.sosfilt(sos, ss.lfilter(*c_mlp, e) + a)
    ref1 = ss.lfilter(*c_up, e)
    for got, ref in ((u[:, 0], ref0), (u[:, 1], ref1)):
        assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_from_chains_limit_and_errors():
    ctl = ns.MisoController.from_chains([{"controller": ([10.0], [1.0]), "limit": 2.0}])
    np.testing.assert_array_equal(ctl.process([0.1, 1.0, -1.0])[:, 0], [1.0, 2.0, -2.0])
    f32 = ns.MisoController.from_chains([{"controller": ([10.0], [1.0])}], dtype=np.float32)
    assert f32.process([0.1]).dtype == np.float32
    with pytest.raises(ValueError, match="^chain 0: "):
        ns.MisoController.from_chains([{"controller": ([1.0], [0.0])}])
    with pytest.raises(ValueError, match="^chain 0: 9 sections exceed"):
        ns.MisoController.from_chains([{"controller": ([1.0], [1.0]), "notches": [([1, 0, 0], [1, 0, 0])] * 9}])
    with pytest.raises(ValueError, match="fs_hz"):
        ns.MisoController.from_chains([{"controller": ([1.0], [1.0]), "bank": {"freqs_hz": [10.0], "lambdas": [1e-3], "thetas_deg": [0.0]}}])
    with pytest.raises(ValueError, match="injection"):
        ns.MisoController.from_chains([{"controller": ([1.0], [1.0])}], shared_injection="x")
