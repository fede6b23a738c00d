"""The README's "In Python" example runs as written (matplotlib on the Agg backend, from the
repository root), and the type stubs name exactly the module's public API."""

import ast
import pathlib
import re

import matplotlib

import nanoservo as ns
from conftest import ROOT


def readme_python_block():
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## In Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_readme_example_runs(monkeypatch, capsys):
    matplotlib.use("Agg")
    monkeypatch.chdir(ROOT)
    scope = {}
    exec(compile(readme_python_block(), "README.md (In Python)", "exec"), scope)
    out = capsys.readouterr().out
    assert "PM " in out and "f32 error RMS" in out
    assert scope["y"].dtype.name == "float32"
    # the notch cuts 112 Hz: past the transient, y keeps the 50 Hz part only
    t, x, y = scope["t"], scope["x"], scope["y"]
    tail = t > 0.5
    assert abs(max(abs(y[tail])) - 1.0) < 0.1 < max(abs(x[tail]) - 1.0)


def test_stub_names_the_public_api():
    stub = ast.parse((pathlib.Path(__file__).parents[1] / "nanoservo.pyi").read_text())
    in_stub = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(ns) if not n.startswith("_") and n != "nanoservo"}
    assert in_stub == public
