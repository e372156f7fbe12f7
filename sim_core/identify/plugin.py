"""The estimator interface: a method of frequency identification as a plug-in.

A plug-in sees what a real team has of a drive over the bridge, block by block, and nothing
else: the car's sensor streams as stamped arrays (:class:`SensorBlock`: IMU, odometry, GNSS,
roof anemometer; stamps are int64 ns of the graph's clock), the map's pass boundaries (the
deck's start and end stations along map x) and the car's *nominal* parameters
(:class:`EstimatorContext`: the car, driver and sensor mounts the team believes in; in a
campaign scored with ``car_models = ["perturbed"]``, a car drawn around the true one,
:mod:`~sim_core.identify.nominal_car`). No deck truth (modes, deck motion) and no on-bridge
flag of the simulator reach it: it finds the crossings from the odometry and the boundaries.

Writing one (``docs/your_estimator.md``)::

    class MyEstimator:
        \"\"\"One line that ``vbi estimators`` prints.\"\"\"

        channels = ("lateral",)              # optional; default both IMU channels

        def __init__(self, context: EstimatorContext, settings: Mapping[str, Any]) -> None:
            ...                              # refuse unknown settings (raise ValueError)

        def feed(self, block: SensorBlock) -> Sequence[PluginEstimate]:
            ...                              # the estimates this block completed (often none)

        def finish(self) -> Sequence[PluginEstimate]:   # optional: the streams have ended
            ...

It is registered under the entry-point group :data:`ENTRY_POINT_GROUP` (``vbi.estimators``)
of an installed package, or named ``module:attribute``; :func:`load` finds either, and the
built-in methods (:data:`BUILTINS`) the same way. Whatever a plug-in returns is checked
(:func:`validate`): a frequency that is not a finite positive number, a confidence outside
0..1 or an object of the wrong type is a :class:`PluginError` of one line naming the
plug-in. :func:`run_estimator` feeds one record to a plug-in with a wall-time limit.
"""

from __future__ import annotations

import heapq
import importlib
import math
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from sim_core.identify.errors import IdentifyError

#: The entry-point group that installed packages register estimators under.
ENTRY_POINT_GROUP = "vbi.estimators"
#: The IMU channels an estimator can be asked for (body y, body z).
CHANNELS: tuple[str, ...] = ("lateral", "vertical")
#: Default wall-time limit of one plug-in over one run's record, s.
DEFAULT_TIMEOUT_S = 60.0


class PluginError(IdentifyError):
    """A plug-in cannot be found or loaded, raised, returned what the interface does not
    allow, or did not finish in time; the message is one line that names the plug-in."""


def _empty(width: int = 0) -> NDArray[np.float64]:
    return np.zeros((0, width) if width else 0, dtype=np.float64)


def _stamps() -> NDArray[np.int64]:
    return np.zeros(0, dtype=np.int64)


@dataclass(frozen=True)
class ImuBlock:
    """IMU samples: ``t_ns`` (N,) int64 stamps, ``specific_force_mps2`` (N, 3) body FLU
    with gravity (REP 145), ``angular_velocity_rps`` (N, 3) body FLU."""

    t_ns: NDArray[np.int64] = field(default_factory=_stamps)
    specific_force_mps2: NDArray[np.float64] = field(default_factory=lambda: _empty(3))
    angular_velocity_rps: NDArray[np.float64] = field(default_factory=lambda: _empty(3))


@dataclass(frozen=True)
class OdometryBlock:
    """Odometry samples: ``t_ns`` (N,), the car's station ``x_m`` along map x (the deck
    axis), m, and its forward speed ``speed_mps`` (N,), m/s."""

    t_ns: NDArray[np.int64] = field(default_factory=_stamps)
    x_m: NDArray[np.float64] = field(default_factory=_empty)
    speed_mps: NDArray[np.float64] = field(default_factory=_empty)


@dataclass(frozen=True)
class GnssBlock:
    """GNSS fixes: ``t_ns`` (N,), WGS84 ``latitude_deg``, ``longitude_deg`` and
    ``altitude_m`` (N,)."""

    t_ns: NDArray[np.int64] = field(default_factory=_stamps)
    latitude_deg: NDArray[np.float64] = field(default_factory=_empty)
    longitude_deg: NDArray[np.float64] = field(default_factory=_empty)
    altitude_m: NDArray[np.float64] = field(default_factory=_empty)


