"""emsopt.Scenario: loading, dotted keys, and every error kind as an exception carrying
the CLI's message."""

import pathlib

import pytest

import emsopt
from conftest import ROOT


def cli_error(cli, path):
    p = cli("run", path)
    assert p.returncode == 2, p.stdout
    assert p.stderr.startswith("error: "), p.stderr
    return p.stderr[len("error: "):].strip()


def test_default_and_round_trip(tmp_path):
    d = emsopt.Scenario.default()
    assert d.label == "bundled default scenario"
    text = d.to_toml()
    again = emsopt.Scenario.from_toml(text)
    assert again.to_toml() == text
    f = tmp_path / "s.toml"
    f.write_text(text)
    assert emsopt.Scenario.from_toml(f).to_toml() == text
    assert emsopt.Scenario.from_toml(str(f)).label == str(f)


def test_with_values_sets_keys_and_leaves_the_original():
    d = emsopt.Scenario.default()
    big = d.with_values({"battery.capacity_ah": 90, "initial.soc_case1_pct": 70.5})
    assert big.get("battery.capacity_ah") == 90
    assert big.get("initial.soc_case1_pct") == 70.5
    assert d.get("battery.capacity_ah") != 90
    assert isinstance(big.get("battery"), dict)
    assert big != d and d.with_values({}) == d


def test_with_values_matches_a_sweep_point(tmp_path):
    """The same key through with_values and through a sweep gives the same numbers."""
    d = emsopt.Scenario.default()
    r = emsopt.run(d.with_values({"battery.capacity_ah": 40}), strategies=["BL1", "RT1"])
    rows = emsopt.sweep(axes={"battery.capacity_ah": [40]}, strategies=["BL1", "RT1"])
    by_name = {s["name"]: s for s in r.summary["strategies"]}
    for row in rows:
        assert row["fuel_corrected_g"] == by_name[row["name"]]["fuel_corrected_g"]


@pytest.mark.parametrize(
    "text, kind, words",
    [
        ("[battery\ncapacity_ah = 1\n", emsopt.ScenarioError, "line 1"),
        ("[battery]\ncapacity_ahh = 70\n", emsopt.ScenarioError, "capacity_ahh"),
        ("[battery]\ncapacity_ah = -70\n", emsopt.ModelError, "battery.capacity_ah"),
        ("[cycle]\nsource = \"nope\"\n", emsopt.ScenarioError, "no bundled cycle named 'nope'"),
        ("[cycle]\nsource = \"missing.csv\"\n", emsopt.FileError, "missing.csv"),
        ("[cycle]\nsource = \"bad.csv\"\n", emsopt.DataError, "bad.csv:3"),
    ],
)
def test_errors_are_exceptions_with_the_cli_message(cli, tmp_path, text, kind, words):
    (tmp_path / "bad.csv").write_text("time_s,speed_kmh\n0,0\n1,oops\n")
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(kind) as e:
        emsopt.Scenario.from_toml(f)
    assert words in str(e.value)
    assert str(e.value) == cli_error(cli, f)
    assert isinstance(e.value, emsopt.EmsoptError)


def test_with_values_errors():
    d = emsopt.Scenario.default()
    with pytest.raises(emsopt.ScenarioError, match="is no section"):
        d.with_values({"batery.capacity_ah": 70})
    with pytest.raises(emsopt.ScenarioError, match="capacity_ahh"):
        d.with_values({"battery.capacity_ahh": 70})
    with pytest.raises(emsopt.ScenarioError, match="invalid type"):
        d.with_values({"battery.capacity_ah": "seventy"})
    with pytest.raises(emsopt.ModelError, match="battery.capacity_ah"):
        d.with_values({"battery.capacity_ah": 0})
    with pytest.raises(TypeError, match="cannot be a scenario value"):
        d.with_values({"battery.capacity_ah": object()})
    with pytest.raises(KeyError, match="there are"):
        d.get("battery.nope")


def test_relative_paths_from_the_file_folder(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "cycle.csv").write_text((ROOT / "data" / "cycles" / "artemis_rural_road.csv").read_text())
    f = tmp_path / "s.toml"
    f.write_text('[cycle]\nsource = "data/cycle.csv"\n')
    s = emsopt.Scenario.from_toml(f)
    assert pathlib.Path(s.base_dir) == tmp_path
    r = emsopt.run(s, strategies=["BL1"])
    assert r.summary["duration_s"] > 0
    with pytest.raises(emsopt.FileError, match="data/cycle.csv"):
        emsopt.Scenario.from_toml(f.read_text(), base_dir=tmp_path / "elsewhere")
