"""emsopt.sweep(out=DIR) runs into a folder as `emsopt sweep --out` does (resume, growth,
shards, the same files), and emsopt.read_sweep reads a folder back, exactly."""

import json

import pytest

import emsopt

AXES = {"battery.capacity_ah": [40, 100]}
STRATEGIES = ["BL1", "RT1"]


def untimed(rows):
    return [{k: v for k, v in r.items() if k != "solve_time_ms"} for r in rows]


def records(folder):
    return [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]


def test_a_folder_sweep_writes_the_clis_files_and_resumes(cli, tmp_path):
    out = tmp_path / "py"
    rows = emsopt.sweep(axes=AXES, strategies=STRATEGIES, out=out)
    for f in ("results.jsonl", "results.csv", "sweep_summary.json", "sweep.json"):
        assert (out / f).is_file(), f
    assert any(p.suffix == ".svg" for p in out.iterdir())
    # The rows are the in-memory sweep's (but for the solve times, wall clock).
    assert untimed(rows) == untimed(emsopt.sweep(axes=AXES, strategies=STRATEGIES))
    # The same sweep from the CLI into another folder: the same results.csv but the times.
    f = tmp_path / "s.toml"
    f.write_text('strategies = ["BL1", "RT1"]\n[axes]\n"battery.capacity_ah" = [40, 100]\n')
    p = cli("sweep", f, "--out", tmp_path / "cli")
    assert p.returncode == 0, p.stderr
    assert (json.loads((out / "sweep.json").read_text())["fingerprint"]
            == json.loads((tmp_path / "cli" / "sweep.json").read_text())["fingerprint"])
    assert untimed(emsopt.read_sweep(out, frame=None)) == untimed(
        emsopt.read_sweep(tmp_path / "cli", frame=None))
    # Rerun: nothing runs again (the records, solve times included, stay as they were).
    before = (out / "results.jsonl").read_text()
    again = emsopt.sweep(axes=AXES, strategies=STRATEGIES, out=out)
    assert (out / "results.jsonl").read_text() == before
    assert again == rows
    # Grown by a value: the two finished points are kept, only the new one runs.
    grown = emsopt.sweep(axes={"battery.capacity_ah": [40, 70, 100]}, strategies=STRATEGIES, out=out)
    assert len(grown) == 6
    kept = {r["point"]: r for r in records(out)}
    old = {r["point"]: r for r in json.loads("[" + ",".join(before.splitlines()) + "]")}
    for key in ("battery.capacity_ah=40", "battery.capacity_ah=100"):
        assert kept[key]["strategies"] == old[key]["strategies"]  # solve times too: not rerun
    # Renumbered to the grown sweep's points: 100 Ah was point 1, now 2.
    assert (old["battery.capacity_ah=100"]["point_index"], kept["battery.capacity_ah=100"]["point_index"]) == (1, 2)


def test_another_base_is_refused_unless_fresh(tmp_path):
    out = tmp_path / "py"
    emsopt.sweep(axes=AXES, strategies=["BL1"], out=out)
    with pytest.raises(emsopt.ScenarioError, match="another sweep.*--fresh"):
        emsopt.sweep(axes=AXES, strategies=["RT1"], out=out)
    rows = emsopt.sweep(axes=AXES, strategies=["RT1"], out=out, fresh=True)
    assert {r["name"] for r in rows} == {"RT1"}
    with pytest.raises(ValueError, match="out=DIR"):
        emsopt.sweep(axes=AXES, strategies=["BL1"], shard="1/2")


def test_shards_partition_the_sweep(tmp_path):
    whole = emsopt.sweep(axes={"battery.capacity_ah": [40, 55, 70, 100]}, strategies=["BL1"])
    parts = [emsopt.sweep(axes={"battery.capacity_ah": [40, 55, 70, 100]}, strategies=["BL1"],
                          out=tmp_path / str(k), shard=f"{k}/3") for k in (1, 2, 3)]
    assert [len(p) for p in parts] == [2, 1, 1]
    joined = sorted((r for p in parts for r in p), key=lambda r: r["point_index"])
    assert untimed(joined) == untimed(whole)
    with pytest.raises(ValueError, match="K/N"):
        emsopt.sweep(axes=AXES, strategies=["BL1"], out=tmp_path / "x", shard="4/3")


def test_read_sweep_frames(tmp_path):
    pd = pytest.importorskip("pandas")
    out = tmp_path / "py"
    rows = emsopt.sweep(axes=AXES, strategies=["BL1", "OPTI1", "RT1"], out=out)
    frame = emsopt.read_sweep(out)
    expected = emsopt.sweep(axes=AXES, strategies=["BL1", "OPTI1", "RT1"], as_frame=True)
    pd.testing.assert_frame_equal(frame.drop(columns="solve_time_ms"),
                                  expected.drop(columns="solve_time_ms"))
    assert frame["fuel_g"].tolist() == [r["fuel_g"] for r in rows]  # exact, from the JSONL
    pl = pytest.importorskip("polars")
    lazy = emsopt.read_sweep(out, frame="polars")
    assert lazy.shape == frame.shape
    assert lazy["fuel_g"].dtype == pl.Float64 and lazy["point_index"].dtype == pl.Int64
    assert lazy["converged"].dtype == pl.Boolean and lazy["name"].dtype == pl.Utf8
    assert lazy["fuel_g"].to_list() == frame["fuel_g"].tolist()
    # results.parquet, the CLI's columnar table, holds the same values, typed.
    table = pl.read_parquet(out / "results.parquet")
    assert table.height == lazy.height
    assert table["fuel_g"].dtype == pl.Float64 and table["point_index"].dtype == pl.Int64
    assert table["converged"].dtype == pl.Boolean and table["name"].dtype == pl.Utf8
    for name in table.columns:
        if name not in ("error",):
            assert table[name].to_list() == lazy[name].to_list(), name
    with pytest.raises(ValueError, match="frame="):
        emsopt.read_sweep(out, frame="excel")
    with pytest.raises(emsopt.FileError, match="results.jsonl"):
        emsopt.read_sweep(tmp_path / "nothing")
