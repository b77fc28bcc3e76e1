#!/usr/bin/env bash
# emsopt's strategies against one FASTSim 3 forward pass, side by side in one run: FASTSim 3
# (from PyPI, into a throw-away venv) drives its 2012 Ford Fusion over the bundled Artemis
# Rural Road (1081 s); emsopt runs each strategy on its default scenario over the same cycle.
#   benches/fastsim_compare.sh [EMSOPT_BINARY] [REPEATS]   (default: target/release/emsopt 20)
# Times are the best of REPEATS: FASTSim's `SimDrive.run()` (construction excluded), emsopt's
# `solve_time_ms` from `emsopt run --json` (the strategy's solve: scenario reading and model
# building excluded). DP1, DP2 and OPTI2 are timed the best of 3. Prints each time and its
# ratio to the FASTSim pass. FASTSim needs `trace_miss_opts = "Allow"`: its Fusion cannot
# follow one acceleration of the cycle (at 120 s) within the default tolerance.
set -euo pipefail
cd "$(dirname "$0")/.."
emsopt="$(realpath "${1:-target/release/emsopt}")"
repeats="${2:-20}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check 'fastsim>=3,<4'
awk -F, 'NR == 1 { print "time_seconds,speed_meters_per_second"; next } { print $1 "," $2 / 3.6 }' \
  data/cycles/artemis_rural_road.csv > "$work/cycle_fastsim.csv"
"$work/venv/bin/python" - "$emsopt" "$repeats" "$work" <<'PY'
import json, subprocess, sys, time
import fastsim as fsim

emsopt, repeats, work = sys.argv[1], int(sys.argv[2]), sys.argv[3]
veh = fsim.Vehicle.from_resource("2012_Ford_Fusion.yaml")
cyc = fsim.Cycle.from_file(f"{work}/cycle_fastsim.csv")
params = fsim.SimParams.default().to_dict()
params["trace_miss_opts"] = "Allow"
sp = fsim.SimParams.from_dict(params)
best = float("inf")
for _ in range(repeats):
    sd = fsim.SimDrive(veh, cyc, sp)
    t0 = time.perf_counter()
    sd.run()
    best = min(best, time.perf_counter() - t0)
fastsim_ms = best * 1e3
print(f"FASTSim {fsim.__version__}: 2012 Ford Fusion, Artemis Rural Road ({cyc.len()} samples): "
      f"{fastsim_ms:.3f} ms per forward pass (best of {repeats})")
print(f"{subprocess.run([emsopt, '--version'], capture_output=True, text=True).stdout.strip()}, "
      "default scenario on the same cycle")
print("| strategy | emsopt ms | FASTSim passes |")
print("|---|---:|---:|")
slow = {"DP1", "DP2", "OPTI2"}
for s in ["BL1", "OPTI1", "RT1", "DP1", "BL2", "OPTI2", "RT2", "DP2"]:
    path = f"{work}/{s}.toml"
    with open(path, "w") as f:
        f.write(f'[strategies]\nrun = ["{s}"]\n')
    t = float("inf")
    for _ in range(3 if s in slow else repeats):
        p = subprocess.run([emsopt, "-q", "run", path, "--json"], capture_output=True, text=True, check=True)
        t = min(t, json.loads(p.stdout)["strategies"][0]["solve_time_ms"])
    print(f"| {s} | {t:.3f} | {t / fastsim_ms:.2f} |")
PY
