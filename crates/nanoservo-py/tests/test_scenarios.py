"""Scenario runs, reproductions and exports against the command line: the same JSON (keys
and numbers) for every scenario file in scenarios/, and the CLI's one-line errors as
ValueError."""

import json

import pytest

import nanoservo as ns
from conftest import SCENARIOS

assert SCENARIOS, "no scenario files found"


@pytest.mark.parametrize("float_type", ["f64", "f32"])
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_run_scenario_equals_cli_json(cli_json, path, float_type):
    ours = ns.run_scenario(path, float=float_type)
    assert isinstance(ours, dict) and ours
    assert ours == cli_json("run", path, "--float", float_type)


def test_run_scenario_overrides_are_the_cli_set(cli_json):
    path = next(p for p in SCENARIOS if p.name == "afc_diso.toml")
    overrides = {"duration_s": 2.0, "actuator[0].afc.lambda": 0.004, "afc_scheme": "shared"}
    ours = ns.run_scenario(str(path), overrides=overrides, float="f32")
    ref = cli_json(
        "run", path, "--float", "f32",
        "--set", "duration_s=2.0", "--set", "actuator[0].afc.lambda=0.004", "--set", "afc_scheme=shared",
    )
    assert ours == ref
    assert ours != ns.run_scenario(path, float="f32")  # the overrides changed the run


@pytest.mark.parametrize("name", ns.reproduction_names())
def test_reproduce_equals_cli_json(cli_json, name):
    assert ns.reproduce(name) == cli_json("reproduce", name)


def test_reproduction_names_are_the_cli_list(cli):
    code, out, _ = cli("reproduce", "list")
    assert code == 0
    listed = [line.split()[0] for line in out.splitlines()[2:] if line.strip()]
    assert ns.reproduction_names() == listed


@pytest.mark.parametrize("fmt", ["json", "c", "rust"])
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_export_equals_cli(cli, path, fmt):
    for convention in ("papers",) if fmt == "json" else ("papers", "cmsis"):
        code, out, err = cli("export", path, "--format", fmt, "--convention", convention)
        assert code == 0, err
        assert ns.export(path, format=fmt, convention=convention) == out
    if fmt == "json":
        json.loads(ns.export(path))


def cli_error(cli, *args):
    code, out, err = cli(*args)
    assert code == 2 and out == "", (code, out, err)
    prefix = "nanoservo: error: "
    assert err.startswith(prefix) and err.count("\n") == 1
    return err[len(prefix):].rstrip("\n")


def test_bad_inputs_raise_value_error_with_the_cli_message(cli, tmp_path):
    good = next(p for p in SCENARIOS if p.name == "afc_diso.toml")
    bad_file = tmp_path / "bad.toml"
    bad_file.write_text('name = "x"\nsample_rate_hz = "fast"\n')
    cases = [
        (lambda: ns.run_scenario(tmp_path / "missing.toml"), ("run", tmp_path / "missing.toml")),
        (lambda: ns.run_scenario(bad_file), ("run", bad_file)),
        (lambda: ns.run_scenario(good, float="f16"), ("run", good, "--float", "f16")),
        (
            lambda: ns.run_scenario(good, overrides={"actuator[7].afc.lambda": 1.0}),
            ("run", good, "--set", "actuator[7].afc.lambda=1.0"),
        ),
        (lambda: ns.reproduce("nope"), ("reproduce", "nope")),
        (lambda: ns.export(good, format="pdf"), ("export", good, "--format", "pdf")),
        (lambda: ns.design_notch(2000.0, 1200.0, 0.02, 0.4),
         ("design", "notch", "--fs", "2000.0", "--f0", "1200.0", "--zeta-num", "0.02", "--zeta-den", "0.4")),
    ]
    for call, args in cases:
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value) == cli_error(cli, *args), args
    with pytest.raises(ValueError, match="not a bool, number, string or list"):
        ns.run_scenario(good, overrides={"duration_s": {"a": 1}})
