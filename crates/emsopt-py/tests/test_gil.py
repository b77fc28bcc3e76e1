"""Long work releases the GIL, honours Ctrl-C and reports progress."""

import _thread
import signal
import threading
import time

import pytest

import emsopt


@pytest.fixture(autouse=True)
def python_handles_ctrl_c():
    """Python's own SIGINT handler for these tests: a process started in the background by a
    shell without job control inherits SIGINT ignored, and then `_thread.interrupt_main`
    does nothing (seen when CI was started with `(cmd &)`), which is no fault of emsopt's."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)

# DP1 and DP2 over SOC (and SOC × U_c) on the battery without polarisation: seconds each, the
# GIL, Ctrl-C and progress paths of the DPs; DP2 does not carry the polarisation.
UNPOLARISED = emsopt.Scenario.default().with_values({"battery.polarisation.enabled": False})


def test_a_thread_keeps_running_during_run():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    emsopt.run(UNPOLARISED, strategies=["DP1"])
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if t0 < x < t1]
    # With the GIL held throughout, the thread would not tick at all until the run ended.
    assert t1 - t0 > 0.2
    assert len(during) > 0.25 * (t1 - t0) / 0.002, (len(during), t1 - t0)


def test_ctrl_c_stops_a_run():
    threading.Timer(0.3, _thread.interrupt_main).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        emsopt.run(UNPOLARISED, strategies=["DP1", "DP2"])
    took = time.perf_counter() - t0
    # DP1 and DP2 take seconds; the stop comes within a step of the backward pass.
    assert took < 2.0, took


@pytest.mark.parametrize("strategy", ["OPTI1", "DP2"])
def test_ctrl_c_stops_a_sweep(strategy):
    """Between points (OPTI1's points are short) and inside one (a DP2 point takes
    seconds: the stop reaches its backward pass)."""
    threading.Timer(0.3, _thread.interrupt_main).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        emsopt.sweep(UNPOLARISED, axes={"battery.capacity_ah": list(range(30, 130))}, strategies=[strategy], threads=1)
    assert time.perf_counter() - t0 < 2.0


def test_progress_callback_and_its_errors():
    seen = []
    emsopt.run(UNPOLARISED, strategies=["OPTI1", "DP1"], progress=lambda what, done, total: seen.append((what, done, total)))
    stages = [w for w, _, _ in seen]
    assert any("DP1" in w for w in stages), stages
    dp = [(d, t) for w, d, t in seen if "DP1" in w]
    assert all(t > 0 for _, t in dp) and [d for d, _ in dp] == sorted(d for d, _ in dp)

    def bad(what, done, total):
        raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        emsopt.run(UNPOLARISED, strategies=["DP1"], progress=bad)
    emsopt.run(strategies=["BL1"], progress=True)
