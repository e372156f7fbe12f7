"""Speed of the wind/VBI solver (``make bench``): steps per second, real-time factor of a
KPH crossing, vehicle solves per step; yang2004 on the full FE beam for comparison.

Issue #9's figure is the first line: a whole ``vbi simulate --preset kph`` crossing (wind
field, modes, tables and stepping) on one core, i.e. with one BLAS thread, as the ``vbi``
command runs it (``vbi_ros.blas``); target: real-time factor 20.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core, as `vbi simulate` runs

import time  # noqa: E402

import numpy as np  # noqa: E402

from sim_core.bridges import build_bridge  # noqa: E402
from sim_core.scenario import preset  # noqa: E402
from sim_core.vbi.simulate import CrossingResult, run_crossing  # noqa: E402


def _line(label: str, result: CrossingResult, setup_s: float) -> str:
    steps = int(result.info["n_steps"])
    simulated = float(result.t_s[-1] - result.t_s[0])
    return (
        f"vbi {label:24s}: {steps:5d} steps of {1e3 * simulated / steps:.0f} ms, "
        f"{result.info['n_unknowns']:4d} bridge unknowns, "
        f"{result.info['n_traffic_vehicles']:2d} traffic vehicles, wall {result.wall_s:5.1f} s "
        f"(model build {setup_s:.1f} s), {steps / result.wall_s:6.0f} steps/s, real-time "
        f"factor {simulated / result.wall_s:5.2f}, vehicle solves per step "
        f"{np.mean(result.iterations):.2f} (max {np.max(result.iterations)})"
    )


def main() -> None:
    """One KPH crossing in the modal basis (the default), 5 s on the full FE model, and the
    yang2004 crossing; wind generation and mode solving are inside the wall time."""
    for name, basis, duration in (
        ("kph", "modal", None),
        ("kph", "full", 5.0),
        ("yang2004", "full", None),
    ):
        scenario = preset(name)
        scenario = scenario.replace(solver=scenario.solver.replace(basis=basis))
        if duration is not None:
            # Start on the deck, so that the bridge-vehicle iteration is exercised.
            scenario = scenario.replace(test_car=scenario.test_car.replace(start_x_m=0.0))
        start = time.perf_counter()
        model = build_bridge(scenario.bridge)
        setup = time.perf_counter() - start
        result = run_crossing(scenario, model=model, duration_s=duration)
        label = f"{name} {basis}" + (f" ({duration:g} s)" if duration else " crossing")
        print(_line(label, result, setup), flush=True)


if __name__ == "__main__":
    main()