@dataclass(frozen=True)
class AnemometerBlock:
    """Roof-anemometer readings: ``t_ns`` (N,), the air velocity relative to the car
    ``relative_body_mps`` (N, 3), body FLU, m/s."""

    t_ns: NDArray[np.int64] = field(default_factory=_stamps)
    relative_body_mps: NDArray[np.float64] = field(default_factory=lambda: _empty(3))


@dataclass(frozen=True)
class SensorBlock:
    """What arrived of every stream since the previous block, each stream in arrival order
    (any stream may be empty). ``end_ns``: the graph's time when the block was cut."""

    end_ns: int
    imu: ImuBlock = field(default_factory=ImuBlock)
    odometry: OdometryBlock = field(default_factory=OdometryBlock)
    gnss: GnssBlock = field(default_factory=GnssBlock)
    anemometer: AnemometerBlock = field(default_factory=AnemometerBlock)


@dataclass(frozen=True)
class EstimatorContext:
    """What a team knows before the drive.

    Attributes:
        channel: the IMU channel whose frequencies are wanted ("lateral": body y, the deck's
            lateral modes; "vertical": body z).
        bridge_start_m, bridge_end_m: the map's pass boundaries, the deck's stations along
            map x, m.
        test_car: the car's nominal parameters (a
            :class:`~sim_core.vehicle.config.TestCarConfig`: masses, suspension, geometry).
        driver: the driver model the car's simulation follows (for a model of the car's
            lateral dynamics on tyres).
        imu, anemometer: the sensors' stated specifications and mounts
            (:class:`~sim_core.sensors.imu.ImuConfig`, ``AnemometerConfig``).
        finals_only: the consumer reads only each crossing's final estimate (a campaign's
            scoring): a plug-in may skip the others.
        span_breaks_m: the map's stations where one span ends and the next begins (pylons,
            piers), m, increasing; only those strictly inside the pass boundaries are kept.
    """

    channel: str
    bridge_start_m: float
    bridge_end_m: float
    test_car: Any
    driver: Any
    imu: Any
    anemometer: Any
    finals_only: bool = False
    span_breaks_m: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        inside = tuple(
            float(b) for b in self.span_breaks_m if self.bridge_start_m < b < self.bridge_end_m
        )
        object.__setattr__(self, "span_breaks_m", inside)

    @classmethod
    def from_scenario(
        cls, scenario: Any, channel: str, *, finals_only: bool = False
    ) -> EstimatorContext:
        """The context of ``scenario``'s test car (the scenario's car is taken as the
        nominal one: pass a scenario with the believed car, e.g.
        :func:`~sim_core.identify.nominal_car.estimator_scenario`); the deck from 0 to its
        length, and its span breaks."""
        if channel not in CHANNELS:
            raise PluginError(f"channel {channel!r} is not one of {list(CHANNELS)}")
        return cls(
            channel=channel,
            bridge_start_m=0.0,
            bridge_end_m=float(scenario.deck_length_m),
            test_car=scenario.test_car,
            driver=scenario.driver,
            imu=scenario.imu,
            anemometer=scenario.anemometer,
            finals_only=finals_only,
            span_breaks_m=tuple(getattr(scenario, "span_breaks_m", ())),
        )


@dataclass(frozen=True)
class PluginPeak:
    """One identified frequency.

    Attributes:
        frequency_hz: finite and positive, Hz.
        confirmed: the method stands by it (published as STATUS_CONFIRMED), else tentative.
        confidence: optional, 0..1.
        amplitude, prominence, snr_db: optional measures of the peak (published, NaN when
            None).
    """

    frequency_hz: float
    confirmed: bool = False
    confidence: float | None = None
    amplitude: float | None = None
    prominence: float | None = None
    snr_db: float | None = None


