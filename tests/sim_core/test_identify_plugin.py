"""The estimator interface (:mod:`sim_core.identify.plugin`): what a plug-in may return,
how one is found, the time limit, and the built-in methods as plug-ins: their final
estimates equal the engine's fed directly, bit for bit."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np
import pytest

from sim_core import scenario as scenario_module
from sim_core.identify import plugin
from sim_core.identify.plugin import PluginError, PluginEstimate, PluginPeak
from sim_core.identify.tracker import EstimatorConfig, OnlineEstimator
from sim_core.vbi.simulate import feed_crossing, run_crossing
from tests import plugin_cases


def one_line(exc: pytest.ExceptionInfo[PluginError]) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


@pytest.mark.parametrize(
    ("returned", "fault"),
    [
        ([PluginEstimate(1, (PluginPeak(float("nan")),))], "frequency_hz = nan"),
        ([PluginEstimate(1, (PluginPeak(-1.0),))], "frequency_hz = -1.0"),
        ([PluginEstimate(1, (PluginPeak(0.0),))], "frequency_hz = 0.0"),
        ([PluginEstimate(1, (PluginPeak(float("inf")),))], "frequency_hz = inf"),
        ([PluginEstimate(1, (PluginPeak("1.0"),))], "frequency_hz = '1.0'"),  # type: ignore[arg-type]
        ([PluginEstimate(1, (PluginPeak(1.0, confidence=1.5),))], "confidence = 1.5"),
        ([PluginEstimate(1, (PluginPeak(1.0, snr_db=float("nan")),))], "snr_db = nan"),
        ([PluginEstimate(1.5, ())], "stamp_ns = 1.5"),  # type: ignore[arg-type]
        ([PluginEstimate(1, (), pass_index=-1)], "pass_index = -1"),
        ([PluginEstimate(1, (), final=1)], "final = 1"),  # type: ignore[arg-type]
        ([PluginEstimate(1, ((1.0,),))], "a peak is a tuple"),  # type: ignore[arg-type]
        ([{"frequency_hz": 1.0}], "estimate 0 is a dict"),
        ({"frequency_hz": 1.0}, "returned dict"),
    ],
)
def test_what_a_plugin_returns_is_checked_and_named(returned: Any, fault: str) -> None:
    with pytest.raises(PluginError) as exc:
        plugin.validate("mine", returned)
    assert "'mine'" in one_line(exc) and fault in str(exc.value)


def test_a_valid_return_passes_with_its_peaks_sorted() -> None:
    estimate = PluginEstimate(5, (PluginPeak(2.0, True, 0.5), PluginPeak(1.0)), final=True)
    (checked,) = plugin.validate("mine", [estimate])
    assert [p.frequency_hz for p in checked.peaks] == [1.0, 2.0]
    assert plugin.validate("mine", None) == () and plugin.validate("mine", ()) == ()


def test_discovery_finds_builtins_module_attributes_and_names_the_known_ones() -> None:
    for name in ("estimator", "no-wind", "no-cancel", "paper"):
        assert plugin.load(name) is plugin.BUILTINS[name]
    assert plugin.load("tests.plugin_cases:Raising") is plugin_cases.Raising
    with pytest.raises(PluginError) as exc:
        plugin.load("no-such-method")
    assert "unknown estimator 'no-such-method': known are estimator, no-wind" in one_line(exc)
    with pytest.raises(PluginError) as exc:
        plugin.load("tests.plugin_cases:Missing")
    assert "AttributeError" in one_line(exc)
    with pytest.raises(PluginError) as exc:
        plugin.load("no_such_module_here:X")
    assert "ModuleNotFoundError" in one_line(exc)
    listed = {r.name: r for r in plugin.available()}
    assert listed["paper"].source == "built-in" and listed["paper"].summary
    assert plugin.channels_of(plugin.BUILTINS["no-wind"]) == ("lateral",)


def test_start_refuses_a_channel_and_a_constructor_that_raises() -> None:
    context = plugin.EstimatorContext.from_scenario(scenario_module.preset("yang2004"), "vertical")
    with pytest.raises(PluginError) as exc:
        plugin.start("no-wind", context, {})
    assert "serves the lateral channel, not vertical" in one_line(exc)
    with pytest.raises(PluginError) as exc:
        plugin.start("estimator", context, {"window_s": -1.0})
    assert "'estimator'" in one_line(exc) and "window_s" in str(exc.value)
    with pytest.raises(PluginError) as exc:
        plugin.start("tests.plugin_cases:not_callable", context, {})
    assert "TypeError" in one_line(exc)


def test_a_hanging_plugin_is_abandoned_after_its_timeout() -> None:
    context = plugin.EstimatorContext.from_scenario(scenario_module.preset("yang2004"), "vertical")
    block = plugin.SensorBlock(
        end_ns=1,
        odometry=plugin.OdometryBlock(
            t_ns=np.array([1], np.int64), x_m=np.array([100.0]), speed_mps=np.array([1.0])
        ),
    )
    began = time.perf_counter()
    try:
        with pytest.raises(PluginError) as exc:
            plugin.run_estimator("tests.plugin_cases:Hanging", context, {}, [block], timeout_s=0.3)
    finally:
        plugin_cases.RELEASE.set()
    assert time.perf_counter() - began < 5.0
    assert "did not finish within 0.3 s" in one_line(exc)
    with pytest.raises(PluginError) as exc:
        plugin.run_estimator("tests.plugin_cases:Raising", context, {}, [block], timeout_s=5)
    assert "raised ZeroDivisionError" in one_line(exc)


@pytest.fixture(scope="module")
def yang_record() -> tuple[Any, Any]:
    """Two passes of the sprung mass over Yang's beam (about 2 s)."""
    scenario = scenario_module.from_dict(
        {
            "preset": "yang2004",
            "solver": {"basis": "modal", "n_modes": 4, "dt_s": 0.005, "duration_s": 11.5},
        }
    )
    scenario = scenario.replace(test_car=scenario.test_car.replace(speed_mps=2.5))
    return scenario, run_crossing(scenario)


