"""Shared fixtures: the repository root and the `nanoservo` command-line binary.

The CLI is built once per session with cargo (release, as the README's commands run it), so
the comparisons run the binary of the same checkout the module was built from.
"""

import json
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


@pytest.fixture(scope="session")
def cli():
    """A function running `nanoservo ARGS...` and returning (exit code, stdout, stderr)."""
    subprocess.run(
        ["cargo", "build", "--release", "-p", "sim-harness", "--bin", "nanoservo"],
        cwd=ROOT,
        check=True,
    )
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    binary = pathlib.Path(json.loads(meta.stdout)["target_directory"]) / "release" / "nanoservo"
    assert binary.is_file(), binary

    def run(*args):
        p = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """`nanoservo ARGS... --json` parsed; fails the test if the CLI fails."""

    def run(*args):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return run
