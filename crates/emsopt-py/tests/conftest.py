"""Shared fixtures: the CLI the Python package is compared with, and its outputs."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _cli() -> pathlib.Path:
    given = os.environ.get("EMSOPT_BIN")
    if given:
        return pathlib.Path(given)
    path = ROOT / "target" / "release" / "emsopt"
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "--locked", "-q"], cwd=ROOT, check=True)
    return path


@pytest.fixture(scope="session")
def cli():
    """Runs the emsopt CLI; returns the completed process (check=False)."""
    exe = _cli()

    def call(*args, cwd=None):
        return subprocess.run([str(exe), "-q", *map(str, args)], capture_output=True, text=True, cwd=cwd)

    return call


@pytest.fixture(scope="session")
def cli_run(cli, tmp_path_factory):
    """`emsopt run --out DIR --no-report --json` on the bundled default: (summary, DIR)."""
    out = tmp_path_factory.mktemp("cli_run")
    p = cli("run", "--out", out, "--no-report", "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), out


@pytest.fixture(scope="session")
def default_result():
    import emsopt

    return emsopt.run()


def without_times(v):
    """A summary without its solve times (they differ run to run)."""
    if isinstance(v, dict):
        return {k: without_times(x) for k, x in v.items() if k != "solve_time_ms"}
    if isinstance(v, list):
        return [without_times(x) for x in v]
    return v


def read_csv(path):
    """A CSV as {column: list of str}, in column order."""
    lines = pathlib.Path(path).read_text().splitlines()
    head = lines[0].split(",")
    cols = {h: [] for h in head}
    for line in lines[1:]:
        for h, c in zip(head, line.split(",")):
            cols[h].append(c)
    return cols