@dataclass(frozen=True)
class PluginEstimate:
    """An estimate a plug-in returns.

    Attributes:
        stamp_ns: the end of the analysed record (graph time), ns.
        peaks: the frequencies found (sorted by frequency when validated).
        final: the crossing's final estimate (made when the car left the deck).
        pass_index: 0-based crossing the estimate belongs to.
        window_start_ns: start of the analysed record (default ``stamp_ns``).
        window_length_s: length of one analysis window, s (0: not given).
        windows_combined, passes_combined: windows and crossings averaged.
        spectrum_frequency_hz, spectrum_amplitude: optional spectrum the peaks were read
            from (equal lengths, uniform frequency step).
        sample_rate_hz: the analysed record's rate (0: not given).
        wind_compensated: the car's response to its own wind load was taken out.
        method: a label for the ``method`` field of the published message.
    """

    stamp_ns: int
    peaks: tuple[PluginPeak, ...] = ()
    final: bool = False
    pass_index: int = 0
    window_start_ns: int | None = None
    window_length_s: float = 0.0
    windows_combined: int = 1
    passes_combined: int = 1
    spectrum_frequency_hz: NDArray[np.float64] | None = None
    spectrum_amplitude: NDArray[np.float64] | None = None
    sample_rate_hz: float = 0.0
    wind_compensated: bool = False
    method: str = ""

    @property
    def window_end_ns(self) -> int:
        """``stamp_ns`` (the name the engine's estimates use)."""
        return self.stamp_ns


@runtime_checkable
class Estimator(Protocol):
    """A running plug-in: fed blocks in order, returns the estimates they completed."""

    def feed(self, block: SensorBlock) -> Sequence[PluginEstimate]: ...


#: What is registered: ``factory(context, settings)`` returns an :class:`Estimator`.
EstimatorFactory = Callable[[EstimatorContext, Mapping[str, Any]], Estimator]


# ---------------------------------------------------------------------------------------
# validation


def _number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def validate(name: str, returned: Any) -> tuple[PluginEstimate, ...]:
    """What a plug-in's ``feed`` or ``finish`` returned, checked; its estimates with their
    peaks sorted by frequency.

    Raises:
        PluginError: not a sequence of :class:`PluginEstimate`; a peak not a
            :class:`PluginPeak`; a frequency not finite and positive; a confidence outside
            0..1; a stamp, pass index or flag of the wrong type. One line naming ``name``.
    """
    if returned is None:
        return ()
    if not isinstance(returned, (list, tuple)):
        raise PluginError(
            f"estimator {name!r} returned {type(returned).__name__}, not a list of PluginEstimate"
        )
    out = []
    for i, estimate in enumerate(returned):
        where = f"estimator {name!r}: estimate {i}"
        if not isinstance(estimate, PluginEstimate):
            raise PluginError(f"{where} is a {type(estimate).__name__}, not a PluginEstimate")
        if not isinstance(estimate.stamp_ns, (int, np.integer)) or isinstance(
            estimate.stamp_ns, bool
        ):
            raise PluginError(f"{where}: stamp_ns = {estimate.stamp_ns!r} is not an integer")
        if not isinstance(estimate.final, (bool, np.bool_)):
            raise PluginError(f"{where}: final = {estimate.final!r} is not a bool")
        index = estimate.pass_index
        if not isinstance(index, (int, np.integer)) or isinstance(index, bool) or index < 0:
            raise PluginError(f"{where}: pass_index = {index!r} is not an integer >= 0")
        if not isinstance(estimate.peaks, (list, tuple)):
            raise PluginError(f"{where}: peaks is a {type(estimate.peaks).__name__}, not a list")
        for peak in estimate.peaks:
            if not isinstance(peak, PluginPeak):
                raise PluginError(f"{where}: a peak is a {type(peak).__name__}, not a PluginPeak")
            f = peak.frequency_hz
            if not _number(f) or not math.isfinite(f) or f <= 0.0:
                raise PluginError(f"{where}: frequency_hz = {f!r} is not a finite positive number")
            if not isinstance(peak.confirmed, (bool, np.bool_)):
                raise PluginError(f"{where}: confirmed = {peak.confirmed!r} is not a bool")
            c = peak.confidence
            if c is not None and (not _number(c) or not 0.0 <= c <= 1.0):
                raise PluginError(f"{where}: confidence = {c!r} is not in 0..1")
            for label in ("amplitude", "prominence", "snr_db"):
                value = getattr(peak, label)
                if value is not None and (not _number(value) or not math.isfinite(value)):
                    raise PluginError(f"{where}: {label} = {value!r} is not a finite number")
        peaks = tuple(sorted(estimate.peaks, key=lambda p: float(p.frequency_hz)))
        if peaks != tuple(estimate.peaks):
            estimate = _replace_peaks(estimate, peaks)
        out.append(estimate)
    return tuple(out)


