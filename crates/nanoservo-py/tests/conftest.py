"""Shared fixtures: the repository root and the `nanoservo` command-line binary.

The CLI is built once per session with cargo (release, as the README's commands run it), so
the comparisons run the binary of the same checkout the module was built from. `.ci/run`
sets NANOSERVO_BIN to the binary its test step has just built from the same checkout (a
`cargo build -p nanoservo-cli` there would rebuild it with other features).
"""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


@pytest.fixture(scope="session")
def cli():
    """A function running `nanoservo ARGS...` and returning (exit code, stdout, stderr)."""
    given = os.environ.get("NANOSERVO_BIN")
    binary = pathlib.Path(given) if given else build_cli()
    assert binary.is_file(), binary

    def run(*args):
        p = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


def build_cli():
    """`cargo build --release -p nanoservo-cli --bin nanoservo`; the binary's path."""
    subprocess.run(
        ["cargo", "build", "--release", "-p", "nanoservo-cli", "--bin", "nanoservo"],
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
    return pathlib.Path(json.loads(meta.stdout)["target_directory"]) / "release" / "nanoservo"


@pytest.fixture(scope="session")
def cli_json(cli):
    """`nanoservo ARGS... --json` parsed; fails the test if the CLI fails."""

    def run(*args):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return run
