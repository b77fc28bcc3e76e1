"""What a researcher does first with emsopt from Python (run it as a script or paste it
into a notebook):

1. run the bundled default scenario and read its summary;
2. plot SOC and alternator torque of BL1, OPTI1 and RT1 (when matplotlib is installed);
3. sweep the battery capacity and see how much OPTI1 and RT1 save against BL1;
4. put the RT1 controller in a small closed loop of one's own.

    python3 examples/python/first_steps.py [OUT_DIR]

OUT_DIR (default: a temporary folder) receives first_steps.png.
"""

import pathlib
import sys
import tempfile

import emsopt


def main(out_dir: pathlib.Path) -> None:
    # 1. The default scenario: the paper's setting on public data (see README, "Assumptions").
    result = emsopt.run(strategies=["BL1", "OPTI1", "RT1"])
    print(f"{'strategy':<8} {'fuel_g':>9} {'fuel_corrected_g':>17}")
    for s in result.summary["strategies"]:
        print(f"{s['name']:<8} {s['fuel_g']:9.2f} {s['fuel_corrected_g']:17.2f}")

    # 2. SOC and alternator torque, one curve per strategy.
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (python3 -m pip install matplotlib)")
    else:
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        for name in result.strategies:
            ts = result.timeseries(name)
            ax1.plot(ts["time_s"], ts["soc_fraction"] * 100, label=name)
            ax2.plot(ts["time_s"], ts["alternator_torque_nm"], label=name, lw=0.8)
        ax1.set_ylabel("SOC, %")
        ax2.set_ylabel("alternator torque, N·m")
        ax2.set_xlabel("time, s")
        ax1.legend()
        path = out_dir / "first_steps.png"
        fig.savefig(path, dpi=100)
        print(f"figure: {path}")

    # 3. A sweep of the battery capacity: saving of OPTI1 and RT1 against BL1.
    rows = emsopt.sweep(axes={"battery.capacity_ah": [40, 70, 100]}, strategies=["BL1", "OPTI1", "RT1"])
    base = {r["battery.capacity_ah"]: r["fuel_corrected_g"] for r in rows if r["name"] == "BL1"}
    print(f"{'capacity_ah':>11} {'strategy':<8} {'saving_pct':>10}")
    for r in rows:
        if r["name"] != "BL1":
            saving = (1 - r["fuel_corrected_g"] / base[r["battery.capacity_ah"]]) * 100
            print(f"{r['battery.capacity_ah']:>11} {r['name']:<8} {saving:10.3f}")

    # 4. The controller in a loop of one's own: a crude plant at constant speed, where
    # the battery takes what the alternator gives beyond a 750 W load at about 13 V. RT1's
    # set point is the scenario's initial SOC (80 %), so from 75 % it charges.
    ctl = emsopt.Controller(case=1)
    soc, capacity_as = 0.75, 70.0 * 3600.0
    for k in range(120):
        u = ctl.step(dt_s=1.0, vehicle_speed_mps=15.0, gear=3, clutch="closed",
                     engine_speed_radps=230.0, primary_shaft_torque_nm=25.0,
                     aux_power_w=750.0, esc_power_w=0.0, battery_soc=soc)
        soc += (u["alternator_current_a"] - 750.0 / 13.0) / capacity_as
    print(f"own loop: after 120 s SOC {soc * 100:.3f} %, alternator {u['alternator_current_a']:.1f} A, s1 {u['s1']:.4f}")


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    main(out)
