"""What a law written in Python costs per sample (issue 36; docs/own-law.md "What it costs").

    PYTHONPATH=build/python python3 python/bench/law_overhead.py [ROUNDS]

Runs the 20 s paper-steps scenario (20 001 control samples, no Lyapunov repeat) with
  * pid          the built-in PID (C++),
  * pid-replica  the same PID in Python with numpy (tests/test_law.py: the same trajectory, bit
                 for bit),
  * pd-gravity   the example law (examples/python-law/pd_gravity.py, its gravity term off on
                 the horizontal arm): a PD in numpy, the "20 s paper-steps run with a Python PD",
  * python-zero  a Python law that returns a preallocated zero command: the boundary alone
                 (the GIL, the call, the checks), no numpy work,
alternately for ROUNDS rounds (default 5), and prints the median wall time of each run, the
per-sample difference to the built-in, and the median of the timed controller updates
(metrics controller_median_ns: every 16th update, clock to clock). Timing is load dependent:
run it on a quiet machine and read the ratios of one run, side by side.
"""

import os
import statistics
import sys

import numpy as np

import pamctl

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "python-law"))
from pd_gravity import PdGravity  # noqa: E402
from test_law import PidReplica  # noqa: E402


class PythonZero(pamctl.Law):
    """returns a preallocated zero command (the boundary's cost alone)"""

    name = "python-zero"
    u = np.zeros(2)

    def update(self, t, dt, m, r):
        return self.u


def main(rounds):
    runs = {"pid": dict(controller="pid"), "pid-replica": dict(law=PidReplica),
            "pd-gravity": dict(law=PdGravity(gravity=False)), "python-zero": dict(law=PythonZero)}
    wall = {k: [] for k in runs}
    update_ns = {k: [] for k in runs}
    samples = 0
    for _ in range(rounds):
        for name, kw in runs.items():
            r = pamctl.run("paper-steps", lyapunov=False, **kw)
            assert not r.aborted or name == "python-zero", r.abort_reason
            samples = len(r.log["t"])
            wall[name].append(r.metrics["wall_time_s"])
            update_ns[name].append(r.metrics["controller_median_ns"])
    base = statistics.median(wall["pid"])
    print(f"paper-steps, {samples} samples, {rounds} alternating rounds (load {os.getloadavg()[0]:.2f})")
    print(f"{'law':12s} {'run [s]':>8s} {'per sample [us]':>16s} {'vs pid [us]':>12s} {'update median [ns]':>19s}")
    for name in runs:
        w = statistics.median(wall[name])
        print(f"{name:12s} {w:8.3f} {w / samples * 1e6:16.2f} {(w - base) / samples * 1e6:12.2f} "
              f"{statistics.median(update_ns[name]):19.0f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
