"""emsopt.Cycle: from arrays and from MDF 4 files (asammdf), written as the cycle CSV that the
command-line program and a scenario read."""

import json
import os

import numpy as np
import pytest

import emsopt
from conftest import ROOT

RURAL = ROOT / "data" / "cycles" / "artemis_rural_road.csv"


def rural():
    raw = np.loadtxt(RURAL, delimiter=",", skiprows=1)
    return raw[:, 0], raw[:, 1]


def cli_energy(cli, source):
    p = cli("energy", "--cycle", source, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


ENERGY_KEYS = ("duration_s", "distance_km", "traction_kj", "drag_kj", "rolling_kj", "braking_kj")


def test_arrays_to_csv_are_the_bundled_cycle_to_the_bit(cli, tmp_path):
    t, v = rural()
    cycle = emsopt.Cycle(t, speed_kmh=v, name="rural")
    path = cycle.to_csv(tmp_path / "rural.csv")
    assert sorted(os.listdir(tmp_path)) == ["rural.csv"]  # no temporary file left behind
    assert path.read_text().splitlines()[0] == "time_s,speed_mps"
    # The CLI reads what Python wrote: the same numbers as the bundled cycle, not close ones.
    mine, bundled = cli_energy(cli, path), cli_energy(cli, "artemis_rural_road")
    for k in ENERGY_KEYS:
        assert mine[k] == bundled[k], k
    # So does emsopt.energy, given the Cycle itself.
    py = emsopt.energy(cycle)
    for k in ENERGY_KEYS:
        assert py[k] == bundled[k], k


def test_a_cycle_checks_its_arrays():
    with pytest.raises(emsopt.DataError, match=r"time_s\[2\] = 1.0 does not increase"):
        emsopt.Cycle([0, 1, 1], [0, 1, 2])
    with pytest.raises(emsopt.DataError, match=r"speed\[1\] = -3.600 km/h is negative"):
        emsopt.Cycle([0, 1, 2], [0, -1, 2])
    with pytest.raises(emsopt.DataError, match=r"gear\[0\] = 2.5 is not a gear"):
        emsopt.Cycle([0, 1], [0, 1], gear=[2.5, 2])
    with pytest.raises(emsopt.DataError, match=r"grade_pct\[1\] is nan"):
        emsopt.Cycle([0, 1], [0, 1], grade_pct=[0, float("nan")])
    with pytest.raises(emsopt.DataError, match="grade_pct has 1 samples and time_s 2"):
        emsopt.Cycle([0, 1], [0, 1], grade_pct=[0])
    with pytest.raises(emsopt.DataError, match="give the speed once"):
        emsopt.Cycle([0, 1], [0, 1], speed_kmh=[0, 3.6])


asammdf = pytest.importorskip("asammdf", reason="Cycle.from_mdf needs asammdf (optional)")


def write_mdf(path, t0=100.0):
    """The Artemis Rural Road logged as a CAN logger would: the speed in km/h at 10 Hz, the
    gear at 1 Hz from 2 s after the speed starts, the grade in degrees at 2 Hz."""
    t, v = rural()
    t10 = np.arange(0.0, t[-1] + 1e-9, 0.1)
    v10 = np.interp(t10, t, v)
    tg = np.arange(2.0, t[-1] + 1e-9, 1.0)
    vg = np.interp(tg, t, v)
    # Engaged (gear 1 at least) from the sample before the car moves: a gear is held a second.
    moving = np.maximum(vg, np.interp(tg + 1.0, t, v)) > 0
    gear = np.where(moving, np.minimum(5, 1 + (vg // 25)), 0).astype(np.int8)
    tp = np.arange(0.0, t[-1] + 1e-9, 0.5)
    grade_deg = 0.8 * np.sin(tp / 120.0)
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(v10, t10 + t0, name="VehSpd", unit="km/h")], comment="speed")
    mdf.append([asammdf.Signal(gear, tg + t0, name="GearAct", unit="")], comment="gear")
    mdf.append([asammdf.Signal(grade_deg, tp + t0, name="RoadGrade", unit="deg")], comment="grade")
    mdf.append([asammdf.Signal(v10 / 1.609344, t10 + t0, name="VehSpdMph", unit="mph"),
                asammdf.Signal(v10, t10 + t0, name="VehSpdRaw", unit="")], comment="others")
    mdf.save(str(path), overwrite=True)
    return t, v


def test_mdf4_speed_reads_into_a_cycle_the_cli_and_a_run_take(cli, tmp_path):
    mf4 = tmp_path / "drive.mf4"
    write_mdf(mf4)
    t, _ = rural()
    cycle = emsopt.Cycle.from_mdf(mf4, speed="VehSpd")
    assert cycle.name == "drive" and cycle.time_s[0] == 0.0 and len(cycle) == round(t[-1] * 10) + 1
    assert any("shifted by -100 s" in n for n in cycle.notes), cycle.notes
    clean = cli_energy(cli, "artemis_rural_road")
    logged = cli_energy(cli, cycle.to_csv(tmp_path / "drive.csv"))
    # 10 Hz samples on straight lines between the 1 Hz ones: the same drive. `energy` integrates
    # at the log's own samples (the acceleration of each 0.1 s step), so the energies agree to
    # the quadrature's difference, not to the bit.
    for k in ("duration_s", "distance_km"):
        assert logged[k] == pytest.approx(clean[k], rel=1e-12), k
    for k in ("traction_kj", "braking_kj"):
        assert logged[k] == pytest.approx(clean[k], rel=5e-4), k
    # A unit in mph is converted; the same speeds.
    mph = emsopt.Cycle.from_mdf(mf4, speed="VehSpdMph")
    np.testing.assert_allclose(mph.speed_mps, cycle.speed_mps, rtol=1e-12, atol=1e-12)
    # Through a run: the scenario reads the CSV the cycle wrote.
    s = cycle.to_scenario(tmp_path / "run.csv")
    assert s.get("cycle.source") == str((tmp_path / "run.csv").resolve())
    r = emsopt.run(s, strategies=["BL1"])
    ref = emsopt.run(strategies=["BL1"])
    a, b = r.summary["strategies"][0], ref.summary["strategies"][0]
    assert a["fuel_g"] == pytest.approx(b["fuel_g"], rel=1e-9)


def test_mdf4_gear_and_grade_are_held_interpolated_and_trimmed(tmp_path):
    mf4 = tmp_path / "drive.mf4"
    t, v = write_mdf(mf4)
    c = emsopt.Cycle.from_mdf(mf4, speed="VehSpd", gear="GearAct", grade="RoadGrade", name="logged")
    # The gear starts 2 s after the speed: the cycle keeps the span all three cover.
    assert c.time_s[0] == 0.0 and len(c) == round(t[-1] * 10) + 1 - 20
    span = f"trimmed to 102.000..{100 + t[-1]:.3f} s"
    assert any(n.startswith(span) and "20 speed samples dropped" in n for n in c.notes), c.notes
    # Held, not interpolated: between two 1 Hz gear samples the earlier one holds.
    raw_t = np.arange(2.0, t[-1] + 1e-9, 1.0)
    raw_v = np.interp(raw_t, t, v)
    raw_g = np.where(np.maximum(raw_v, np.interp(raw_t + 1.0, t, v)) > 0, np.minimum(5, 1 + (raw_v // 25)), 0)
    i = np.searchsorted(raw_t, c.time_s + 2.0 + 1e-9, side="right") - 1
    np.testing.assert_array_equal(c.gear, raw_g[i].astype(np.int64))
    # Interpolated linearly between the 2 Hz samples, degrees to percent: tan(angle) * 100.
    tp = np.arange(0.0, t[-1] + 1e-9, 0.5)
    want = np.tan(np.radians(np.interp(c.time_s + 2.0, tp, 0.8 * np.sin(tp / 120.0)))) * 100
    np.testing.assert_allclose(c.grade_pct, want, rtol=0, atol=1e-9)
    head = c.csv_text().splitlines()[0]
    assert head == "time_s,speed_mps,gear,grade_pct"


def test_mdf_mistakes_are_named(tmp_path):
    mf4 = tmp_path / "drive.mf4"
    write_mdf(mf4)
    with pytest.raises(emsopt.DataError, match="'VehSpdRaw' has unit '', which is not a speed unit.*speed_unit"):
        emsopt.Cycle.from_mdf(mf4, speed="VehSpdRaw")
    # Naming the unit is the fix.
    named = emsopt.Cycle.from_mdf(mf4, speed="VehSpdRaw", speed_unit="km/h")
    assert named.speed_mps.tobytes() == emsopt.Cycle.from_mdf(mf4, speed="VehSpd").speed_mps.tobytes()
    with pytest.raises(emsopt.DataError, match=r"speed='VehicleSpeed'.*similar|speed='VehicleSpeed'.*it has"):
        emsopt.Cycle.from_mdf(mf4, speed="VehicleSpeed")
    with pytest.raises(emsopt.DataError, match="similar: VehSpd"):
        emsopt.Cycle.from_mdf(mf4, speed="vehspd_")
    with pytest.raises(emsopt.FileError, match="no such MDF file"):
        emsopt.Cycle.from_mdf(tmp_path / "absent.mf4", speed="VehSpd")
    junk = tmp_path / "junk.mf4"
    junk.write_bytes(b"not a measurement file\n" * 10)
    with pytest.raises(emsopt.DataError, match="not a measurement file"):
        emsopt.Cycle.from_mdf(junk, speed="VehSpd")
