"""The ``vbi`` command frame: help, and bad input as one line on stderr with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

VBI = str(Path(sys.executable).with_name("vbi"))
SUBCOMMANDS = (
    "modes",
    "wind",
    "simulate",
    "launch",
    "play",
    "identify",
    "compare",
    "info",
    "plot",
    "estimators",
)


def vbi(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [VBI, *args], capture_output=True, text=True, timeout=300, cwd=cwd, check=False
    )


def assert_one_line_error(done: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    for fragment in fragments:
        assert fragment in lines[0]


def test_help_lists_every_subcommand() -> None:
    done = vbi("--help")
    assert done.returncode == 0
    for name in SUBCOMMANDS:
        assert f"    {name} " in done.stdout or f"    {name}\n" in done.stdout, name


@pytest.mark.parametrize("name", ["modes", "wind", "simulate", "plot"])
def test_each_physics_subcommand_has_help(name: str) -> None:
    done = vbi(name, "--help")
    assert done.returncode == 0, done.stderr
    assert "usage: vbi" in done.stdout


def test_unknown_preset() -> None:
    assert_one_line_error(vbi("simulate", "--preset", "nosuch"), "nosuch", "kph", "yang2004")


def test_missing_scenario_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.toml"
    assert_one_line_error(vbi("modes", "--scenario", str(missing)), str(missing))


def test_unknown_key_is_named(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('preset = "kph"\n[wind]\nmean_speeed_mps = 30.0\n')
    assert_one_line_error(
        vbi("modes", "--scenario", str(path)), "s.toml: unknown key 'wind.mean_speeed_mps'"
    )


def test_out_of_range_value_is_named(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("preset: kph\nwind:\n  mean_speed_mps: -5\n")
    assert_one_line_error(vbi("modes", "--scenario", str(path)), "mean_speed_mps", "-5")


@pytest.mark.parametrize(
    ("name", "content", "fragment"),
    [
        ("bad.toml", "wind = [", "invalid TOML"),
        ("bad.yaml", "wind: [1, 2\n", "invalid YAML"),
        ("bad.txt", "x", "unknown scenario format"),
        ("bin.toml", b"\xff\xfe\x00\x01", "cannot read"),
    ],
)
def test_unreadable_scenario_files(tmp_path: Path, name: str, content, fragment: str) -> None:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    assert_one_line_error(vbi("modes", "--scenario", str(path)), fragment)


def test_directory_as_scenario(tmp_path: Path) -> None:
    assert_one_line_error(vbi("modes", "--scenario", str(tmp_path) + "/"), "cannot read")


def test_negative_seed_and_bad_option() -> None:
    assert_one_line_error(vbi("modes", "--seed", "-3"), "--seed")
    assert_one_line_error(vbi("modes", "--count", "many"), "--count")


def test_scenario_file_overrides_reach_the_physics(tmp_path: Path) -> None:
    """Four times E I: every bending frequency of the beam doubles (f ~ sqrt(E I / m))."""

    def first_vertical_hz(*args: str) -> float:
        done = vbi("modes", *args, "--count", "3", "--json")
        assert done.returncode == 0, done.stderr
        modes = json.loads(done.stdout)["modes"]
        return next(m["frequency_hz"] for m in modes if m["kind"] == "vertical")

    path = tmp_path / "beam.toml"
    path.write_text(
        'preset = "yang2004"\nname = "stiffer"\n[bridge.simple_beam]\nyoungs_pa = 110.0e9\n'
    )
    base = first_vertical_hz("--preset", "yang2004")
    stiffer = first_vertical_hz("--scenario", str(path))
    assert stiffer / base == pytest.approx(2.0, rel=1e-6)


def test_launch_bad_input_is_one_line(tmp_path: Path) -> None:
    assert_one_line_error(vbi("launch", "--nodes", "wind,nosuch"), "nosuch", "known")
    assert_one_line_error(vbi("launch", "--real-time-factor", "-1"), "--real-time-factor")
    assert_one_line_error(vbi("launch", "--duration", "0"), "--duration")
    assert_one_line_error(vbi("launch", "--record", str(tmp_path)), "exists already")
    assert_one_line_error(vbi("launch", "--params", str(tmp_path / "p.yaml")), "no such file")
    assert_one_line_error(vbi("launch", "--nodes", "recorder"), "--record")
