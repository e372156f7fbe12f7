"""The example scenario files in ``scenarios/`` load, and their bridges build."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim_core import scenario
from sim_core.bridges import build_bridge
from sim_core.vehicle.passes import pass_schedule

FILES = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.toml"))


def test_there_are_example_scenarios() -> None:
    assert {f.name for f in FILES} >= {
        "kph_five_passes.toml",
        "kph_lost_stay.toml",
        "kph_ten_passes.toml",
        "kph_lost_stays.toml",
    }


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_an_example_scenario_loads_and_builds(path: Path) -> None:
    loaded = scenario.load(path)
    model = build_bridge(loaded.bridge)
    passes = pass_schedule(loaded.test_car, model.deck_length_m)
    assert len(passes) == loaded.test_car.passes
    assert model.n_cables == 28 - len(loaded.bridge.cable_stayed.lost_cables)
