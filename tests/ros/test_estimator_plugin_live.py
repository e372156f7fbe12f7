"""``vbi launch --estimator example``: the estimator node hosts the installed example plug-in
(``examples/external_estimator``) live, with its settings from ``--set``, and publishes its
estimates on its topic, which the recorder records; the recorded final estimate is the
plug-in's offline one on the same streams (``vbi simulate --estimator example``), peak for
peak, though the node feeds it a block per callback burst instead of one per second."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
from vbi_ros import names
from vbi_ros.bag import BagReader

from tests.conftest import REPO
from tests.ros.conftest import Watched
from tests.test_estimator_plugins import run

pytestmark = pytest.mark.ros

#: The example on Yang's 25 m beam: the beam's band, 1 s windows for its 2.5 s crossing.
SETTINGS = {"band_low_hz": 1.0, "band_high_hz": 10.0, "segment_s": 1.0}


@pytest.mark.slow  # about 15 s: the graph's start-up, then 3 s of sim time
def test_launch_hosts_the_example_live_and_records_its_estimates(
    spawn: Callable[[list[str]], Watched], tmp_path: Path
) -> None:
    bag = tmp_path / "live"
    sets = [f"--set={k}={v}" for k, v in SETTINGS.items()]
    launch = spawn(
        [
            *("-m", "vbi_ros.cli.main", "launch", "--preset", "yang2004"),
            *("--real-time-factor", "0", "--duration", "3"),
            *("--nodes", "wind,simulator,estimator_vertical", "--record", str(bag)),
            *("--estimator", "example", *sets),
        ]
    )
    assert launch.exit_code("vbi launch") == 0, "\n".join(launch.lines[-40:])
    reader = BagReader(bag)
    decode = reader.decoder()
    messages = [decode(raw) for raw in reader.messages(topics=[names.VERTICAL_FREQUENCIES])]
    assert len(messages) == 1, [m.method for m in messages]
    (live,) = messages
    assert live.method == "example-welch-peak-picker-final" and live.channel == "vertical"
    assert live.passes_combined == 1 and live.peaks

    offline = run(
        "simulate",
        "--preset",
        "yang2004",
        "--duration",
        "3",
        "--out",
        str(tmp_path / "offline"),
        "--estimator",
        "example",
        "--set=channel=vertical",
        *sets,
        "--json",
        "--quiet",
    )
    assert offline.returncode == 0, offline.stderr
    (final,) = json.loads(offline.stdout)["estimator"]["finals"]
    assert [p.frequency_hz for p in live.peaks] == [p["frequency_hz"] for p in final["peaks"]]
    assert [p.status == p.STATUS_CONFIRMED for p in live.peaks] == [
        p["confirmed"] for p in final["peaks"]
    ]


@pytest.mark.slow  # about 15 s, as above
def test_a_plugin_that_raises_live_is_stopped_with_one_line_and_the_graph_runs_on(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    env = {**ros_env, "PYTHONPATH": str(REPO)}  # tests.plugin_cases
    launch = Watched(
        [
            *("-m", "vbi_ros.cli.main", "launch", "--preset", "yang2004"),
            *("--real-time-factor", "0", "--duration", "3", "--json"),
            *("--nodes", "wind,simulator,estimator_vertical"),
            *("--estimator", "tests.plugin_cases:Raising"),
        ],
        env,
    )
    try:
        assert launch.exit_code("vbi launch") == 0, "\n".join(launch.lines[-40:])
    finally:
        launch.stop()
    failed = [line for line in launch.lines if "raised ZeroDivisionError" in line]
    assert len(failed) == 1, "\n".join(launch.lines[-40:])
    assert "estimator 'tests.plugin_cases:Raising'" in failed[0]
    assert failed[0].endswith("division by zero; estimator stopped")
    summary = json.loads(next(line for line in launch.lines if line.startswith("{")))
    assert summary["reason"] == "simulator finished"
    assert summary["exit_codes"]["estimator_vertical"] == 0
