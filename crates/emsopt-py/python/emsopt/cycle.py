"""``emsopt.Cycle``: a drive cycle in memory, from a measurement file or from arrays, written
as the cycle CSV that the command-line program and every scenario read.

The samples are kept as they were logged (irregular time stamps, gaps, noise): the
scenario's ``cycle.max_gap_s`` and ``cycle.smoothing_s`` and the resampling to
``time_step_s`` apply when a run reads the CSV, as for any logged drive.
"""

from __future__ import annotations

import difflib
import os
import pathlib
import tempfile
from typing import Dict, List, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from ._native import DataError, FileError

#: A speed channel's unit (lower case, spaces removed) and its factor to m/s.
SPEED_UNITS: Dict[str, float] = {
    "m/s": 1.0, "mps": 1.0, "m.s-1": 1.0, "m*s^-1": 1.0,
    "km/h": 1.0 / 3.6, "kmh": 1.0 / 3.6, "kph": 1.0 / 3.6, "km/hr": 1.0 / 3.6, "km.h-1": 1.0 / 3.6,
    "mph": 0.44704, "mi/h": 0.44704,
}
#: A grade channel's unit and its factor to percent; a fraction ("", "-", "1") is refused
#: unless given explicitly as ``grade_unit="fraction"``, since a bare number could be either.
GRADE_UNITS: Dict[str, float] = {
    "%": 1.0, "pct": 1.0, "percent": 1.0, "fraction": 100.0,
}
_ANGLE_UNITS = {"deg": np.pi / 180.0, "°": np.pi / 180.0, "degree": np.pi / 180.0, "rad": 1.0}
#: The highest gear a cycle may name (the 5-speed manual).
MAX_GEAR = 5

PathLike = Union[str, os.PathLike]


def _key(unit: Optional[str]) -> str:
    return "" if unit is None else "".join(str(unit).split()).lower()


def _speed_factor(unit: Optional[str], channel: str, given: bool) -> float:
    k = _key(unit)
    if k in SPEED_UNITS:
        return SPEED_UNITS[k]
    where = "speed_unit" if given else f"channel {channel!r} has unit {unit!r}, which"
    raise DataError(f"{where} is not a speed unit emsopt knows ({', '.join(sorted(SPEED_UNITS))}); "
                    f"name it with speed_unit=\"km/h\" (or \"m/s\", \"mph\")")


def _grade_to_pct(values: np.ndarray, unit: Optional[str], channel: str, given: bool) -> np.ndarray:
    k = _key(unit)
    if k in GRADE_UNITS:
        return values * GRADE_UNITS[k]
    if k in _ANGLE_UNITS:
        return np.tan(values * _ANGLE_UNITS[k]) * 100.0
    where = "grade_unit" if given else f"channel {channel!r} has unit {unit!r}, which"
    raise DataError(f"{where} is not a grade unit emsopt knows (%, fraction, deg, rad); "
                    f"name it with grade_unit=\"%\" (or \"fraction\", \"deg\", \"rad\")")


