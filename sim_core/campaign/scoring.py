"""Scoring one simulated run: each method's frequencies on each IMU channel, against the
run's own model modes (what ``benchmarks/bench_estimator_channels.py`` measures).

Methods: the built-ins (:data:`METHODS`) and any installed plug-in
(:mod:`sim_core.identify.plugin`, by name), each fed the record through the plug-in
interface as the ROS graph feeds the estimator node
(:func:`~sim_core.identify.plugin.record_blocks`: IMU at every sample, odometry at 50 Hz):

* ``estimator``: :class:`~sim_core.identify.tracker.OnlineEstimator` with the run's settings
  (default: ``EstimatorConfig.for_channel``, method ``welch``, the car removed);
* ``no-cancel`` (vertical channel only): the same without the road cancellation;
* ``no-wind`` (lateral channel only): the same without the wind compensation (the car's
  response to the wind on its body left in; :mod:`sim_core.identify.wind_compensation`);
* ``paper``: the paper's method, the two largest peaks of one FFT of one crossing's raw
  channel (method ``window``, ``peak_count`` 2;
  "after N passes" is the N-th crossing alone: the method does not combine crossings);
* ``SSI-cov``: pyOMA2's covariance-driven stochastic subspace identification on the same
  car-removed on-bridge stream (single channel, decimated to 20 Hz, 80 block rows, orders
  up to 60, relaxed hard criteria); its estimates are the medians of the two most populated
  clusters of stable poles in the band, with every pass's poles pooled for N passes. It needs
  the ``pyoma-2`` package (a dev dependency). It is no plug-in: it reads the simulator's
  on-bridge flags and the car's set speed, which a plug-in is not given;
* ``deck-truth``: the ceiling, an oracle for scoring only (:mod:`sim_core.campaign.
  deck_truth`): the estimator fed the deck's own motion under the car (the simulator's
  ground truth, no sensor errors, nothing to remove) on the same crossings and settings;
* a plug-in: its final estimates, with its settings from ``score.method_settings``; its
  car is the one the built-ins believe in (the run's, or the perturbed one).

A method other than ``estimator`` that fails on a run (a plug-in raised, returned garbage
or ran out of time, :class:`~sim_core.identify.plugin.PluginError`; too few final
estimates) gives its one line in ``ChannelScore.method_errors``; the others keep theirs.

Each method gives its frequencies after the first pass and after the last. The error of a
mode is that of the nearest estimate, ``|f - f_mode| / f_mode`` (None when the method gave
nothing), with the first two modes of the channel's kind in the run's model as truth.

:func:`score_pass_counts` gives, for a list of pass counts N, each method's confirmed and
tentative peaks after N passes, with the estimator's car model exact or perturbed
(:mod:`sim_core.identify.nominal_car`); SSI-cov's two clusters count as confirmed (the
method has no tentative peaks).

Scoring reads only each crossing's final estimate, so the estimators make no other
(``EstimatorContext.finals_only``; the built-ins then run ``OnlineEstimator(hop_estimates=
False)``: the same finals). A :class:`Feeds` handed to both functions feeds each method the
record once per run: :func:`score_channel`'s
estimator is ``score_pass_counts``'s exact-model one, and the paper's method, which uses no
car model, is the same for both car models.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim_core.campaign.deck_truth import DECK_TRUTH, deck_truth_config, deck_truth_record
from sim_core.campaign.errors import RunError
from sim_core.identify.nominal_car import CarModelTolerance, estimator_scenario
from sim_core.identify.plugin import (
    BUILTINS,
    EstimatorContext,
    PluginError,
    builtin_config,
    channels_of,
    load,
    record_blocks,
    run_estimator,
)
from sim_core.identify.tracker import (
    CHANNEL_AXIS,
    CONTACT_MODEL,
    EstimatorConfig,
    contact_response,
)
from sim_core.vbi.simulate import CrossingResult

METHODS: tuple[str, ...] = (
    "estimator",
    "no-cancel",
    "no-wind",
    "paper",
    "SSI-cov",
    DECK_TRUTH,
)
#: The estimator's car model: the simulator's own, or perturbed (``CarModelTolerance()``).
CAR_MODELS: tuple[str, ...] = ("exact", "perturbed")
#: SSI-cov: the rate the stream is decimated to (Hz), block rows, highest model order.
SSI_RATE_HZ = 20.0
SSI_BLOCK_ROWS = 80
SSI_MAX_ORDER = 60
#: After the first pass, and after the last.
WHEN: tuple[str, ...] = ("first", "last")


@dataclass(frozen=True)
class ChannelSpec:
    """What is scored on one IMU channel: the modes' kind and label, the band, the methods."""

    kind: str
    label: str
    band_hz: tuple[float, float]
    methods: tuple[str, ...]


