"""Runs an emsopt FMU's win64 DLL under Wine and holds its outputs to the Linux library's, bit
for bit, on the measured signals of an `emsopt run` time series.

    python3 crates/emsopt-fmu/tests/wine_check.py RT1.fmu out/timeseries_RT1.csv 1 harness.exe

harness.exe is tests/wine/harness.c cross-built with mingw-w64: a co-simulation master that
loads binaries/win64/emsopt_fmu.dll and makes the FMI 2.0 calls a Windows tool makes. The
Linux side is FMPy's simulate_fmu on the same inputs (linux64 binary). Wine is
`WINE` (default /usr/lib/wine/wine64, Debian's wine64 package); its prefix is made fresh
under a temporary folder.
"""
import os
import struct
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu

import fmu_signals

fmu, series, case, harness = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
wine = os.environ.get("WINE", "/usr/lib/wine/wine64")
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
rows = fmu_signals.read_rows(series)
signals = fmu_signals.signals(rows, case)
real = list(fmu_signals.real_inputs(case))
ints = list(fmu_signals.INTEGER_INPUTS)
outputs = ["alternator_current", "alternator_setpoint"] + (["dcdc_current"] if case == 2 else [])
t = signals["time"]
dt = float(t[1] - t[0])

linux = simulate_fmu(fmu, start_time=float(t[0]), stop_time=float(t[-1]) + dt, output_interval=dt,
                     input=signals, output=outputs)

with tempfile.TemporaryDirectory(prefix="emsopt-wine-") as d:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    dll = os.path.join(d, "binaries", "win64", "emsopt_fmu.dll")
    if not os.path.isfile(dll):
        sys.exit(f"{fmu}: no binaries/win64/emsopt_fmu.dll")
    with open(os.path.join(d, "in.bin"), "wb") as f:
        f.write(struct.pack("<4I2d", len(real), len(ints), len(outputs), len(t), float(t[0]), dt))
        f.write(struct.pack(f"<{len(real) + len(ints) + len(outputs)}I",
                            *[vr[n] for n in real + ints + outputs]))
        for row in signals:
            f.write(struct.pack(f"<{len(real)}d", *[float(row[n]) for n in real]))
            f.write(struct.pack(f"<{len(ints)}i", *[int(row[n]) for n in ints]))
    # Wine sees the Linux root as drive Z:.
    win = lambda p: "Z:" + p.replace("/", "\\")
    resources = "file:///Z:" + os.path.join(d, "resources")
    env = dict(os.environ, WINEPREFIX=os.path.join(d, "prefix"), WINEDEBUG="-all")
    p = subprocess.run([wine, harness, win(dll), md.guid, resources, win(os.path.join(d, "in.bin")),
                        win(os.path.join(d, "out.bin"))], env=env, capture_output=True, text=True,
                       timeout=600)
    print(p.stdout.strip())
    if p.returncode != 0:
        sys.exit(f"harness under Wine failed ({p.returncode}): {p.stderr.strip()[-2000:]}")
    got = np.fromfile(os.path.join(d, "out.bin"), dtype="<f8").reshape(len(t), len(outputs))

ok = True
for j, name in enumerate(outputs):
    # FMPy records the start values first, then the outputs after each doStep.
    ref = np.asarray(linux[name][1 : len(t) + 1], dtype=np.float64)
    differ = int(np.sum(got[:, j].view(np.uint64) != ref.view(np.uint64)))
    print(f"RT{case} win64 DLL under Wine, {name}: {len(t)} steps, {differ} not bit-equal to the linux64 library")
    ok &= differ == 0
sys.exit(0 if ok else 1)
