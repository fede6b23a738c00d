"""MisoController (the N-actuator controller of an [[actuator]] scenario) against the closed
loop of `nanoservo run --out DIR`: fed the recorded error e, it returns exactly the recorded
commands u (the simulator rounds e once to the controller's float type and records exactly
what the controller saw and returned; trace.csv writes shortest round-trip decimals)."""

import csv

import numpy as np
import pytest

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
