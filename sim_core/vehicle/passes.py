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
"""

from __future__ import annotations

from dataclasses import dataclass

from sim_core.vehicle.config import TestCarConfig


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
    """

    index: int
    heading: int
    lane_offset_m: float
    start_x_m: float
    enter_s: float
    exit_s: float
    window_start_s: float
    window_end_s: float


def rear_overhang_m(car: TestCarConfig) -> float:
    """Distance from the mass centre back to the rear axle, m (0 for a single contact)."""
    return car.front_axle_share * car.wheelbase_m if car.model == "two_axle" else 0.0


def run_end_s(car: TestCarConfig, deck_length_m: float) -> float:
    """Time at which the last pass's last wheel leaves the deck, s."""
    last = pass_schedule(car, deck_length_m)[-1]
    return last.exit_s + rear_overhang_m(car) / car.speed_mps


def pass_schedule(car: TestCarConfig, deck_length_m: float) -> tuple[Pass, ...]:
    """The passes of ``car`` over a deck of length ``deck_length_m`` (module docstring)."""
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
