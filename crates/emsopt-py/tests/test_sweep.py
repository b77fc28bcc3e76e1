"""emsopt.sweep against `emsopt sweep`: the same checks and the same numbers."""

import csv
import io

import pytest

import emsopt

AXES = {"battery.capacity_ah": [40, 100], "initial.soc_case1_pct": [70.0, 80.0]}
STRATEGIES = ["BL1", "OPTI1", "RT1"]


def test_same_rows_as_the_cli_results_csv(cli, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        'strategies = ["BL1", "OPTI1", "RT1"]\n[axes]\n'
        '"battery.capacity_ah" = [40, 100]\n"initial.soc_case1_pct" = [70.0, 80.0]\n'
    )
    p = cli("sweep", f, "--out", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    want = list(csv.DictReader(io.StringIO((tmp_path / "out" / "results.csv").read_text())))
    rows = emsopt.sweep(axes=AXES, strategies=STRATEGIES)
    assert len(rows) == len(want) == 12
    for mine, theirs in zip(rows, want):
        assert list(mine) == list(theirs)
        for k, v in theirs.items():
            if k == "solve_time_ms":
                continue
            m = mine[k]
            if m is None:
                assert v == ""
            elif isinstance(m, (int, float)) and not isinstance(m, bool):
                assert m == float(v), (k, m, v)
            else:
                assert str(m).lower() == v.lower(), (k, m, v)


def test_thread_count_does_not_change_the_numbers():
    one = emsopt.sweep(points=[{"battery.capacity_ah": 40}, {"battery.capacity_ah": 90}],
                       strategies=STRATEGIES, threads=1)
    two = emsopt.sweep(points=[{"battery.capacity_ah": 40}, {"battery.capacity_ah": 90}],
                       strategies=STRATEGIES, threads=2)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "solve_time_ms"} for r in rows]  # noqa: E731
    assert strip(one) == strip(two) and len(one) == 6


def test_checks_before_running(cli, tmp_path):
    with pytest.raises(emsopt.ScenarioError, match="is no section"):
        emsopt.sweep(axes={"batery.capacity_ah": [40]})
    with pytest.raises(emsopt.ScenarioError, match="axis value battery.capacity_ah=-1"):
        emsopt.sweep(axes={"battery.capacity_ah": [40, -1]})
    with pytest.raises(emsopt.ScenarioError, match="both"):
        emsopt.sweep(axes=AXES, points=[{"battery.capacity_ah": 40}])
    with pytest.raises(emsopt.ScenarioError, match="nothing to sweep"):
        emsopt.sweep()
    with pytest.raises(emsopt.ScenarioError, match="threads = 0"):
        emsopt.sweep(axes={"battery.capacity_ah": [40]}, threads=0)
    with pytest.raises(emsopt.ScenarioError, match="lists 40 twice"):
        emsopt.sweep(axes={"battery.capacity_ah": [40, 40]})


def test_as_frame():
    pd = pytest.importorskip("pandas")
    df = emsopt.sweep(axes={"battery.capacity_ah": [40]}, strategies=["BL1"], as_frame=True)
    assert isinstance(df, pd.DataFrame) and list(df["name"]) == ["BL1"]


def test_a_sampled_design_is_the_clis_and_reproducible(cli, tmp_path):
    design = {"sampler": "latin_hypercube", "count": 4, "seed": 11,
              "ranges": {"battery.capacity_ah": [40.0, 100.0]}}
    f = tmp_path / "d.toml"
    f.write_text(
        'strategies = ["BL1", "RT1"]\n[design]\nsampler = "latin_hypercube"\ncount = 4\n'
        'seed = 11\n[design.ranges]\n"battery.capacity_ah" = [40.0, 100.0]\n'
    )
    p = cli("sweep", f, "--out", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    want = list(csv.DictReader(io.StringIO((tmp_path / "out" / "results.csv").read_text())))
    rows = emsopt.sweep(design=design, strategies=["BL1", "RT1"])
    assert [r["point"] for r in rows] == [r["point"] for r in want]
    assert len({r["point"] for r in rows}) == 4
    again = emsopt.sweep(design=design, strategies=["BL1", "RT1"])
    assert [r["point"] for r in again] == [r["point"] for r in rows]
    with pytest.raises(ValueError, match="design with axes or points"):
        emsopt.sweep(design=design, axes={"battery.capacity_ah": [40]})
    with pytest.raises(Exception, match="low < high"):
        emsopt.sweep(design={**design, "ranges": {"battery.capacity_ah": [100.0, 40.0]}})
