"""Estimators as plug-ins, everywhere a method is used (``docs/your_estimator.md``): ``vbi
estimators`` lists the built-ins and the installed example (``examples/external_estimator``,
installed by ``make setup``), ``vbi simulate`` and ``vbi identify`` run it, and a 4-run
campaign scores it beside the built-in estimator, with misbehaving plug-ins
(:mod:`tests.plugin_cases`: raises, NaN, negative, wrong type, hangs) reported per run
in one line each while the campaign goes on.

The runs are the sprung mass of Yang et al. (2004) on its 25 m beam (a couple of seconds
each); the live run is in ``tests/ros/test_estimator_plugin_live.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

from sim_core.campaign.execute import read_rows
from tests.conftest import REPO
from tests.test_cli import VBI, assert_one_line_error

SAMPLE_BAG = REPO / "bags" / "kph_72kmh_crosswind"

#: The example's settings on Yang's beam: its band, and windows short enough for a 10 s pass.
EXAMPLE_ON_YANG = {"band_low_hz": 1.0, "band_high_hz": 10.0, "segment_s": 4.0}

CAMPAIGN = """
name = "plugins"

[base]
preset = "yang2004"

[base.solver]
basis = "modal"
n_modes = 4
dt_s = 0.005
duration_s = 11.5

[grid]
seeds = [1, 2]
speed_kmh = [9.0, 8.5]

[grid.estimator.short]
band_low_hz = 1.0
band_high_hz = 10.0
min_window_s = 4.0
segment_s = 4.0
window_s = 8.0

[score]
channels = ["vertical"]
methods = ["estimator", "example", {bad}]
timeout_s = {timeout}

[score.method_settings.example]
band_low_hz = 1.0
band_high_hz = 10.0
segment_s = 4.0
"""

#: The misbehaving plug-ins and the fragment of each one's line.
BAD = {
    "tests.plugin_cases:Raising": "raised ZeroDivisionError: division by zero",
    "tests.plugin_cases:NanFrequency": "frequency_hz = nan is not a finite positive number",
    "tests.plugin_cases:NegativeFrequency": "frequency_hz = -2.0 is not a finite positive",
    "tests.plugin_cases:WrongType": "returned dict, not a list of PluginEstimate",
    "tests.plugin_cases:Hanging": "did not finish within 3 s",
}


def run(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess[str]:
    """``vbi ARGS`` with the repository on the path (the ``tests.plugin_cases`` plug-ins)."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return subprocess.run(
        [VBI, *args], capture_output=True, text=True, timeout=timeout, env=env, check=False
    )


def test_vbi_estimators_lists_the_builtins_and_the_installed_example() -> None:
    done = run("estimators", "--json")
    assert done.returncode == 0, done.stderr
    listed = {e["name"]: e for e in json.loads(done.stdout)["estimators"]}
    for name in ("estimator", "no-wind", "no-cancel", "paper"):
        assert listed[name]["source"] == "built-in"
    assert listed["no-wind"]["channels"] == ["lateral"]
    example = listed["example"]
    assert example["source"].startswith("vbi-example-estimator ")
    assert "Welch" in example["summary"] and example["channels"] == ["lateral", "vertical"]
    text = run("estimators").stdout
    assert any(line.startswith("example ") for line in text.splitlines())


def test_an_unknown_estimator_is_one_line_listing_the_known_ones(tmp_path: Path) -> None:
    for command in (
        ("simulate", "--preset", "yang2004", "--out", str(tmp_path)),
        ("identify", str(SAMPLE_BAG)),
        ("launch", "--duration", "1"),
    ):
        done = run(*command, "--estimator", "nope")
        assert_one_line_error(done, "unknown estimator 'nope'", "estimator, no-wind", "example")
    assert not (tmp_path / "vehicle.npz").exists()


@pytest.mark.slow
def test_vbi_simulate_runs_the_example(tmp_path: Path) -> None:
    sets = [f"--set={k}={v}" for k, v in {**EXAMPLE_ON_YANG, "channel": "vertical"}.items()]
    done = run(
        "simulate",
        "--preset",
        "yang2004",
        "--duration",
        "3",
        "--out",
        str(tmp_path),
        "--estimator",
        "example",
        *sets,
        "--json",
        "--quiet",
    )
    assert done.returncode == 0, done.stderr
    estimator = json.loads(done.stdout)["estimator"]
    assert (estimator["name"], estimator["channel"]) == ("example", "vertical")
    (final,) = estimator["finals"]
    assert final["final"] and final["passes_combined"] == 1
    assert all(1.0 <= p["frequency_hz"] <= 10.0 for p in final["peaks"])
    assert len(final["peaks"]) >= 1


@pytest.mark.slow
def test_vbi_identify_runs_the_example_and_reports_a_bad_plugin_in_one_line() -> None:
    done = run("identify", str(SAMPLE_BAG), "--estimator", "example", "--json", "--quiet")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["estimator"] == "example" and data["crossings"] == 1
    assert data["result"]["final"] and data["result"]["peaks"]
    assert data["config"] == {}
    bad = run("identify", str(SAMPLE_BAG), "--estimator", "tests.plugin_cases:NanFrequency")
    assert_one_line_error(bad, "estimator 'tests.plugin_cases:NanFrequency'", "nan")
    refused = run("identify", str(SAMPLE_BAG), "--estimator", "example", "--set", "nope=1")
    assert_one_line_error(refused, "estimator 'example'", "unknown setting(s) ['nope']")


@pytest.mark.slow
def test_a_campaign_scores_the_example_beside_the_estimator_and_isolates_bad_plugins(
    tmp_path: Path,
) -> None:
    path = tmp_path / "plugins.toml"
    bad = ", ".join(f'"{name}"' for name in BAD)
    path.write_text(CAMPAIGN.format(bad=bad, timeout=3.0), encoding="utf-8")
    out = tmp_path / "out"
    done = run("campaign", str(path), "--out", str(out), "--workers", "2", "--json", "--quiet")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert (data["runs"], data["finished"], data["failed"]) == (4, 4, 0)
    rows: list[dict[str, Any]] = list(read_rows(out / "runs.jsonl"))
    assert len(rows) == 4
    for row in rows:
        assert row["status"] == "ok", row["error"]
        found = row["estimates_hz"]["vertical"]
        assert set(found) == {"estimator", "example"}, row["key"]
        assert found["example"]["first"], row["key"]  # the example found peaks
        errors = row["errors"]["vertical"]["example"]["first"]
        assert all(e is not None and e >= 0.0 for e in errors)
        failed = row["method_errors"]["vertical"]
        assert set(failed) == set(BAD)
        for name, fragment in BAD.items():
            assert "\n" not in failed[name] and fragment in failed[name], failed[name]
            assert f"'{name}'" in failed[name]
    listed = {(e["key"], e["method"]) for e in data["method_errors"]}
    assert len(listed) == 4 * len(BAD)
    header = (out / "runs.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert "vertical.example.first.V1_error" in header and "vertical.method_errors" in header
    summary = {(e["method"], e["when"], e["mode"]) for e in data["summary"]}
    assert ("example", "first", "V1") in summary
