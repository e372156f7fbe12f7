"""Misbehaving estimator plug-ins for the tests, named ``tests.plugin_cases:NAME``: each
behaves like an estimator until the car's first crossing ends, then fails in its own way."""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from typing import Any

from sim_core.identify.plugin import EstimatorContext, PluginEstimate, PluginPeak, SensorBlock

#: Released by a test to let the hanging plug-ins' threads end.
RELEASE = threading.Event()


class _AfterFirstCrossing:
    """Waits for the car to leave the deck (odometry past its end), then misbehaves."""

    channels = ("lateral", "vertical")

    def __init__(self, context: EstimatorContext, settings: Mapping[str, Any]) -> None:
        self.end_m = context.bridge_end_m
        self.done = False

    def feed(self, block: SensorBlock) -> Any:
        if self.done or not (block.odometry.x_m > self.end_m).any():
            return []
        self.done = True
        return self.misbehave(int(block.end_ns))

    def misbehave(self, stamp_ns: int) -> Any:
        raise NotImplementedError


class Raising(_AfterFirstCrossing):
    """Raises a ZeroDivisionError."""

    def misbehave(self, stamp_ns: int) -> Any:
        return 1 / 0


class NanFrequency(_AfterFirstCrossing):
    """Returns a NaN frequency."""

    def misbehave(self, stamp_ns: int) -> Sequence[PluginEstimate]:
        return [PluginEstimate(stamp_ns, (PluginPeak(float("nan")),), final=True)]


class NegativeFrequency(_AfterFirstCrossing):
    """Returns a negative frequency."""

    def misbehave(self, stamp_ns: int) -> Sequence[PluginEstimate]:
        return [PluginEstimate(stamp_ns, (PluginPeak(-2.0),), final=True)]


class WrongType(_AfterFirstCrossing):
    """Returns a dict instead of a list of PluginEstimate."""

    def misbehave(self, stamp_ns: int) -> Any:
        return {"frequency_hz": 2.0}


class Hanging(_AfterFirstCrossing):
    """Never returns (until :data:`RELEASE` is set)."""

    def misbehave(self, stamp_ns: int) -> Any:
        RELEASE.wait()
        return []


def not_callable() -> None:
    """A function that is no factory (it takes no context)."""
