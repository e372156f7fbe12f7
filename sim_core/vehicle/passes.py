"""The test car's passes over the deck: when each one drives where (issue #8).

A run holds ``TestCarConfig.passes`` crossings at the car's constant speed v. Pass 0's
mass centre enters the deck at ``-start_x_m / v``; each later pass enters ``pass_gap_s``
after the previous one's mass centre has left it. With ``return_passes`` every second pass
drives back, toward -x, in the mirrored lane (``-lane_offset_m``, the other carriageway),
else all passes drive toward +x in the car's lane.

Each pass is one straight drive at constant speed, ``x(t) = start_x_m + heading v t``; the
simulation steps all of them all the time (off the deck a car only feels the rigid road
and the wind at the abutment) and records, at each instant, the pass whose window holds
it: the windows meet half way through each gap. So the recorded car is continuous on and
near the deck; at a window boundary, off the deck, it changes lane and heading (a U-turn
off the deck, for return passes) or jumps back to the start (a loop, for passes in one
direction). What happens in the gap (turning, waiting) is not modelled.

With a driver (:mod:`sim_core.vehicle.driver`), pass p's line is ``x(t) = start_x_m +
heading s_p(t)`` with the drive's distance s_p; its start is where a constant v would put it
(``near - heading v t_plan``, with ``t_plan`` the planned entry: ``-start_x_m / v`` for the
first pass, ``pass_gap_s`` after the previous pass's actual exit for the next), and its
``enter_s``/``exit_s`` are when the drive actually reaches the deck's ends. A stop-and-go
delays the entry by the stop; the windows still meet half way between one exit and the
next entry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim_core.vehicle.config import TestCarConfig
from sim_core.vehicle.driver import DriveProfile, DriverConfig, draw_profile


@dataclass(frozen=True)
class Pass:
    """One crossing of the deck by the test car.

    Attributes:
        index: 0, 1, ... in time order.
        heading: +1 drives toward +x, -1 toward -x (then body x = map -x, body y = map -y).
        lane_offset_m: lane centre from the deck axis, m (+ left of the deck axis, map y).
        start_x_m: mass-centre station at t = 0 of this pass's straight line, m.
        enter_s, exit_s: the mass centre reaches the near and the far end of the deck, s.
        window_start_s, window_end_s: the part of the run recorded from this pass, s (the
            first starts at 0, the last ends at the end of the run).
        drive: the driver's speed over time on this pass's line (None: constant speed).
    """

    index: int
    heading: int
    lane_offset_m: float
    start_x_m: float
    enter_s: float
    exit_s: float
    window_start_s: float
    window_end_s: float
    drive: DriveProfile | None = field(default=None, compare=False, repr=False)


def rear_overhang_m(car: TestCarConfig) -> float:
    """Distance from the mass centre back to the rear axle, m (0 for a single contact)."""
    return car.front_axle_share * car.wheelbase_m if car.model == "two_axle" else 0.0


def run_end_s(
    car: TestCarConfig,
    deck_length_m: float,
    driver: DriverConfig | None = None,
    rng: np.random.Generator | None = None,
) -> float:
    """Time at which the last pass's last wheel leaves the deck, s."""
    passes = pass_schedule(car, deck_length_m, driver, rng)
    return passes_end_s(passes, car, deck_length_m)


def passes_end_s(passes: tuple[Pass, ...], car: TestCarConfig, deck_length_m: float) -> float:
    """When the last of ``passes`` has its last wheel off the deck, s."""
    last = passes[-1]
    if last.drive is None:
        return last.exit_s + rear_overhang_m(car) / car.speed_mps
    near = deck_length_m if last.heading < 0 else 0.0
    to_near = last.heading * (near - last.start_x_m)
    return last.drive.time_at(to_near + deck_length_m + rear_overhang_m(car))


def scenario_passes(scenario: Any, deck_length_m: float) -> tuple[Pass, ...]:
    """The passes of a scenario's test car, with its driver (the ``"driver"`` stream)."""
    driver = getattr(scenario, "driver", None)
    if driver is None or not driver.enabled:
        return pass_schedule(scenario.test_car, deck_length_m)
    return pass_schedule(scenario.test_car, deck_length_m, driver, scenario.rng("driver"))