def _replace_peaks(estimate: PluginEstimate, peaks: tuple[PluginPeak, ...]) -> PluginEstimate:
    from dataclasses import replace

    return replace(estimate, peaks=peaks)


# ---------------------------------------------------------------------------------------
# discovery


@dataclass(frozen=True)
class Registered:
    """One estimator that :func:`load` can find: its name, where it comes from
    (``built-in``, the distribution that registers it, or ``module:attribute``), and the
    first line of its docstring."""

    name: str
    source: str
    summary: str


def summary_of(factory: Any) -> str:
    """A factory's one-line description: its ``summary`` attribute, else the first line of
    its docstring."""
    text = getattr(factory, "summary", None) or (getattr(factory, "__doc__", None) or "")
    lines = str(text).strip().splitlines()
    return lines[0].strip() if lines else ""


def channels_of(factory: Any) -> tuple[str, ...]:
    """The channels a factory serves (its ``channels`` attribute; default both)."""
    channels = getattr(factory, "channels", CHANNELS)
    return tuple(c for c in CHANNELS if c in tuple(channels))


def _entry_points() -> list[metadata.EntryPoint]:
    return sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name)


def available() -> list[Registered]:
    """The built-ins, then every installed entry point (by name); an entry point that
    fails to load is listed with its error as its summary."""
    out = [Registered(name, "built-in", summary_of(f)) for name, f in BUILTINS.items()]
    for entry in _entry_points():
        source = f"{entry.dist.name} {entry.dist.version}" if entry.dist else entry.value
        try:
            text = summary_of(entry.load())
        except Exception as exc:  # a broken package is reported, not fatal to the listing
            text = f"(cannot load {entry.value}: {type(exc).__name__}: {exc})".splitlines()[0]
        out.append(Registered(entry.name, source, text))
    return out


def known_names() -> list[str]:
    """Names :func:`load` accepts without a ``module:attribute``."""
    return [*BUILTINS, *(e.name for e in _entry_points() if e.name not in BUILTINS)]


def load(name: str) -> EstimatorFactory:
    """The factory registered as ``name``: a built-in, an entry point of
    :data:`ENTRY_POINT_GROUP`, or ``module:attribute``.

    Raises:
        PluginError: an unknown name (the message lists the known ones) or one whose
            module cannot be imported.
    """
    if name in BUILTINS:
        return BUILTINS[name]
    for entry in _entry_points():
        if entry.name == name:
            try:
                return _checked(name, entry.load())
            except PluginError:
                raise
            except Exception as exc:
                raise PluginError(f"estimator {name!r} ({entry.value}): {_one_line(exc)}") from exc
    module_name, sep, attribute = name.partition(":")
    if sep and module_name and attribute:
        try:
            target: Any = importlib.import_module(module_name)
            for part in attribute.split("."):
                target = getattr(target, part)
        except Exception as exc:
            raise PluginError(f"estimator {name!r}: {_one_line(exc)}") from exc
        return _checked(name, target)
    raise PluginError(
        f"unknown estimator {name!r}: known are {', '.join(known_names())} "
        "(or give module:attribute)"
    )


def _checked(name: str, target: Any) -> EstimatorFactory:
    if not callable(target):
        raise PluginError(f"estimator {name!r} is a {type(target).__name__}, not callable")
    return target  # type: ignore[no-any-return]


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


# ---------------------------------------------------------------------------------------
# running one


