"""The documented loop (docs/your_estimator.md): a run of ``vbi campaign FILE --bags`` (its
worker's code, in this process) -> ``vbi play`` of the run's bag to an estimator node, its
output recorded -> ``vbi score`` on the recording gives the campaign's figures of the same
run, bit for bit: the errors after the first and the last pass (the row's ``errors``) and the
confirmed and tentative peaks after each pass count (the row's ``by_passes``, car model
exact: the node's car is the scenario's).

The run is the tiny Yang et al. (2004) campaign of tests/test_campaign.py with two passes
there and back (one seed, vertical channel, 23 s simulated), so that the graph replays it in
a few seconds.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from vbi_ros import names
from vbi_ros.cli.campaign import write_run_bag

from sim_core.campaign import load
from sim_core.campaign.run import execute_run
from tests.ros.conftest import Watched
from tests.test_campaign import run_vbi, write_campaign

TWO_PASSES = """
[base.test_car]
passes = 2
return_passes = true
pass_gap_s = 2.0

[score]
channels = ["vertical"]
methods = ["estimator"]
hit_fraction = 0.03
pass_counts = [1, 2]
car_models = ["exact"]
"""


def _campaign(folder: Path) -> Path:
    path = write_campaign(folder, seeds="[1]")
    text = path.read_text(encoding="utf-8")
    body = text[: text.index("[score]")].replace("duration_s = 11.5", "duration_s = 23.0")
    path.write_text(body + TWO_PASSES, encoding="utf-8")
    return path


@pytest.mark.slow
def test_a_campaign_bag_replayed_to_the_estimator_scores_as_the_campaign(
    spawn: Callable[[list[str]], Watched], ros_env: dict[str, str], tmp_path: Path
) -> None:
    # what a worker of `vbi campaign --bags` does (tests/test_campaign.py runs the command)
    (spec,) = load(_campaign(tmp_path)).runs
    bag = tmp_path / "bags" / spec.run_id
    bag.parent.mkdir()
    row = execute_run(spec, bag_path=str(bag), bag_writer=write_run_bag).row
    assert row["status"] == "ok", row
    scenario = Path(str(bag) + ".toml")
    assert scenario.is_file()

    # the built-in estimator with the campaign's settings of the run (grid.estimator.short)
    config = {
        "channel": "vertical",
        "band_low_hz": 1.0,
        "band_high_hz": 10.0,
        "min_window_s": 4.0,
        "segment_s": 4.0,
        "window_s": 8.0,
    }
    params = tmp_path / "estimator.yaml"
    params.write_text(yaml.safe_dump({"estimator": {"ros__parameters": config}}), encoding="utf-8")
    recording = tmp_path / "rec"
    graph = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--scenario",
            str(scenario),
            "--nodes",
            "estimator,recorder",
            "--params",
            str(params),
            "--record",
            str(recording),
            "--topics",
            names.VERTICAL_FREQUENCIES,
            names.BRIDGE_MODES,
        ]
    )
    graph.wait_for(lambda line: f"recording {names.VERTICAL_FREQUENCIES}" in line, "recorder")
    play = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "play",
            str(bag),
            "--rate",
            "10",
            "--wait-for",
            names.IMU,
            names.ODOMETRY,
        ]
    )
    assert play.exit_code("vbi play") == 0, "\n".join(play.lines[-20:])
    graph.wait_for(lambda line: f"recording {names.BRIDGE_MODES}" in line, "the modes recorded")
    time.sleep(2.0)  # the last estimates reach the recorder
    # a graph without a simulator runs until Ctrl-C: 130, with the bag closed
    assert graph.stop() == 130, "\n".join(graph.lines[-20:])
    graph.wait_for(lambda line: f"closed {recording} with" in line, "the bag closed")

    scored = run_vbi(
        "score", str(recording), "--channel", "vertical", "--hit-fraction", "0.03", "--json"
    )
    assert scored.returncode == 0, scored.stderr
    (result,) = json.loads(scored.stdout)["bags"]
    assert result["modes_hz"] == row["modes_hz"]["vertical"]
    assert result["finals"] == 2
    first, last = result["by_passes"][0], result["by_passes"][-1]
    errors = row["errors"]["vertical"]["estimator"]
    assert first["errors"] == errors["first"]
    assert last["errors"] == errors["last"]
    by_passes = row["by_passes"]["vertical"]["exact"]["estimator"]
    for entry in result["by_passes"]:
        peaks = by_passes[str(entry["passes"])]
        assert entry["confirmed_hz"] == peaks["confirmed_hz"]
        assert entry["tentative_hz"] == peaks["tentative_hz"]
