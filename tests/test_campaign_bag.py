"""A campaign run's bag (``vbi campaign --bags``, :func:`vbi_ros.cli.campaign.write_run_bag`)
holds what the estimator node needs, as the simulator node publishes it: a KPH crossing in
the preset's cross wind, ``vbi identify`` on the bag (the node's code, with the run's scenario
written beside it) gives the campaign's scoring of the run bit for bit, the wind
compensation fed from the bag's ``/vehicle/anemometer``; the GNSS is the field receiver's;
the same run written twice gives the same bytes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from vbi_ros import names
from vbi_ros.cli.campaign import write_run_bag
from vbi_ros.cli.main import main
from vbi_ros.report import kind_modes

from sim_core.campaign.run import execute_run
from sim_core.campaign.spec import from_dict
from sim_core.sensors.gnss import GnssModel

KPH_ONE_PASS = {
    "name": "kph_bag",
    "base": {"preset": "kph"},
    "grid": {"seeds": [1]},
    "score": {
        "channels": ["lateral"],
        "methods": ["estimator"],
        "pass_counts": [1],
        "car_models": ["exact"],
    },
}


@pytest.mark.slow
def test_a_kph_run_bag_identifies_as_the_campaign_scored_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    campaign = from_dict(KPH_ONE_PASS)
    (spec,) = campaign.runs
    bag = tmp_path / "bags" / spec.run_id
    bag.parent.mkdir()
    outcome = execute_run(spec, bag_path=str(bag), bag_writer=write_run_bag)
    row = outcome.row
    assert row["status"] == "ok", row["error"]
    assert spec.scenario.sensors.field and spec.scenario.anemometer.enabled
    # report.html's truth of a false confirmation: the run's model, its scored modes first
    assert kind_modes(campaign)(row, "lateral")[:2] == row["modes_hz"]["lateral"]

    capsys.readouterr()
    code = main(["identify", str(bag), "--scenario", str(bag) + ".toml", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    found = json.loads(out)
    assert found["anemometer_samples"] > 0 and found["wind_compensated"]
    (final,) = found["finals"]
    peaks = row["by_passes"]["lateral"]["exact"]["estimator"]["1"]
    assert [p["frequency_hz"] for p in final["peaks"] if p["confirmed"]] == peaks["confirmed_hz"]
    assert [p["frequency_hz"] for p in final["peaks"] if not p["confirmed"]] == peaks[
        "tentative_hz"
    ]

    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        fixes = [c for c in reader.connections if c.topic == names.GNSS_FIX]
        covariance = next(
            reader.deserialize(raw, c.msgtype).position_covariance
            for c, _, raw in reader.messages(connections=fixes)
        )
        static = [c for c in reader.connections if c.topic == names.TF_STATIC]
        frames = {
            t.child_frame_id
            for c, _, raw in reader.messages(connections=static)
            for t in reader.deserialize(raw, c.msgtype).transforms
        }
    assert counts[names.VEHICLE_ANEMOMETER] == found["anemometer_samples"]
    assert frames == {names.IMU_FRAME, names.GNSS_FRAME, names.ANEMOMETER_FRAME}
    # the field receiver's error model, not the ideal white noise of 2 cm
    sigma = GnssModel(spec.scenario.sensors, np.random.default_rng(0), 10.0).sigma_m
    assert covariance[0] == pytest.approx(sigma[0] ** 2)
    assert covariance[0] != pytest.approx(0.02**2)


def test_the_same_run_gives_the_same_bag(tmp_path: Path) -> None:
    from sim_core.scenario import from_dict as scenario_from_dict
    from sim_core.vbi.simulate import run_crossing

    scenario = scenario_from_dict({"preset": "yang2004"})
    result = run_crossing(scenario, duration_s=2.0)
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        write_run_bag(result, scenario, str(tmp_path / folder / "bag"))
    for part in ("bag/bag_0.mcap", "bag/metadata.yaml", "bag.toml"):
        assert (tmp_path / "a" / part).read_bytes() == (tmp_path / "b" / part).read_bytes(), part
