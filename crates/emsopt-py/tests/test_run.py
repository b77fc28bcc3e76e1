"""emsopt.run against `emsopt run`: the same summary and time series, bit for bit."""

import json
import math

import numpy as np
import pytest

import emsopt
from conftest import read_csv, without_times


def test_summary_is_the_cli_json(cli_run, default_result):
    summary, _ = cli_run
    assert without_times(default_result.summary) == without_times(summary)
    # The comparison is exact: a changed figure in the last bit would fail it.
    fuel = [s["fuel_corrected_g"] for s in default_result.summary["strategies"]]
    assert fuel == [s["fuel_corrected_g"] for s in summary["strategies"]]


def test_timeseries_equal_the_cli_csv(cli_run, default_result):
    _, out = cli_run
    assert default_result.strategies == ["BL1", "OPTI1", "RT1", "BL2", "OPTI2", "RT2"]
    for name in default_result.strategies:
        csv = read_csv(out / f"timeseries_{name}.csv")
        ts = default_result.timeseries(name)
        assert list(ts) == list(csv), name
        for col, cells in csv.items():
            got = ts[col]
            assert len(got) == len(cells), (name, col)
            if got.dtype.kind == "f":
                want = np.array([float(c) if c else math.nan for c in cells])
                same = (got == want) | (np.isnan(got) & np.isnan(want))
                assert same.all(), (name, col, np.flatnonzero(~same)[:5])
            elif got.dtype.kind == "i":
                assert got.tolist() == [int(c) for c in cells], (name, col)
            else:
                assert got.tolist() == cells, (name, col)
        assert default_result.timeseries_csv(name) == (out / f"timeseries_{name}.csv").read_text()


def test_units_are_in_the_names(default_result):
    units = default_result.units("RT2")
    assert units["speed_kmh"] == "km/h" and units["soc_fraction"] == "1"
    assert "supercap_voltage_v" in units
    assert "supercap_voltage_v" not in default_result.units("RT1")


def test_write_writes_what_the_cli_writes(cli_run, default_result, tmp_path):
    _, out = cli_run
    written = default_result.write(tmp_path / "made" / "here", report=False)
    assert sorted(written) == sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    for name in written:
        mine, theirs = tmp_path / "made" / "here" / name, out / name
        if name == "summary.json":
            assert without_times(json.loads(mine.read_text())) == without_times(json.loads(theirs.read_text()))
        else:
            assert mine.read_bytes() == theirs.read_bytes(), name


def test_write_with_report_makes_the_figures(default_result, tmp_path):
    written = default_result.write(tmp_path, zoom=(200.0, 320.0))
    assert "report.html" in written and any(n.endswith(".svg") for n in written)
    with pytest.raises(ValueError, match="start < end"):
        default_result.write(tmp_path, zoom=(320.0, 200.0))


def test_strategies_override_and_unknown_names(cli):
    r = emsopt.run(strategies=["bl1", "RT1"])
    assert r.strategies == ["BL1", "RT1"]
    with pytest.raises(emsopt.ScenarioError, match="no strategy named 'RT9'"):
        emsopt.run(strategies=["RT9"])
    with pytest.raises(emsopt.ScenarioError, match="name at least one"):
        emsopt.run(strategies=[])
    with pytest.raises(KeyError, match="not in this run"):
        r.timeseries("OPTI1")


def test_to_pandas(default_result):
    pd = pytest.importorskip("pandas")
    df = default_result.to_pandas("RT1")
    assert isinstance(df, pd.DataFrame)
    assert df["soc_fraction"].to_numpy().tolist() == default_result.timeseries("RT1")["soc_fraction"].tolist()


def test_a_failed_strategy_raises_with_the_others_results(tmp_path):
    # A rate limit that DP2 does not model: DP2 is refused, the others run.
    sc = emsopt.Scenario.default().with_values({"alternator.current_rate_limit_a_per_s": 500.0})
    with pytest.raises(emsopt.StrategyError, match="DP2") as e:
        emsopt.run(sc, strategies=["BL2", "DP2"])
    assert e.value.result.strategies == ["BL2"]


def test_with_dp_note_is_a_warning():
    # DP1 carries the rate limit's state where the battery does not polarise.
    sc = emsopt.Scenario.default().with_values(
        {"alternator.current_rate_limit_a_per_s": 500.0, "battery.polarisation.enabled": False})
    with pytest.warns(UserWarning, match="leaves DP2 out"):
        r = emsopt.run(sc, strategies=["BL1", "BL2"], with_dp=True)
    assert r.strategies == ["BL1", "BL2", "DP1"]


def test_energy_and_bundled_match_the_cli(cli):
    p = cli("energy", "--cycle", "wltc_class3b", "--json")
    assert p.returncode == 0, p.stderr
    assert emsopt.energy("wltc_class3b") == json.loads(p.stdout)
    car = emsopt.energy("wltc_class3b", vehicle={"mass_kg": 2000.0})
    assert car["traction_kj"] > emsopt.energy("wltc_class3b")["traction_kj"]
    listed = cli("list").stdout
    b = emsopt.bundled()
    for kind in ("cycles", "engines", "batteries"):
        assert b[kind], kind
        for item in b[kind]:
            assert item["name"] in listed and item["provenance"]
    with pytest.raises(emsopt.ScenarioError, match="no bundled cycle named 'nope'"):
        emsopt.energy("nope")
    with pytest.raises(emsopt.ModelError, match="mass_kg"):
        emsopt.energy("wltc_class3b", vehicle={"mass_kg": -1.0})
