"""Cost of the online estimator per IMU sample (``make bench``): microseconds of the
``add_imu`` calls that return an estimate (a hop) and of those that only buffer a sample,
at 200 Hz and 1 kHz IMU rates, for both methods: ``welch`` (the default: the car removed
from the record so far, then every window's periodogram, their average and the
confidence) and ``window`` (one windowed spectrum and peak search), and for ``welch`` on the
vertical channel (``vertical``: ``EstimatorConfig.vertical``, the car's bounce and pitch
removed and the road cancelled by the two axles, 24 s windows).

Input: a synthetic lateral specific force (tones at 0.67 and 1.15 Hz plus noise) of a car
crossing the 510 m deck at 20 m/s, with the whole odometry (50 Hz) given first, so that
every IMU sample finds its station at once and the hops happen inside ``add_imu``.
Prints figures only (no assertions on time).
"""

from __future__ import annotations

import time

import numpy as np

from sim_core.identify.tracker import EstimatorConfig, OnlineEstimator
from sim_core.scenario import preset

SPEED_MPS = 20.0
DURATION_S = 40.0
TONES_HZ = (0.67, 1.15)
ODOMETRY_HZ = 50.0


def _crossing(rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """IMU (t_ns (K,), f (K, 3) m/s^2) and odometry (t_ns, x m) from x = -100 m."""
    rng = np.random.default_rng(3)
    t = np.arange(int(DURATION_S * rate_hz)) / rate_hz
    force = np.zeros((t.size, 3))
    force[:, 1] = (
        0.05 * np.sin(2 * np.pi * TONES_HZ[0] * t + 0.3)
        + 0.03 * np.sin(2 * np.pi * TONES_HZ[1] * t + 1.1)
        + 0.01 * rng.standard_normal(t.size)
    )
    force[:, 2] = 9.81 + 0.02 * np.sin(2 * np.pi * 0.28 * t) + 0.01 * rng.standard_normal(t.size)
    t_odom = np.arange(int(DURATION_S * ODOMETRY_HZ)) / ODOMETRY_HZ
    return (
        np.round(t * 1e9).astype(np.int64),
        force,
        np.round(t_odom * 1e9).astype(np.int64),
        -100.0 + SPEED_MPS * t_odom,
    )


def _measure(rate_hz: float, method: str) -> tuple[list[float], list[float]]:
    """Wall times (s) of the add_imu calls with and without an estimate."""
    t_ns, force, odom_t, odom_x = _crossing(rate_hz)
    gyro = np.zeros_like(force)
    config = EstimatorConfig.vertical() if method == "vertical" else EstimatorConfig(method=method)
    estimator = OnlineEstimator.for_scenario(config, preset("kph"))
    for t, x in zip(odom_t, odom_x, strict=True):
        estimator.add_odometry(int(t), float(x))
    hops: list[float] = []
    plain: list[float] = []
    clock = time.perf_counter
    for i in range(t_ns.size):
        start = clock()
        out = estimator.add_imu(int(t_ns[i]), force[i], gyro[i])
        elapsed = clock() - start
        (hops if out else plain).append(elapsed)
    return hops, plain


def main() -> None:
    """Print the per-call cost at each IMU rate."""
    for method, rate in ((m, r) for m in ("welch", "window", "vertical") for r in (200.0, 1000.0)):
        hops, plain = _measure(rate, method)
        if not hops:
            print(f"estimator at {rate:6.0f} Hz: no estimate produced (car never on the deck?)")
            continue
        budget_us = 1e6 / rate
        print(
            f"estimator ({method:8s}) at {rate:6.0f} Hz IMU: {len(hops):3d} hops, median "
            f"{1e6 * np.median(hops):8.1f} us (max {1e6 * np.max(hops):8.1f} us); other "
            f"{len(plain):5d} samples median {1e6 * np.median(plain):6.1f} us "
            f"(p99 {1e6 * np.percentile(plain, 99):6.1f} us); sample period {budget_us:.0f} us"
        )


if __name__ == "__main__":
    main()
