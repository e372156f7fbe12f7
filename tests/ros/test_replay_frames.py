"""``vbi play`` republishes ``/tf_static`` (a latched topic), also from an offset past it."""

from __future__ import annotations

from pathlib import Path

import pytest
from vbi_ros import names

from tests.ros.test_player import drive_bag, play  # noqa: F401 (a fixture)

pytestmark = pytest.mark.ros


def test_a_replay_from_an_offset_first_publishes_the_static_frames(
    ros_env: dict[str, str],
    drive_bag: Path,  # noqa: F811 (the fixture imported above)
) -> None:
    result = play(
        ros_env,
        str(drive_bag),
        "--rate",
        "50",
        "--topics",
        names.ODOMETRY,
        names.TF_STATIC,
        "--start-offset",
        "1",
        "--duration",
        "0.5",
    )
    # /tf_static, logged at 0 s, is published before the window's 50 odometry messages.
    assert result["published"] == {names.TF_STATIC: 1, names.ODOMETRY: 50}
    assert result["skipped"] == {}