SPECS: dict[str, ChannelSpec] = {
    "lateral": ChannelSpec(
        "lateral", "L", (0.3, 2.0), ("estimator", "no-wind", "paper", "SSI-cov", DECK_TRUTH)
    ),
    "vertical": ChannelSpec(
        "vertical", "V", (0.2, 0.65), ("estimator", "no-cancel", "paper", "SSI-cov", DECK_TRUTH)
    ),
}


def finals(estimates: Sequence[Any], passes: int) -> tuple[list[float], list[float]]:
    """The peak frequencies (Hz) of the final estimates of the first and of the last pass.

    Raises:
        RunError: fewer final estimates than passes (a pass too short for an estimate).
    """
    done = [e for e in estimates if e.final]
    if len(done) < passes:
        raise RunError(f"{len(done)} final estimates for {passes} passes")
    return (
        [p.frequency_hz for p in done[0].peaks],
        [p.frequency_hz for p in done[passes - 1].peaks],
    )


@dataclass(frozen=True)
class Fed:
    """What scoring keeps of one method fed one run's record.

    Attributes:
        finals: its final estimates, in order (one per crossing that gave one;
            :class:`~sim_core.identify.plugin.PluginEstimate`).
        pass_spectra: a built-in's ``pass_spectra`` after the record (method welch with
            ``combine_passes``; empty otherwise and for other plug-ins).
    """

    finals: tuple[Any, ...]
    pass_spectra: tuple[Any, ...]


class Feeds:
    """Each method of one run fed its record once (:func:`~sim_core.identify.plugin.
    record_blocks`, through :func:`~sim_core.identify.plugin.run_estimator`), kept by method,
    settings and car model. A built-in is kept by its effective settings, and its car model
    only counts for settings that remove the car (``EstimatorConfig.removes_vehicle``), since
    only those use it: two built-ins with the same settings share one feed.

    ``timeout_s``: the wall-time limit of each plug-in that is not built in (None: none);
    the built-ins run without one, so that a row does not depend on the machine's speed.
    """

    def __init__(self, result: CrossingResult, *, timeout_s: float | None = None) -> None:
        self.result = result
        self.timeout_s = timeout_s
        self._fed: dict[tuple[Any, ...], Fed] = {}

    def get(
        self,
        method: str,
        config: EstimatorConfig,
        scenario: Any,
        car_model: str = "exact",
        settings: Mapping[str, Any] | None = None,
    ) -> Fed:
        """Method ``method`` (a built-in or a plug-in's name) on the channel and deck of
        ``config``, with the car of ``scenario`` (the ``car_model`` one the estimator
        believes in: :func:`~sim_core.identify.nominal_car.estimator_scenario`), fed the
        record on first use. A built-in's settings are ``config`` (its variant's own fields
        win); a plug-in's are ``settings``.

        Raises:
            PluginError: the plug-in failed (raised, returned garbage, ran out of time).
        """
        if method == DECK_TRUTH:  # the built-in fed the deck's motion, nothing to remove
            truth = deck_truth_config(config)
            return self._feed(
                (DECK_TRUTH, truth), "estimator", truth, scenario, truth.to_dict(), None
            )
        builtin = method in BUILTINS
        if builtin:
            effective = builtin_config(method, config)
            key: tuple[Any, ...] = (
                "built-in",
                effective,
                car_model if effective.removes_vehicle else None,
            )
            given: Mapping[str, Any] = config.to_dict()
        else:
            given = dict(settings or {})
            key = (method, json.dumps(given, sort_keys=True, default=str), car_model)
        return self._feed(
            key, method, config, scenario, given, None if builtin else self.timeout_s
        )

    def _feed(
        self,
        key: tuple[Any, ...],
        method: str,
        config: EstimatorConfig,
        scenario: Any,
        given: Mapping[str, Any],
        timeout_s: float | None,
    ) -> Fed:
        """``method`` fed the record once per ``key`` (the deck-truth record for
        :data:`DECK_TRUTH` keys, :mod:`sim_core.campaign.deck_truth`)."""
        fed = self._fed.get(key)
        if fed is None:
            context = replace(
                EstimatorContext.from_scenario(scenario, config.channel, finals_only=True),
                bridge_start_m=config.bridge_start_m,
                bridge_end_m=config.bridge_end_m,
            )
            record = deck_truth_record(self.result) if key[0] == DECK_TRUTH else self.result
            estimator, estimates = run_estimator(
                method, context, given, record_blocks(record), timeout_s=timeout_s
            )
            fed = Fed(
                tuple(e for e in estimates if e.final), getattr(estimator, "pass_spectra", ())
            )
            self._fed[key] = fed
        return fed


