"""``vbi campaign`` and :mod:`sim_core.campaign`: campaign files (validation, grid, run keys)
and a tiny campaign on a LocalCluster of 2 workers, with a failing run and ``--resume``.

The runs are the sprung mass of Yang et al. (2004) on its 25 m beam, 4 modes, 5 ms steps,
about 11 s simulated: a couple of seconds each.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path
from typing import Any

import pytest

from sim_core.campaign import CampaignError, load, scoring
from sim_core.campaign.execute import csv_columns, read_rows
from sim_core.campaign.run import VOLATILE, execute_run
from sim_core.scenario import load as load_scenario
from tests.test_cli import VBI, assert_one_line_error

TINY = """
name = "tiny"

[base]
preset = "yang2004"

[base.solver]
basis = "modal"
n_modes = 4
dt_s = 0.005
duration_s = 11.5

[grid]
seeds = {seeds}
speed_kmh = [9.0]

[grid.estimator.short]
band_low_hz = 1.0
band_high_hz = 10.0
min_window_s = 4.0
segment_s = 4.0
window_s = 8.0
{extra}
[score]
channels = ["vertical"]
methods = ["estimator", "paper"]
"""

#: An estimator case that validates but fails at run time: no pass is 20 s on the deck.
TOO_LONG = """
[grid.estimator.too_long]
min_window_s = 20.0
window_s = 30.0
"""


def write_campaign(folder: Path, *, seeds: str = "[1, 2]", extra: str = "") -> Path:
    """A tiny campaign file in ``folder``."""
    path = folder / "tiny.toml"
    path.write_text(TINY.format(seeds=seeds, extra=extra), encoding="utf-8")
    return path


def run_vbi(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess[str]:
    """``vbi ARGS`` with one BLAS thread per worker."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return subprocess.run(
        [VBI, *args], capture_output=True, text=True, timeout=timeout, env=env, check=False
    )


def campaign_scenario(path: Path, key: str) -> Any:
    """The scenario of the run ``key`` of the campaign file ``path``."""
    return next(run.scenario for run in load(path).runs if run.key == key)


def stable_rows(out: Path) -> dict[str, dict[str, Any]]:
    """Key -> the latest row of ``out/runs.jsonl`` without its wall time and worker."""
    rows = {}
    for row in read_rows(out / "runs.jsonl"):
        rows[row["key"]] = {k: v for k, v in row.items() if k not in VOLATILE}
    return rows