def start(name: str, context: EstimatorContext, settings: Mapping[str, Any]) -> Estimator:
    """``load(name)`` called with the context and settings.

    Raises:
        PluginError: the name is unknown, the estimator does not serve the context's
            channel, or its constructor raised (a bad setting): one line.
    """
    factory = load(name)
    if context.channel not in channels_of(factory):
        raise PluginError(
            f"estimator {name!r} serves the {' and '.join(channels_of(factory))} channel, "
            f"not {context.channel}"
        )
    try:
        estimator = factory(context, dict(settings))
    except PluginError:
        raise
    except Exception as exc:
        raise PluginError(f"estimator {name!r}: {_one_line(exc)}") from exc
    if not callable(getattr(estimator, "feed", None)):
        raise PluginError(f"estimator {name!r} made a {type(estimator).__name__} without feed()")
    return estimator


def feed(name: str, estimator: Estimator, block: SensorBlock) -> tuple[PluginEstimate, ...]:
    """One block through ``estimator.feed``, validated; an exception it raises becomes a
    one-line :class:`PluginError` naming it."""
    try:
        returned = estimator.feed(block)
    except Exception as exc:
        raise PluginError(f"estimator {name!r} raised {_one_line(exc)}") from exc
    return validate(name, returned)


def finish(name: str, estimator: Estimator) -> tuple[PluginEstimate, ...]:
    """``estimator.finish()`` if it has one, validated (as :func:`feed`)."""
    method = getattr(estimator, "finish", None)
    if method is None:
        return ()
    try:
        returned = method()
    except Exception as exc:
        raise PluginError(f"estimator {name!r} raised {_one_line(exc)}") from exc
    return validate(name, returned)


def run_estimator(
    name: str,
    context: EstimatorContext,
    settings: Mapping[str, Any],
    blocks: Iterable[SensorBlock],
    *,
    timeout_s: float | None = DEFAULT_TIMEOUT_S,
) -> tuple[Estimator, tuple[PluginEstimate, ...]]:
    """Start ``name``, feed it every block, finish it; the estimator and its estimates.

    The work runs in a daemon thread, given ``timeout_s`` of wall time in all (None: no
    limit): a plug-in that is still busy is abandoned (the thread cannot be killed: a call
    that never returns keeps its thread until the process ends) and the run goes on.

    Raises:
        PluginError: as :func:`start` and :func:`feed`, or the time ran out.
    """
    outcome: dict[str, Any] = {}
    cancelled = threading.Event()

    def work() -> None:
        try:
            estimator = start(name, context, settings)
            out: list[PluginEstimate] = []
            for block in blocks:
                if cancelled.is_set():
                    return
                out += feed(name, estimator, block)
            out += finish(name, estimator)
            outcome["result"] = (estimator, tuple(out))
        except BaseException as exc:  # handed to the caller's thread
            outcome["error"] = exc

    if timeout_s is None:
        work()
    else:
        thread = threading.Thread(target=work, name=f"estimator {name}", daemon=True)
        began = time.perf_counter()
        thread.start()
        thread.join(timeout_s)
        if thread.is_alive():
            cancelled.set()
            raise PluginError(
                f"estimator {name!r} did not finish within {timeout_s:g} s "
                f"(abandoned after {time.perf_counter() - began:.1f} s)"
            )
    if "error" in outcome:
        error = outcome["error"]
        if isinstance(error, PluginError):
            raise error
        raise PluginError(f"estimator {name!r} raised {_one_line(error)}") from error
    return outcome["result"]  # type: ignore[no-any-return]


# ---------------------------------------------------------------------------------------
# the built-in methods


#: Each built-in variant: the settings it fixes over ``EstimatorConfig``, its channels, and
#: its line.
_VARIANTS: dict[str, tuple[dict[str, Any], tuple[str, ...], str]] = {
    "estimator": (
        {},
        CHANNELS,
        "Welch averaging over windows and passes, the car removed through its nominal model "
        "(lateral: wind-compensated from the roof anemometer; vertical: road cancelled)",
    ),
    "no-wind": (
        {"wind_compensation": False},
        ("lateral",),
        "the estimator without the wind compensation (the car's response to its own wind "
        "load left in)",
    ),
    "no-cancel": (
        {"cancel_roughness": False},
        ("vertical",),
        "the estimator without the road cancellation by the two axles",
    ),
    "paper": (
        {"method": "window", "peak_count": 2},
        CHANNELS,
        "the paper's method: the two largest peaks of one Hann FFT of one crossing's raw channel",
    ),
}