def ssi_available() -> bool:
    """Whether pyOMA2 can be imported (its INFO logging silenced)."""
    try:
        os.environ.setdefault("TQDM_DISABLE", "1")
        logging.getLogger("pyoma2").setLevel(logging.WARNING)
        import pyoma2  # noqa: F401
    except ImportError:
        return False
    logging.disable(logging.INFO)  # pyoma2 logs at INFO on import and on every run
    return True


def ssi_poles(
    signal: NDArray[np.float64], rate_hz: float, band_hz: tuple[float, float]
) -> NDArray[np.float64]:
    """Frequencies of the stable SSI-cov poles in the band, Hz (any order)."""
    import warnings

    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup
    from scipy.signal import decimate

    factor = round(rate_hz / SSI_RATE_HZ)
    y = signal - signal.mean()
    while factor > 1:  # decimate in steps of at most about 10 (scipy's advice)
        step = next((s for s in (10, 8, 5, 4, 3, 2) if factor % s == 0), factor)
        y = decimate(y, step, zero_phase=True)
        factor //= step
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = SingleSetup(y[:, None], SSI_RATE_HZ)
        alg = SSI(
            name="ssi",
            method="cov",
            br=SSI_BLOCK_ROWS,
            ordmax=SSI_MAX_ORDER,
            hc={"xi_max": 0.2, "mpc_lim": None, "mpd_lim": None, "CoV_max": None},
        )
        setup.add_algorithms(alg)
        setup.run_by_name("ssi")
    result = alg.result
    if result is None or result.Fn_poles is None or result.Lab is None:
        return np.zeros(0)
    fn = np.asarray(result.Fn_poles, dtype=np.float64)
    stable = np.asarray(result.Lab) == 1
    return fn[stable & np.isfinite(fn) & (fn >= band_hz[0]) & (fn <= band_hz[1])]


def ssi_estimates(poles_hz: NDArray[np.float64]) -> list[float]:
    """The medians of the two most populated clusters (relative gaps below 1 %), Hz."""
    f = np.sort(poles_hz)
    if f.size == 0:
        return []
    clusters = np.split(f, np.flatnonzero(np.diff(f) / f[:-1] > 0.01) + 1)
    clusters.sort(key=lambda c: -c.size)
    return sorted(float(np.median(c)) for c in clusters[:2])


def contact_stream(
    result: CrossingResult, scenario: Any, channel: str, pass_index: int, rate_hz: float
) -> NDArray[np.float64]:
    """One pass's on-bridge stream with the car removed, as the estimator analyses it (for
    SSI-cov): the lateral contact response, or the vertical one with the road cancelled."""
    on = result.on_bridge & (result.pass_index == pass_index)
    return contact_response(
        result.imu_specific_force_mps2[on, CHANNEL_AXIS[channel]],
        result.imu_angular_velocity_rps[on],
        rate_hz,
        CONTACT_MODEL[channel].from_scenario(scenario),
        speed_mps=scenario.test_car.speed_mps,
    )