def direct_finals(config: EstimatorConfig, scenario: Any, result: Any) -> list[Any]:
    estimator = OnlineEstimator.for_scenario(config, scenario, hop_estimates=False)
    return [e for e in feed_crossing(estimator, result) if e.final]


@pytest.mark.parametrize("method", ["estimator", "paper", "no-cancel"])
def test_a_builtin_plugin_gives_the_engines_finals_bit_for_bit(
    yang_record: tuple[Any, Any], method: str
) -> None:
    scenario, result = yang_record
    config = EstimatorConfig.for_channel(
        "vertical",
        bridge_end_m=scenario.deck_length_m,
        band_low_hz=1.0,
        band_high_hz=10.0,
        min_window_s=4.0,
        segment_s=4.0,
        window_s=8.0,
    )
    context = dataclasses.replace(
        plugin.EstimatorContext.from_scenario(scenario, "vertical", finals_only=True),
        bridge_end_m=config.bridge_end_m,
    )
    _, estimates = plugin.run_estimator(
        method, context, config.to_dict(), plugin.record_blocks(result), timeout_s=None
    )
    expected = direct_finals(plugin.builtin_config(method, config), scenario, result)
    got = [e for e in estimates if e.final]
    assert len(expected) >= 1 and len(got) == len(expected)
    for mine, theirs in zip(got, expected, strict=True):
        assert mine.stamp_ns == theirs.window_end_ns
        assert mine.window_start_ns == theirs.window_start_ns
        assert [(p.frequency_hz, p.confirmed, p.snr_db) for p in mine.peaks] == [
            (p.frequency_hz, p.confirmed, p.snr_db) for p in theirs.peaks
        ]
        assert np.array_equal(mine.spectrum_amplitude, theirs.spectrum.amplitude)
