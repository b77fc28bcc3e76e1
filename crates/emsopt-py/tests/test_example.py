"""The example script runs and says what it should."""

import os
import subprocess
import sys

from conftest import ROOT


def test_first_steps_runs(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "first_steps.py"), str(tmp_path)],
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "OPTI1" in p.stdout and "saving_pct" in p.stdout and "own loop" in p.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in p.stdout
    else:
        assert (tmp_path / "first_steps.png").stat().st_size > 10_000
