"""The live graph's pace (``make bench``): does it keep up with wall time at factor 1, and
how fast does it run at factor 0 (as fast as possible) with the recorder on, losing nothing?

Each run starts ``vbi launch`` (wind, simulator, estimator, and at factor 0 the recorder, as
processes) on its own ``ROS_DOMAIN_ID`` with discovery on this host only, and reads the
simulator's closing line (``crossing done: N IMU samples, D s simulated in W s wall (xR),
waited ... s for wind, A s for acknowledgements``): R is the achieved real-time factor from
the first step to the last acknowledgement of the reliable streams (model building and
discovery excluded); D / (W - A) is that of the stepping and publishing alone.

At factor 0 the bag is checked against what the simulator published: the IMU samples (and
the ``/clock`` ticks) are those of the offline :class:`CrossingSimulation` for the duration
(its steps over the IMU decimation, plus the sample at t = 0), which must also be the N of
the closing line; odometry and GNSS are every ``odometry_every``-th and ``gnss_every``-th of
them (the simulator's defaults, which the launch does not override). The wind node's
readings (anemometer, and the cloud every ``cloud_every``-th) must reach the last tick too.
``python benchmarks/bench_graph.py --repeat 3`` reports the best of three factor-0 runs (the
machine is shared: timing is noisy), then each run's figures; it exits with status 1 if any
run lost a message.

``vbi launch`` gives the nodes its Fast DDS profile (``vbi_ros/dds/fastdds_local.xml``: a
50 ms writer heartbeat) unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` is set; to measure with
Fast DDS's defaults (3 s), point that variable at a profile file with no profile in it.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

_DONE = re.compile(
    r"crossing done: (\d+) IMU samples, ([\d.]+) s simulated in ([\d.]+) s wall "
    r"\(x([\d.]+)\)(?:, waited [\d.]+ s for wind, ([\d.]+) s for acknowledgements)?"
)
DURATION_S = 20.0


@dataclass(frozen=True)
class Run:
    """One ``vbi launch``: the simulator's closing figures and the wall time of it all."""

    imu_samples: int
    simulated_s: float
    wall_s: float
    factor: float
    acknowledgements_s: float
    total_s: float

    @property
    def stepping_factor(self) -> float:
        """Simulated seconds per wall second without the final wait for acknowledgements."""
        return self.simulated_s / max(self.wall_s - self.acknowledgements_s, 1e-9)


def launch_command(
    real_time_factor: float, duration_s: float, record: Path | None = None, *extra: str
) -> list[str]:
    """``vbi launch`` of the KPH graph for ``duration_s`` of sim time (recording to ``record``
    if given; ``extra`` options after)."""
    command = [
        sys.executable,
        "-m",
        "vbi_ros.cli.main",
        "launch",
        "--preset",
        "kph",
        "--real-time-factor",
        str(real_time_factor),
        "--duration",
        str(duration_s),
    ]
    if record is not None:
        command += ["--record", str(record)]
    return command + list(extra)