def _finite(name: str, a: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise DataError(f"{name}[{bad[0]}] is {float(a[bad[0]])!r}: every sample must be a finite number "
                        f"({bad.size} are not)")


class Cycle:
    """A drive cycle: time stamps (s), speed (m/s), optionally the gear (0 = neutral, 1..5)
    and the road grade (%), at the samples as logged.

    ``Cycle(time_s, speed_mps=... | speed_kmh=..., gear=None, grade_pct=None, name="cycle")``
    checks what a run would refuse later (lengths, finite numbers, strictly increasing time,
    speeds ≥ 0, whole gears in 0..5) and names the array and the index.
    """

    def __init__(self, time_s: ArrayLike, speed_mps: Optional[ArrayLike] = None, *,
                 speed_kmh: Optional[ArrayLike] = None, gear: Optional[ArrayLike] = None,
                 grade_pct: Optional[ArrayLike] = None, name: str = "cycle",
                 notes: Optional[List[str]] = None) -> None:
        if (speed_mps is None) == (speed_kmh is None):
            raise DataError("give the speed once: speed_mps=... or speed_kmh=...")
        t = np.array(time_s, dtype=np.float64).reshape(-1)
        v = (np.array(speed_mps, dtype=np.float64) if speed_mps is not None
             else np.array(speed_kmh, dtype=np.float64) / 3.6).reshape(-1)
        if t.size < 2:
            raise DataError(f"time_s has {t.size} samples: a cycle needs at least 2")
        arrays = {"time_s": t, "speed_mps": v}
        g = None if gear is None else np.array(gear, dtype=np.float64).reshape(-1)
        p = None if grade_pct is None else np.array(grade_pct, dtype=np.float64).reshape(-1)
        if g is not None:
            arrays["gear"] = g
        if p is not None:
            arrays["grade_pct"] = p
        for k, a in arrays.items():
            if a.size != t.size:
                raise DataError(f"{k} has {a.size} samples and time_s {t.size}: give one per time stamp")
            _finite(k, a)
        steps = np.diff(t)
        if (steps <= 0).any():
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise DataError(f"time_s[{i}] = {float(t[i])!r} does not increase (time_s[{i - 1}] = {float(t[i - 1])!r}); "
                            "times must be strictly increasing")
        if (v < 0).any():
            i = int(np.flatnonzero(v < 0)[0])
            raise DataError(f"speed[{i}] = {v[i] * 3.6:.3f} km/h is negative; speeds must be ≥ 0")
        if g is not None and ((g != np.round(g)) | (g < 0) | (g > MAX_GEAR)).any():
            i = int(np.flatnonzero((g != np.round(g)) | (g < 0) | (g > MAX_GEAR))[0])
            raise DataError(f"gear[{i}] = {float(g[i])!r} is not a gear; use 0 (neutral) to {MAX_GEAR}")
        self.time_s = t
        self.speed_mps = v
        self.gear = None if g is None else g.astype(np.int64)
        self.grade_pct = p
        self.name = str(name)
        #: What was done to the samples on the way in (time shifted, span trimmed, units).
        self.notes: List[str] = list(notes or [])

    @property
    def speed_kmh(self) -> np.ndarray:
        return self.speed_mps * 3.6

    def __len__(self) -> int:
        return int(self.time_s.size)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Cycle):
            return NotImplemented

        def same(a: Optional[np.ndarray], b: Optional[np.ndarray]) -> bool:
            if a is None or b is None:
                return a is None and b is None
            return bool(np.array_equal(a, b))

        return (self.name == other.name and same(self.time_s, other.time_s)
                and same(self.speed_mps, other.speed_mps) and same(self.gear, other.gear)
                and same(self.grade_pct, other.grade_pct))

    def __repr__(self) -> str:
        extra = "".join(f", {k}" for k, a in (("gear", self.gear), ("grade_pct", self.grade_pct)) if a is not None)
        return (f"<emsopt.Cycle {self.name!r}: {len(self)} samples over {self.time_s[-1] - self.time_s[0]:.1f} s"
                f"{extra}>")

    @classmethod
    def from_mdf(cls, path: PathLike, speed: str, gear: Optional[str] = None,
                 grade: Optional[str] = None, *, speed_unit: Optional[str] = None,
                 grade_unit: Optional[str] = None, name: Optional[str] = None) -> "Cycle":
        """A cycle from an MDF measurement file (MDF 4 as INCA and CANape write it, or MDF 3),
        read with asammdf (``python3 -m pip install asammdf``).

        speed, gear, grade: the channels' names. Their units come from the file (``km/h``,
        ``m/s``, ``mph``; ``%``, ``deg``, ``rad`` for the grade) unless ``speed_unit`` or
        ``grade_unit`` names them (a grade ``"fraction"`` must be named: a bare number could
        be either). The cycle keeps the speed channel's time stamps, shifted to start at 0;
        the gear is held from its last sample (a gear channel is a state) and the grade is
        interpolated linearly at those stamps; where the channels do not all cover the
        speed's span the cycle is trimmed to their common span. ``notes`` says what was done.
        """
        try:
            from asammdf import MDF
        except ImportError as e:
            raise ImportError("Cycle.from_mdf needs asammdf: python3 -m pip install asammdf") from e
        p = pathlib.Path(os.fspath(path))
        if not p.is_file():
            raise FileError(f"{p}: no such MDF file")
        try:
            mdf = MDF(str(p))
        except Exception as e:  # asammdf raises many types for a file that is not MDF
            raise DataError(f"{p}: not a measurement file asammdf reads ({e})") from e
        try:
            def channel(which: str, channel_name: str):
                try:
                    s = mdf.get(channel_name)
                except Exception as e:
                    known = sorted(k for k in mdf.channels_db if k not in ("t", "time"))
                    lower = {k.lower(): k for k in known}
                    near = [lower[k] for k in difflib.get_close_matches(channel_name.lower(), list(lower), n=5)]
                    hint = f"; similar: {', '.join(near)}" if near else f"; it has: {', '.join(known[:12])}"
                    raise DataError(f"{p}: {which}={channel_name!r}: {e}{hint}") from e
                samples = np.asarray(s.samples)
                if samples.dtype.kind not in "fiub":
                    raise DataError(f"{p}: channel {channel_name!r} holds {samples.dtype} samples, not numbers "
                                    "(a text or byte-array channel)")
                return (np.asarray(s.timestamps, dtype=np.float64), samples.astype(np.float64),
                        getattr(s, "unit", "") or "")

            t, v, v_unit = channel("speed", speed)
            notes = []
            factor = _speed_factor(speed_unit if speed_unit is not None else v_unit, speed, speed_unit is not None)
            notes.append(f"speed from channel {speed!r} in {speed_unit or v_unit} ({t.size} samples)")
            others = {}
            if gear is not None:
                others["gear"] = channel("gear", gear)
            if grade is not None:
                others["grade"] = channel("grade", grade)
        finally:
            mdf.close()
        lo, hi = t[0], t[-1]
        for tt, _, _ in others.values():
            if tt.size == 0:
                raise DataError(f"{p}: a channel has no samples")
            lo, hi = max(lo, tt[0]), min(hi, tt[-1])
        if not lo < hi:
            raise DataError(f"{p}: the channels share no span of time (speed {t[0]:.3f}..{t[-1]:.3f} s)")
        keep = (t >= lo) & (t <= hi)
        if not keep.all():
            notes.append(f"trimmed to {lo:.3f}..{hi:.3f} s, the span every channel covers "
                         f"({int((~keep).sum())} speed samples dropped)")
        t, v = t[keep], v[keep]
        g = p_pct = None
        if "gear" in others:
            tg, vg, _ = others["gear"]
            g = vg[np.searchsorted(tg, t, side="right") - 1]
            notes.append(f"gear from channel {gear!r}, held from its last sample")
        if "grade" in others:
            tp, vp, p_unit = others["grade"]
            unit: str = grade_unit if grade_unit is not None else p_unit
            p_pct = _grade_to_pct(np.interp(t, tp, vp), unit, str(grade), grade_unit is not None)
            notes.append(f"grade from channel {grade!r} in {unit}, interpolated linearly")
        if t.size and t[0] != 0.0:
            notes.append(f"time shifted by {-t[0]:.6g} s to start at 0")
        return cls(t - t[0] if t.size else t, v * factor, gear=g, grade_pct=p_pct,
                   name=name if name is not None else p.stem, notes=notes)

    def csv_text(self) -> str:
        """The cycle as emsopt's cycle CSV: ``time_s,speed_mps[,gear][,grade_pct]``, every
        number written to round-trip exactly."""
        cols = ["time_s", "speed_mps"] + (["gear"] if self.gear is not None else []) \
            + (["grade_pct"] if self.grade_pct is not None else [])
        lines = [",".join(cols)]
        for i in range(len(self)):
            row = [repr(float(self.time_s[i])), repr(float(self.speed_mps[i]))]
            if self.gear is not None:
                row.append(str(int(self.gear[i])))
            if self.grade_pct is not None:
                row.append(repr(float(self.grade_pct[i])))
            lines.append(",".join(row))
        return "\n".join(lines) + "\n"

    def to_csv(self, path: PathLike) -> pathlib.Path:
        """Writes :meth:`csv_text` to ``path`` (a temporary file beside it, then renamed: never
        half written) and returns the path; ``emsopt energy --cycle PATH`` and a scenario's
        ``cycle.source`` read it."""
        p = pathlib.Path(os.fspath(path))
        folder = p.parent if str(p.parent) else pathlib.Path(".")
        if not folder.is_dir():
            raise FileError(f"{p}: the folder {folder} does not exist; create it first")
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
                f.write(self.csv_text())
            os.replace(tmp, p)
        except BaseException:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
            raise
        return p

    def to_scenario(self, path: PathLike, scenario=None):
        """Writes the cycle to ``path`` (:meth:`to_csv`) and returns ``scenario`` (the bundled
        default when None) with ``cycle.source`` set to it, checked as a run would check it."""
        from ._native import Scenario

        written = self.to_csv(path).resolve()
        base = Scenario.default() if scenario is None else scenario
        return base.with_values({"cycle.source": str(written)})