class BuiltinEstimator:
    """A built-in method: :class:`~sim_core.identify.tracker.OnlineEstimator` fed the
    blocks sample by sample, merged by stamp (anemometer, then IMU, then odometry at equal
    stamps: the order the simulator node publishes them). The engine does not depend on
    how the streams interleave, so its estimates are those of feeding it directly.

    Settings: any field of ``EstimatorConfig`` over the channel's defaults
    (``EstimatorConfig.for_channel``, the deck from the context's boundaries); the variant's
    own fields win.
    """

    def __init__(
        self, variant: str, context: EstimatorContext, settings: Mapping[str, Any]
    ) -> None:
        from sim_core.config import from_mapping
        from sim_core.identify.tracker import EstimatorConfig, OnlineEstimator

        fixed = _VARIANTS[variant][0]
        base = EstimatorConfig.for_channel(
            context.channel,
            bridge_start_m=context.bridge_start_m,
            bridge_end_m=context.bridge_end_m,
        )
        values = {**base.to_dict(), **dict(settings), **fixed, "channel": context.channel}
        self.config: Any = from_mapping(EstimatorConfig, values, where=f"estimator {variant}")
        self.engine = OnlineEstimator.for_scenario(
            self.config, context, hop_estimates=not context.finals_only
        )
        self.method = _method_label(self.config)

    @property
    def pass_spectra(self) -> tuple[Any, ...]:
        """The engine's per-crossing averaged spectra (method welch, ``combine_passes``)."""
        return self.engine.pass_spectra

    @property
    def passes_completed(self) -> int:
        """Crossings the engine has completed since its last reset."""
        return int(self.engine.passes_completed)

    @property
    def resets(self) -> int:
        """Times the engine was reset by a jump back in time."""
        return int(self.engine.resets)

    def feed(self, block: SensorBlock) -> list[PluginEstimate]:
        """Feed the block's samples in stamp order; the engine's estimates, converted."""
        engine = self.engine
        out: list[Any] = []
        for _, kind, i in _merged(block):
            if kind == 0:
                a = block.anemometer
                out += engine.add_anemometer(int(a.t_ns[i]), a.relative_body_mps[i])
            elif kind == 1:
                m = block.imu
                out += engine.add_imu(
                    int(m.t_ns[i]), m.specific_force_mps2[i], m.angular_velocity_rps[i]
                )
            else:
                o = block.odometry
                out += engine.add_odometry(int(o.t_ns[i]), float(o.x_m[i]))
        return [from_engine(e, self.method) for e in out]


def builtin_config(variant: str, config: Any) -> Any:
    """The ``EstimatorConfig`` the built-in ``variant`` runs with given ``config`` (its own
    fields win)."""
    return config.replace(**_VARIANTS[variant][0])


def _merged(block: SensorBlock) -> Iterator[tuple[int, int, int]]:
    """(stamp, stream, index) of the block's samples, stamp order, each stream's own order
    kept (heapq.merge: anemometer 0, IMU 1, odometry 2 at equal stamps)."""
    streams = (block.anemometer.t_ns, block.imu.t_ns, block.odometry.t_ns)
    return heapq.merge(*(_tagged(stamps, kind) for kind, stamps in enumerate(streams)))


def _tagged(stamps: NDArray[np.int64], kind: int) -> Iterator[tuple[int, int, int]]:
    for i, t in enumerate(stamps.tolist()):
        yield t, kind, i


def _method_label(config: Any) -> str:
    """The published ``method`` of a built-in: window, or Welch with or without the car
    removed (the contact-point response) and the wind compensation."""
    base = "hann-fft-zeropad-logparabolic"
    if config.method == "window":
        return base
    removed = "contact-point-" if config.removes_vehicle else ""
    wind = "wind-compensated-" if config.compensates_wind else ""
    return "welch-" + removed + wind + base


