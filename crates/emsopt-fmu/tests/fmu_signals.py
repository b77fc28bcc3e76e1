"""The inputs of an emsopt FMU from an `emsopt run` time series: the measured signals the run
stepped on, as FMPy's structured input array (shared by fmpy_check.py and wine_check.py)."""
import csv

import numpy as np

CLUTCH = {"closed": 0, "slipping": 1, "open": 2}


def read_rows(series):
    with open(series, newline="") as f:
        return list(csv.DictReader(f))


def real_inputs(case):
    """The FMU's Real inputs, each from a time-series row."""
    real = {
        "vehicle_speed": lambda r: float(r["speed_kmh"]) / 3.6,
        "engine_speed": lambda r: float(r["engine_speed_radps"]),
        "primary_shaft_torque": lambda r: float(r["primary_shaft_torque_nm"]),
        # The default scenario's loads are powers drawn at the bus voltage, written exactly
        # as given: power parts from the file, no current part.
        "aux_current": lambda r: 0.0,
        "esc_current": lambda r: 0.0,
        "aux_power": lambda r: float(r["aux_power_w"]),
        "esc_power": lambda r: float(r["esc_power_w"]),
        "battery_soc": lambda r: float(r["soc_fraction"]),
    }
    if case == 2:
        real["supercap_voltage"] = lambda r: float(r["supercap_voltage_v"])
    return real


INTEGER_INPUTS = {"gear": lambda r: int(r["gear"]), "clutch": lambda r: CLUTCH[r["clutch"]]}


def signals(rows, case):
    """`time`, the Real inputs, then `gear` and `clutch`, one record per row."""
    real = real_inputs(case)
    dtype = ([("time", np.float64)] + [(n, np.float64) for n in real]
             + [(n, np.int32) for n in INTEGER_INPUTS])
    return np.array(
        [tuple([float(r["time_s"])] + [g(r) for g in real.values()]
               + [g(r) for g in INTEGER_INPUTS.values()]) for r in rows],
        dtype=dtype,
    )