def pass_poles(
    result: CrossingResult, scenario: Any, channel: str, passes: int
) -> list[NDArray[np.float64]]:
    """SSI-cov's stable poles in the channel's band, for each of the first ``passes`` passes.

    Raises:
        RunError: pyoma2 is not installed.
    """
    if not ssi_available():
        raise RunError("SSI-cov needs pyoma2 (pip install pyoma-2==1.4.3)")
    rate = 1.0 / float(np.median(np.diff(result.t_s)))
    band = SPECS[channel].band_hz
    return [
        ssi_poles(contact_stream(result, scenario, channel, p, rate), rate, band)
        for p in range(passes)
    ]


def channel_modes(result: CrossingResult, channel: str) -> list[float]:
    """The first two modes of the channel's kind in the run's model, Hz (fewer if the model
    has fewer)."""
    kinds = np.array(result.modal_kinds)
    of_kind = result.modal_frequencies_hz[kinds == SPECS[channel].kind]
    return [float(f) for f in of_kind[:2]]


def relative_errors(found_hz: list[float], modes_hz: list[float]) -> list[float | None]:
    """Per mode, ``|f - f_mode| / f_mode`` of the nearest estimate
    (:func:`sim_core.campaign.metrics.mode_error`); None if none."""
    from sim_core.campaign.metrics import mode_error

    if len(found_hz) == 0:
        return [None for _ in modes_hz]
    return [mode_error(found_hz, m) for m in modes_hz]


@dataclass(frozen=True)
class ChannelScore:
    """One channel of one run.

    Attributes:
        modes_hz: the two modes scored (the run's model).
        estimates_hz: method -> when ("first", "last") -> frequencies, Hz.
        errors: method -> when -> per mode relative error (None: no estimate).
        all_pass_peaks_hz: the estimator's last final estimate (every pass combined).
        pass_spectra: the estimator's per-pass averaged spectra (kept for change detection).
        method_errors: method -> the one line of a method (other than ``estimator``) that
            failed on this run; it has no estimates, the others keep theirs.
    """

    modes_hz: list[float]
    estimates_hz: dict[str, dict[str, list[float]]]
    errors: dict[str, dict[str, list[float | None]]]
    all_pass_peaks_hz: list[float]
    pass_spectra: tuple[Any, ...] = ()
    method_errors: dict[str, str] = field(default_factory=dict)


def scored_here(method: str, channel: str) -> bool:
    """Whether ``method`` is scored on ``channel``: a built-in the channel has, or a
    plug-in that serves it (one that cannot be loaded is, and fails as a method error)."""
    if method in METHODS:
        return method in SPECS[channel].methods
    try:
        return channel in channels_of(load(method))
    except PluginError:
        return True