def from_engine(estimate: Any, method: str = "") -> PluginEstimate:
    """A :class:`~sim_core.identify.tracker.Estimate` as a :class:`PluginEstimate` (every
    field kept)."""
    return PluginEstimate(
        stamp_ns=int(estimate.window_end_ns),
        peaks=tuple(
            PluginPeak(
                frequency_hz=p.frequency_hz,
                confirmed=bool(p.confirmed),
                confidence=p.confidence,
                amplitude=p.amplitude,
                prominence=p.prominence,
                snr_db=p.snr_db,
            )
            for p in estimate.peaks
        ),
        final=bool(estimate.final),
        pass_index=int(estimate.pass_index),
        window_start_ns=int(estimate.window_start_ns),
        window_length_s=float(estimate.window_length_s),
        windows_combined=int(estimate.windows_combined),
        passes_combined=int(estimate.passes_combined),
        spectrum_frequency_hz=estimate.spectrum.frequency_hz,
        spectrum_amplitude=estimate.spectrum.amplitude,
        sample_rate_hz=float(estimate.sample_rate_hz),
        wind_compensated=bool(estimate.wind_compensated),
        method=method,
    )


def _builtin(variant: str) -> EstimatorFactory:
    def factory(context: EstimatorContext, settings: Mapping[str, Any]) -> Estimator:
        return BuiltinEstimator(variant, context, settings)

    factory.__doc__ = _VARIANTS[variant][2]
    factory.channels = _VARIANTS[variant][1]  # type: ignore[attr-defined]
    factory.__name__ = f"builtin_{variant.replace('-', '_')}"
    return factory


#: The built-in methods, found by :func:`load` like any plug-in.
BUILTINS: dict[str, EstimatorFactory] = {name: _builtin(name) for name in _VARIANTS}


# ---------------------------------------------------------------------------------------
# feeding a simulated record


def record_blocks(
    result: Any, *, block_s: float = 1.0, odometry_every: int = 4
) -> Iterator[SensorBlock]:
    """A simulated record (:class:`~sim_core.vbi.simulate.CrossingResult`) as the blocks a
    live graph would deliver, ``block_s`` of simulation time each: the IMU samples that
    were received, with the driver's stamps; odometry every ``odometry_every``-th step (the
    simulator node's 50 Hz) with the car's speed; the anemometer's readings. The record
    holds no GNSS fixes: that stream is empty.
    """
    t_ns = np.round(result.t_s * 1e9).astype(np.int64)
    wind_ns = np.round(result.anemometer_t_s * 1e9).astype(np.int64)
    if t_ns.size == 0:
        return
    step = round(block_s * 1e9)
    edges = np.arange(int(t_ns[0]) + step, int(t_ns[-1]) + step + 1, step, dtype=np.int64)
    cuts = np.searchsorted(t_ns, edges, side="left")
    odom_steps = np.arange(0, t_ns.size, odometry_every)
    begin = 0
    wind_begin = 0
    for edge, cut in zip(edges, cuts, strict=True):
        sl = slice(begin, int(cut))
        received = np.flatnonzero(result.imu_received[sl]) + begin
        odom = odom_steps[(odom_steps >= begin) & (odom_steps < cut)]
        # a reading goes with the IMU sample of its time (the simulator publishes it first)
        last_t = int(t_ns[int(cut) - 1]) if cut > begin else int(edge)
        wind_end = int(np.searchsorted(wind_ns, last_t, side="right"))
        yield SensorBlock(
            end_ns=int(edge),
            imu=ImuBlock(
                t_ns=result.imu_stamp_ns[received].astype(np.int64),
                specific_force_mps2=result.imu_specific_force_mps2[received],
                angular_velocity_rps=result.imu_angular_velocity_rps[received],
            ),
            odometry=OdometryBlock(
                t_ns=t_ns[odom],
                x_m=result.x_m[odom].astype(np.float64),
                speed_mps=result.car_speed_mps[odom].astype(np.float64),
            ),
            anemometer=AnemometerBlock(
                t_ns=wind_ns[wind_begin:wind_end],
                relative_body_mps=result.anemometer_mps[wind_begin:wind_end],
            ),
        )
        begin = int(cut)
        wind_begin = wind_end