def test_grid_expands_into_stable_keys_and_seeded_scenarios(tmp_path: Path) -> None:
    extra = '[grid.damage.a]\n[grid.damage."b c"]\nseed_offset = 100\n'
    path = tmp_path / "g.toml"
    path.write_text(
        'name = "g"\n[base]\npreset = "kph"\n[grid]\nseeds = {first = 3, count = 2}\n'
        "speed_kmh = [36.0, 72.0]\n" + extra,
        encoding="utf-8",
    )
    campaign = load(path)
    keys = [r.key for r in campaign.runs]
    assert len(keys) == 8 and len(set(keys)) == 8
    assert keys[0] == "seed=3 speed_kmh=36 damage=a"
    assert "seed=4 speed_kmh=72 damage=b c" in keys
    by_key = {r.key: r for r in campaign.runs}
    assert by_key["seed=4 speed_kmh=72 damage=b c"].scenario.seed == 104
    assert by_key["seed=3 speed_kmh=36 damage=a"].scenario.test_car.speed_mps == 10.0
    assert load(path).digest == campaign.digest  # the same file, the same runs
    assert [r.run_id for r in load(path).runs] == [r.run_id for r in campaign.runs]
    assert "lateral.L1_hz" in csv_columns(campaign)


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("[grid]\nspeeds = [1.0]\n", ("unknown key 'grid.speeds'",)),
        ("nme = 'x'\n", ("unknown key 'nme'",)),
        ("[grid]\nspeed_kmh = [72.0, -3.0]\n", ("grid.speed_kmh[1]", "-3.0")),
        ("[grid]\nseeds = [1, 1.5]\n", ("grid.seeds[1]",)),
        ("[base.wind]\nnope = 1\n", ("base.wind.nope",)),
        ("[base]\npreset = 'kpx'\n", ("base.preset",)),
        ("[base.test_car]\nspeed_mps = -1.0\n", ("speed_mps",)),
        ("[grid.estimator.x]\nwindw_s = 3.0\n", ("grid.estimator.x.windw_s",)),
        ("[grid.estimator.x]\nsegment_s = -3.0\n", ("grid.estimator.x", "segment_s")),
        ("[score]\nmethods = ['fft']\n", ("score.methods[0]", "fft")),
        ("[grid.damage.a]\nlost = [1]\n", ("grid.damage.a.lost",)),
        ("[grid.damage.a]\n[change]\nreference = 'b'\n", ("change.reference",)),
        ("[base]\nfile = 'missing.toml'\n", ("missing.toml",)),
    ],
)
def test_a_bad_campaign_file_names_the_key(
    tmp_path: Path, text: str, fragments: tuple[str, ...]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(CampaignError) as caught:
        load(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith("bad.toml")
    for fragment in fragments:
        assert fragment in message


def test_the_command_refuses_a_bad_file_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[grid]\npasses = [0]\n", encoding="utf-8")
    assert_one_line_error(run_vbi("campaign", str(path)), "grid.passes[0]")


def test_the_shipped_campaign_files_load() -> None:
    root = Path(__file__).resolve().parent.parent / "campaigns"
    sizes = {p.stem: len(load(p).runs) for p in sorted(root.glob("*.toml"))}
    assert sizes == {
        "change_detection": 4,
        "estimator_driver": 50,
        "estimator_quiet_imu": 20,
        "estimator_quality": 10,
        "estimator_tyres": 50,
        "estimator_wind": 50,
        "quick": 4,
    }
    assert load(root / "change_detection.toml").change is not None
    wind = load(root / "estimator_wind.toml").runs[0]
    assert wind.pass_counts == (1, 2, 5, 10) and wind.car_models == ("perturbed", "exact")
    assert wind.scenario.test_car.passes == 10
    driven = load(root / "estimator_driver.toml").runs[0].scenario
    assert driven.driver.enabled and driven.driver.stop_and_go and driven.test_car.passes == 5
    tyres = load(root / "estimator_tyres.toml").runs[0].scenario
    assert tyres.test_car.lateral == "tyre" and tyres.traffic.lateral == "tyre"


def test_pass_counts_and_car_models_are_checked(tmp_path: Path) -> None:
    for extra, message in (
        ("pass_counts = [0]", "score.pass_counts[0]"),
        ('car_models = ["nominal"]', "score.car_models[0] = 'nominal' is not one of"),
    ):
        path = tmp_path / "bad.toml"
        path.write_text(f"[score]\n{extra}\n", encoding="utf-8")
        with pytest.raises(CampaignError, match=re.escape(message)):
            load(path)


def test_a_run_feeds_each_estimator_variant_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With pass_counts, the row's estimator is by_passes' exact-model one (fed once), and
    the paper's method, which has no car model, is fed once for both car models."""
    path = write_campaign(tmp_path, seeds="[1]")
    text = path.read_text(encoding="utf-8")
    text = text.replace(
        'methods = ["estimator", "paper"]', 'methods = ["estimator", "no-cancel", "paper"]'
    )
    path.write_text(
        text + 'pass_counts = [1]\ncar_models = ["perturbed", "exact"]\n', encoding="utf-8"
    )
    fed: list[str] = []
    run = scoring.run_estimator

    def counted(name: str, *args: Any, **kwargs: Any) -> Any:
        fed.append(name)
        return run(name, *args, **kwargs)

    monkeypatch.setattr(scoring, "run_estimator", counted)
    row = execute_run(load(path).runs[0]).row
    assert row["status"] == "ok", row["error"]
    # estimator and no-cancel for each car model, the paper's method once (not 1 + 3 + 3)
    assert sorted(fed) == ["estimator"] * 2 + ["no-cancel"] * 2 + ["paper"]
    exact = row["by_passes"]["vertical"]["exact"]
    after_one = exact["estimator"]["1"]
    found = sorted(after_one["confirmed_hz"] + after_one["tentative_hz"])
    assert row["estimates_hz"]["vertical"]["estimator"] == {"first": found, "last": found}
    assert row["by_passes"]["vertical"]["perturbed"]["paper"] == exact["paper"]


def test_a_local_cluster_campaign_records_a_failing_run_and_resumes(tmp_path: Path) -> None:
    path = write_campaign(tmp_path, seeds="[1]", extra=TOO_LONG)
    out = tmp_path / "out"
    done = run_vbi("campaign", str(path), "--out", str(out), "--workers", "2", "--bags", "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert (data["runs"], data["finished"], data["failed"], data["workers"]) == (2, 2, 1, 2)
    rows = stable_rows(out)
    failed = {k: r for k, r in rows.items() if r["status"] == "failed"}
    assert set(failed) == {"seed=1 speed_kmh=9 estimator=too_long"}
    for row in failed.values():
        assert row["error"] == "RunError: 0 final estimates for 1 passes"
    ok = [r for r in rows.values() if r["status"] == "ok"]
    assert len(ok) == 1
    assert (Path(ok[0]["bag"]) / "metadata.yaml").exists()  # closed properly
    # the run's scenario beside its bag, for an estimator node that replays it
    assert load_scenario(ok[0]["bag"] + ".toml") == campaign_scenario(path, ok[0]["key"])
    for row in ok:  # the sprung mass removed, the first vertical mode of the beam is found
        assert row["errors"]["vertical"]["estimator"]["first"][0] < 0.03
    lines = (out / "runs.csv").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 3 and lines[0].startswith("key,cell,run_id,status,error")
    assert (out / "errors_vertical.png").stat().st_size > 0
    report = (out / "report.html").read_text(encoding="utf-8")
    assert data["report"] == str(out / "report.html")
    assert "2 runs: 1 finished, 1 failed, 0 lost, 0 not run" in report
    assert "seed=1 speed_kmh=9 estimator=too_long" in report
    assert "RunError: 0 final estimates for 1 passes" in report
    first = data["summary"][0]
    assert (first["cell"], first["method"], first["mode"]) == (
        "speed_kmh=9 estimator=short",
        "estimator",
        "V1",
    )
    assert first["detected"] == 1.0 and first["runs"] == 1 and first["failed"] == 0

    (out / "report.html").unlink()
    again = run_vbi("campaign", str(path), "--out", str(out), "--resume", "--json")
    assert again.returncode == 0, again.stderr
    assert (out / "report.html").read_text(encoding="utf-8").count("<tr") == report.count("<tr")
    data = json.loads(again.stdout)
    assert data["skipped"] == 2 and data["finished"] == 2  # failures are deterministic too
    after = read_rows(out / "runs.jsonl")
    assert len(after) == 2 and stable_rows(out) == rows

    refused = run_vbi("campaign", str(path), "--out", str(out))
    assert_one_line_error(refused, "--resume")