def graph_env(domain: int) -> dict[str, str]:
    """This process's environment for a graph on ``domain`` that hears only this host."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return env


def _run(real_time_factor: float, duration_s: float, record: Path | None = None) -> Run:
    from domain_coordinator import domain_id

    command = launch_command(real_time_factor, duration_s, record)
    with domain_id() as domain:
        start = time.perf_counter()
        proc = subprocess.run(
            command, env=graph_env(domain), capture_output=True, text=True, timeout=600
        )
        total = time.perf_counter() - start
    match = _DONE.search(proc.stdout)
    if proc.returncode != 0 or match is None:
        raise RuntimeError(f"vbi launch failed ({proc.returncode}): {proc.stderr[-500:]}")
    samples, simulated, wall, factor, acknowledgements = match.groups()
    return Run(
        imu_samples=int(samples),
        simulated_s=float(simulated),
        wall_s=float(wall),
        factor=float(factor),
        acknowledgements_s=float(acknowledgements or 0.0),
        total_s=total,
    )


def expected_counts(duration_s: float) -> dict[str, int]:
    """Messages per vehicle and wind-reading topic that a ``duration_s`` run of the kph preset
    publishes."""
    from vbi_ros import names
    from vbi_ros.nodes.simulator_node import GNSS_RATE_HZ, ODOMETRY_EVERY
    from vbi_ros.nodes.wind_node import CLOUD_EVERY

    from sim_core import scenario as scenario_module
    from sim_core.vbi.simulate import CrossingSimulation

    scenario = scenario_module.preset("kph")
    sim = CrossingSimulation(scenario, duration_s=duration_s)
    imu = sim.n_steps // sim.imu_every + 1  # the sample at t = 0, then one per IMU instant
    gnss_every = max(1, round(scenario.imu.rate_hz / GNSS_RATE_HZ))
    end_s = sim.n_steps * sim.dt_s
    readings = math.floor(end_s * scenario.wind.sample_rate_hz + 1e-9) + 1
    return {
        names.IMU: imu,
        names.CLOCK: imu,
        names.ODOMETRY: len(range(0, imu, ODOMETRY_EVERY)),
        names.GNSS_FIX: len(range(0, imu, gnss_every)),
        names.BRIDGE_MODES: 1,
        # The wind node's readings, published when /clock reaches their stamps: every field
        # step up to the last tick, and the cloud at every CLOUD_EVERY-th of them.
        names.WIND_ANEMOMETER: readings,
        names.WIND_FIELD_CLOUD: len(range(0, readings, CLOUD_EVERY)),
    }


def recorded_counts(bag: Path) -> tuple[dict[str, int], bool]:
    """Messages per topic in the bag, and whether the recorder closed it properly."""
    from vbi_ros.bag.reader import BagReader

    reader = BagReader(bag)
    return {name: topic.count for name, topic in reader.topics.items()}, reader.complete


def _pace_line(label: str, run: Run) -> str:
    return (
        f"graph kph ({label:>19s}): {run.simulated_s:g} s simulated in {run.wall_s:.2f} s of "
        f"stepping -> x{run.factor:.2f} (whole launch incl. start-up {run.total_s:.1f} s)"
    )


def main(repeats: int = 1, duration_s: float = DURATION_S) -> int:
    """Print the achieved real-time factor at factor 1, and at factor 0 with the recorder
    on; return 1 if a factor-0 run lost a message (0 otherwise)."""
    from vbi_ros import names

    print(_pace_line("requested x1", _run(1.0, duration_s)), flush=True)
    expected = expected_counts(duration_s)
    imu_expected = expected[names.IMU]
    runs: list[tuple[Run, int]] = []
    lost: list[str] = []
    for index in range(repeats):
        with tempfile.TemporaryDirectory(prefix="vbi-bench-graph-") as tmp:
            bag = Path(tmp) / "bag"
            run = _run(0.0, duration_s, record=bag)
            counts, complete = recorded_counts(bag)
        runs.append((run, counts.get(names.IMU, 0)))
        short = {
            topic: f"{counts.get(topic, 0)}/{count}"
            for topic, count in expected.items()
            if counts.get(topic, 0) != count
        }
        if run.imu_samples != imu_expected:
            short["simulator"] = f"published {run.imu_samples}/{imu_expected} IMU samples"
        if not complete:
            short["bag"] = "not closed properly"
        if short:
            lost.append(f"run {index + 1}: {short}")
    best, recorded = max(runs, key=lambda item: item[0].factor)
    print(
        f"graph kph (factor 0, recorder on): x{best.factor:.2f}, {recorded}/{imu_expected} IMU "
        f"messages recorded (best of {repeats}; stepping alone x{best.stepping_factor:.2f}, "
        f"then {best.acknowledgements_s:.2f} s waiting for acknowledgements; "
        f"whole launch incl. start-up {best.total_s:.1f} s)",
        flush=True,
    )
    if repeats > 1:
        for index, (run, recorded_imu) in enumerate(runs):
            print(
                f"  run {index + 1}: x{run.factor:.2f}, stepping alone "
                f"x{run.stepping_factor:.2f}, {run.acknowledgements_s:.2f} s waiting for "
                "acknowledgements, "
                f"{recorded_imu}/{imu_expected} IMU messages recorded",
                flush=True,
            )
    for line in lost:
        print(f"  MESSAGES LOST in {line}", flush=True)
    return 1 if lost else 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="factor-0 runs (best of)")
    parser.add_argument("--duration", type=float, default=DURATION_S, help="simulated s")
    options = parser.parse_args()
    sys.exit(main(options.repeat, options.duration))