def pass_schedule(
    car: TestCarConfig,
    deck_length_m: float,
    driver: DriverConfig | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[Pass, ...]:
    """The passes of ``car`` over a deck of length ``deck_length_m`` (module docstring);
    with an enabled ``driver``, drawn from ``rng``.

    Raises:
        ValueError: for a driver without a generator.
        ConfigError: if a stop-and-go has no room on the first pass's approach.
    """
    if driver is not None and driver.enabled:
        if rng is None:
            raise ValueError("a driver's passes need a random generator")
        return _driven_schedule(car, deck_length_m, driver, rng)
    speed = car.speed_mps
    on_deck_s = deck_length_m / speed
    enters = [-car.start_x_m / speed + p * (on_deck_s + car.pass_gap_s) for p in range(car.passes)]
    bounds = [0.0]
    bounds += [enter - 0.5 * car.pass_gap_s for enter in enters[1:]]
    bounds.append(float("inf"))
    passes = []
    for p, enter in enumerate(enters):
        back = car.return_passes and p % 2 == 1
        heading = -1 if back else 1
        # x(t) = start + heading v t passes the near end (0, or L driving back) at `enter`.
        near = deck_length_m if back else 0.0
        passes.append(
            Pass(
                index=p,
                heading=heading,
                lane_offset_m=-car.lane_offset_m if back else car.lane_offset_m,
                start_x_m=near - heading * speed * enter,
                enter_s=enter,
                exit_s=enter + on_deck_s,
                window_start_s=bounds[p],
                window_end_s=bounds[p + 1],
            )
        )
    return tuple(passes)


def pass_at(passes: tuple[Pass, ...], t_s: float) -> Pass:
    """The pass whose recording window holds ``t_s`` (the last one from its start on)."""
    for candidate in passes:
        if t_s < candidate.window_end_s:
            return candidate
    return passes[-1]


def _driven_schedule(
    car: TestCarConfig, deck_length_m: float, driver: DriverConfig, rng: np.random.Generator
) -> tuple[Pass, ...]:
    """:func:`pass_schedule` with a drive per pass (module docstring)."""
    speed = car.speed_mps
    slowest = speed * (1.0 - driver.variation_fraction)
    overhang = rear_overhang_m(car)
    per_pass = (deck_length_m + overhang) / slowest + car.pass_gap_s
    if driver.stop_and_go:
        per_pass += driver.stop_s * 1.5 + driver.braking_s(speed) + driver.starting_s(speed)
    # every drive is tabulated past the run's end (an upper bound of it)
    end_s = -car.start_x_m / slowest + car.passes * per_pass + 60.0
    plan = -car.start_x_m / speed
    rows = []
    for p in range(car.passes):
        back = car.return_passes and p % 2 == 1
        heading = -1 if back else 1
        near = deck_length_m if back else 0.0
        to_near = speed * plan  # from the line's t = 0 station to the near end, m
        drive = draw_profile(
            driver, speed, rng, stop_at_m=to_near - driver.stop_distance_m, end_s=end_s
        )
        enter = drive.time_at(to_near)
        leave = drive.time_at(to_near + deck_length_m)
        rows.append((p, heading, near - heading * to_near, enter, leave, drive))
        plan = leave + car.pass_gap_s
    bounds = [0.0]
    bounds += [0.5 * (rows[p - 1][4] + rows[p][3]) for p in range(1, len(rows))]
    bounds.append(math.inf)
    return tuple(
        Pass(
            index=p,
            heading=heading,
            lane_offset_m=-car.lane_offset_m if heading < 0 else car.lane_offset_m,
            start_x_m=start,
            enter_s=enter,
            exit_s=leave,
            window_start_s=bounds[p],
            window_end_s=bounds[p + 1],
            drive=drive,
        )
        for p, heading, start, enter, leave, drive in rows
    )
