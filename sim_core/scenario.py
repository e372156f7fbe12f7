"""Scenarios: every input of a run in one frozen, validated dataclass.

A scenario is a preset (``kph``: the Kao-Ping-Hsi bridge of Yau et al.; ``yang2004``: the
simply supported beam and sprung mass of Yang, Lin & Yau 2004) or a TOML/YAML file that
starts from a preset and overrides some of its values::

    preset = "kph"          # optional, default "kph"
    name = "kph-35mps"
    seed = 7

    [wind]
    mean_speed_mps = 35.0

Tables are the :class:`Scenario` fields (``bridge``, ``wind``, ``test_car``, ``driver``,
``traffic``, ``imu``, ``anemometer``, ``sensors``, ``road``, ``solver``); keys inside them are
the fields of their config classes, in SI units. An unknown key, a wrong type or an
out-of-range value raises :class:`~sim_core.errors.ConfigError` naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim_core.bridges.config import BridgeConfig
from sim_core.bridges.config import for_preset as bridge_for_preset
from sim_core.bridges.errors import BridgeConfigError
from sim_core.config import ConfigBase, from_mapping, join_key, param, read_document, unknown_key
from sim_core.errors import ConfigError
from sim_core.road.config import RoadConfig
from sim_core.road.config import for_preset as road_for_preset
from sim_core.sensors.config import (
    AnemometerConfig,
    ImuConfig,
    SensorsConfig,
    anemometer_for_preset,
    imu_for_preset,
    sensors_for_preset,
)
from sim_core.vbi.config import SolverConfig
from sim_core.vbi.config import for_preset as solver_for_preset
from sim_core.vehicle.config import (
    TestCarConfig,
    TrafficConfig,
    test_car_for_preset,
    traffic_for_preset,
)
from sim_core.vehicle.driver import DriverConfig, driver_for_preset
from sim_core.wind.config import WindConfig
from sim_core.wind.config import for_preset as wind_for_preset

PRESET_NAMES: tuple[str, ...] = ("kph", "yang2004")
#: Largest master seed: a ROS integer parameter is an int64, so every command (offline or
#: through the node graph's ``seed`` parameter) takes the same seeds.
SEED_MAX = 2**63 - 1


@dataclass(frozen=True, kw_only=True)
class Scenario(ConfigBase):
    """All inputs of one run: the bridge, the wind, the vehicles, the road and the solver."""

    name: str = param("kph", doc="scenario name, recorded in outputs and bags")
    seed: int = param(1, doc="master seed; every random stream derives from it", ge=0, le=SEED_MAX)
    bridge: BridgeConfig
    wind: WindConfig
    test_car: TestCarConfig
    driver: DriverConfig
    traffic: TrafficConfig
    imu: ImuConfig
    anemometer: AnemometerConfig
    sensors: SensorsConfig
    road: RoadConfig
    solver: SolverConfig

    def check(self) -> None:
        """Every lane's centre lies on the deck: ``|lane_offset_m| <= bridge.deck_width_m / 2``
        (the test car's, mirrored for return passes, and the traffic's when it runs); the
        wind's deck sizes are the bridge's (the deck has one depth and one width)."""
        for key in ("depth_m", "width_m"):
            aero, deck = getattr(self.wind.deck, key), getattr(self.bridge, f"deck_{key}")
            if aero != deck:
                raise ConfigError(
                    f"wind.deck.{key} = {aero!r} m differs from bridge.deck_{key} = {deck!r} m: "
                    f"the deck has one size, set bridge.deck_{key} (the wind follows it)"
                )
        half = 0.5 * self.bridge.deck_width_m
        lanes = [("test_car", self.test_car.lane_offset_m)]
        if self.traffic.enabled:
            lanes.append(("traffic", self.traffic.lane_offset_m))
        for section, offset in lanes:
            if abs(offset) > half:
                raise ConfigError(
                    f"{section}.lane_offset_m = {offset!r} m is off the deck "
                    f"(|offset| must be <= bridge.deck_width_m / 2 = {half:g} m)"
                )

    @property
    def deck_length_m(self) -> float:
        """Length of the deck (map x from 0 to this), m, from the bridge configuration."""
        if self.bridge.kind == "simple_beam":
            return float(self.bridge.simple_beam.span_m)
        stayed = self.bridge.cable_stayed
        return float(stayed.side_span_m + stayed.main_span_m)

    @property
    def span_breaks_m(self) -> tuple[float, ...]:
        """Stations where one span of the deck ends and the next begins (map x), m: the
        cable-stayed bridge's pylon (its side span first); none for a simple beam. What a
        team reads off the drawings (the estimator's map)."""
        if self.bridge.kind == "simple_beam":
            return ()
        return (float(self.bridge.cable_stayed.side_span_m),)

    def rng(self, stream: str) -> np.random.Generator:
        """An independent, reproducible random generator for one named stream.

        The generator is seeded from ``(seed, crc32(stream))``, so adding a new stream never
        changes the draws of an existing one, and the same scenario always draws the same.
        """
        return np.random.default_rng([self.seed, zlib.crc32(stream.encode())])


_SECTIONS: dict[str, Callable[[str], Any]] = {
    "bridge": bridge_for_preset,
    "wind": wind_for_preset,
    "test_car": test_car_for_preset,
    "driver": driver_for_preset,
    "traffic": traffic_for_preset,
    "imu": imu_for_preset,
    "anemometer": anemometer_for_preset,
    "sensors": sensors_for_preset,
    "road": road_for_preset,
    "solver": solver_for_preset,
}


def preset(name: str, *, seed: int = 1) -> Scenario:
    """The built-in scenario ``name`` (one of :data:`PRESET_NAMES`)."""
    if name not in PRESET_NAMES:
        raise ConfigError(f"unknown preset '{name}' (known presets: {', '.join(PRESET_NAMES)})")
    parts = {key: build(name) for key, build in _SECTIONS.items()}
    return Scenario(name=name, seed=seed, **parts)


def from_dict(data: Mapping[str, Any], *, where: str = "scenario") -> Scenario:
    """A scenario from a nested mapping: its ``preset`` (default ``kph``) plus overrides."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a table at the top level")
    data = dict(data)
    base_name = data.pop("preset", "kph")
    if not isinstance(base_name, str):
        raise ConfigError(
            f"{join_key(where, 'preset')}: expected a preset name, got {base_name!r}"
        )
    try:
        base = preset(base_name)
    except ConfigError as exc:
        raise ConfigError(f"{join_key(where, 'preset')}: {exc}") from None
    bridge = data.get("bridge")
    variant = bridge.get("variant") if isinstance(bridge, Mapping) else None
    if isinstance(variant, str) and variant != base.bridge.variant:
        # The variant names the base values of the bridge; the file's other keys override them.
        try:
            base = base.replace(bridge=bridge_for_preset(base_name, variant))
        except BridgeConfigError as exc:
            raise ConfigError(f"{join_key(join_key(where, 'bridge'), 'variant')}: {exc}") from None
    wind = data.get("wind")
    wind_deck = wind.get("deck") if isinstance(wind, Mapping) else None
    merged = _merge(base.to_dict(), data, where)
    for key in ("depth_m", "width_m"):
        # The deck has one size, the bridge's: the wind's follows it; a file may repeat it
        # (a saved scenario does) but not contradict it.
        deck = merged["bridge"][f"deck_{key}"]
        if isinstance(wind_deck, Mapping) and key in wind_deck and wind_deck[key] != deck:
            raise ConfigError(
                f"{join_key(join_key(join_key(where, 'wind'), 'deck'), key)} = "
                f"{wind_deck[key]!r} m differs from "
                f"bridge.deck_{key} = {deck!r} m: the deck has one size, set bridge.deck_{key}"
            )
        merged["wind"]["deck"][key] = deck
    return from_mapping(Scenario, merged, where=where)


def _merge(base: dict[str, Any], override: Mapping[str, Any], where: str) -> dict[str, Any]:
    out = dict(base)
    for key, value in override.items():
        path = join_key(where, key)
        if key not in base:
            raise unknown_key(path, base)
        if isinstance(base[key], dict):
            if not isinstance(value, Mapping):
                raise ConfigError(f"{path}: expected a table, got {value!r}")
            out[key] = _merge(base[key], value, path)
        else:
            out[key] = value
    return out


def load(path: str | Path) -> Scenario:
    """Load a scenario file (``.toml``, ``.yaml`` or ``.yml``).

    Raises:
        ConfigError: the file is missing, unreadable, too large, not valid TOML/YAML (a
            YAML key twice), nested too deeply (:func:`sim_core.config.read_document`), or
            holds an unknown key or an invalid value; the message names the file and the key.
    """
    path = Path(path)
    return from_dict(read_document(path, "scenario"), where=path.name)


def to_toml(scenario: Scenario) -> str:
    """The scenario as a complete TOML document that :func:`load` reads back unchanged."""
    lines = [f"name = {_toml_value(scenario.name)}", f"seed = {scenario.seed}", ""]
    for field in dataclasses.fields(scenario):
        value = getattr(scenario, field.name)
        if isinstance(value, ConfigBase):
            lines.extend(_toml_table(field.name, value.to_dict()))
    return "\n".join(lines)


def _toml_table(prefix: str, table: dict[str, Any]) -> list[str]:
    # None (an optional value left unset) has no TOML form: omitting the key keeps the default.
    scalars = [(k, v) for k, v in table.items() if not isinstance(v, dict) and v is not None]
    tables = [(k, v) for k, v in table.items() if isinstance(v, dict)]
    lines = [f"[{prefix}]"] + [f"{k} = {_toml_value(v)}" for k, v in scalars] + [""]
    for key, sub in tables:
        lines.extend(_toml_table(f"{prefix}.{key}", sub))
    return lines


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)
