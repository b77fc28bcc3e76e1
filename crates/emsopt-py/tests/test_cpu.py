"""emsopt.set_cpu / EMSOPT_CPU: either build of the hot loops, the same numbers."""

import os
import subprocess
import sys

import numpy as np
import pytest

import emsopt


def _run():
    return emsopt.run(strategies=["RT1", "RT2"])


def test_both_builds_give_the_same_bits():
    try:
        emsopt.set_cpu("baseline")
        assert emsopt.cpu() == "baseline"
        base = _run()
    finally:
        emsopt.set_cpu("auto")
    assert emsopt.cpu() in ("avx2", "baseline")
    best = _run()
    fuel = lambda r: [s["fuel_corrected_g"] for s in r.summary["strategies"]]
    assert fuel(base) == fuel(best)
    for name in ("RT1", "RT2"):
        a, b = base.timeseries(name), best.timeseries(name)
        for col in a:
            if a[col].dtype.kind == "f":
                assert np.array_equal(a[col], b[col], equal_nan=True), (name, col)
            else:
                assert a[col].tolist() == b[col].tolist(), (name, col)


def test_an_unknown_build_is_refused_by_name():
    with pytest.raises(ValueError, match="sse9"):
        emsopt.set_cpu("sse9")
    assert emsopt.cpu() in ("avx2", "baseline")


def _imported_with(value):
    env = dict(os.environ, EMSOPT_CPU=value)
    return subprocess.run(
        [sys.executable, "-c", "import emsopt; print(emsopt.cpu())"],
        env=env, capture_output=True, text=True,
    )


def test_the_environment_variable_is_read_at_import():
    r = _imported_with("baseline")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "baseline"
    r = _imported_with("fastest")
    assert r.returncode != 0
    assert "EMSOPT_CPU" in r.stderr and "fastest" in r.stderr