def method_failure(exc: BaseException) -> str:
    """A failed method's one line."""
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def score_channel(
    result: CrossingResult,
    scenario: Any,
    channel: str,
    config: EstimatorConfig,
    methods: tuple[str, ...],
    *,
    keep_spectra: bool = False,
    feeds: Feeds | None = None,
    method_settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> ChannelScore:
    """Apply ``methods`` (the built-ins the channel has, and plug-ins) to one channel.

    Args:
        feeds: the run's methods already fed (shared with :func:`score_pass_counts`);
            default: fed here.
        method_settings: a plug-in's settings by its name (the built-ins take ``config``).

    A method other than ``estimator`` that fails (a plug-in's :class:`PluginError`, too
    few final estimates) gives its one line in ``method_errors`` and no estimates.

    Raises:
        RunError: the estimator gave fewer final estimates than the run has passes, or the
            model has fewer than two modes of the kind.
        PluginError: the estimator failed.
    """
    spec = SPECS[channel]
    passes = int(scenario.test_car.passes)
    modes = channel_modes(result, channel)
    if len(modes) < 2:
        raise RunError(f"the model has {len(modes)} {spec.kind} mode(s) among its modes: need 2")
    fed = Feeds(result) if feeds is None else feeds
    settings = method_settings or {}
    estimator = fed.get("estimator", config, scenario)
    first, last = finals(estimator.finals, passes)
    found: dict[str, tuple[list[float], list[float]]] = {"estimator": (first, last)}
    failures: dict[str, str] = {}
    all_pass = [p.frequency_hz for p in estimator.finals[-1].peaks]
    spectra = estimator.pass_spectra if keep_spectra else ()
    for method in (m for m in methods if scored_here(m, channel) and m != "estimator"):
        try:
            if method == "SSI-cov":
                poles = pass_poles(result, scenario, channel, passes)
                found[method] = (ssi_estimates(poles[0]), ssi_estimates(np.concatenate(poles)))
            else:
                got = fed.get(method, config, scenario, settings=settings.get(method))
                found[method] = finals(got.finals, passes)
        except (PluginError, RunError) as exc:
            failures[method] = method_failure(exc)
    kept = [m for m in methods if m in found]
    return ChannelScore(
        modes_hz=modes,
        estimates_hz={m: dict(zip(WHEN, found[m], strict=True)) for m in kept},
        errors={
            m: {w: relative_errors(f, modes) for w, f in zip(WHEN, found[m], strict=True)}
            for m in kept
        },
        all_pass_peaks_hz=all_pass,
        pass_spectra=spectra,
        method_errors=failures,
    )


def _peak_lists(estimate: Any) -> dict[str, list[float]]:
    return {
        "confirmed_hz": [p.frequency_hz for p in estimate.peaks if p.confirmed],
        "tentative_hz": [p.frequency_hz for p in estimate.peaks if not p.confirmed],
    }


def score_pass_counts(
    result: CrossingResult,
    scenario: Any,
    channel: str,
    config: EstimatorConfig,
    methods: tuple[str, ...],
    pass_counts: tuple[int, ...],
    car_model: str,
    *,
    feeds: Feeds | None = None,
    method_settings: Mapping[str, Mapping[str, Any]] | None = None,
    failures: dict[str, str] | None = None,
) -> dict[str, dict[str, dict[str, list[float]]]]:
    """method -> str(N) -> ``{"confirmed_hz": [...], "tentative_hz": [...]}`` after N passes.

    The methods see the car through ``estimator_scenario`` (``car_model`` "perturbed":
    :class:`CarModelTolerance` defaults, drawn from the run's seed; the paper's method uses
    no car model). After N passes: the N-th final estimate (the welch methods combine passes
    1..N; the paper's is the N-th crossing alone; a plug-in's N-th final, whatever it
    combines); SSI-cov pools the stable poles of passes 1..N. A method other than
    ``estimator`` that fails is left out, its line added to ``failures`` (if given).

    ``feeds``: the run's methods already fed (shared with :func:`score_channel` and between
    car models); default: fed here. ``method_settings``: as :func:`score_channel`'s.

    Raises:
        RunError: a pass count above the run's passes, or too few final estimates of the
            estimator.
    """
    passes = int(scenario.test_car.passes)
    if any(n > passes or n < 1 for n in pass_counts):
        raise RunError(f"pass counts {list(pass_counts)} outside the run's 1..{passes} passes")
    tolerance = CarModelTolerance() if car_model == "perturbed" else None
    believed = estimator_scenario(scenario, tolerance)
    fed = Feeds(result) if feeds is None else feeds
    settings = method_settings or {}
    out: dict[str, dict[str, dict[str, list[float]]]] = {}
    for method in (m for m in methods if scored_here(m, channel)):
        try:
            if method == "SSI-cov":
                poles = pass_poles(result, believed, channel, max(pass_counts))
                out[method] = {
                    str(n): {
                        "confirmed_hz": ssi_estimates(np.concatenate(poles[:n])),
                        "tentative_hz": [],
                    }
                    for n in pass_counts
                }
                continue
            got = fed.get(method, config, believed, car_model, settings.get(method))
            done = got.finals
            if len(done) < max(pass_counts):
                raise RunError(f"{method}: {len(done)} final estimates for {passes} passes")
        except (PluginError, RunError) as exc:
            if method == "estimator":
                raise
            if failures is not None:
                failures.setdefault(method, method_failure(exc))
            continue
        out[method] = {str(n): _peak_lists(done[n - 1]) for n in pass_counts}
    return out
