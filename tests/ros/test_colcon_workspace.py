"""ros2_pkgs builds in a colcon workspace and runs from its install space.

The venv stands in for the Jazzy underlay: its ROS wheels, and ``AMENT_PREFIX_PATH`` and
``CMAKE_PREFIX_PATH`` set to its prefix, as sourcing ``/opt/ros/jazzy/setup.bash`` would set
them. colcon builds the packages of ``ros2_pkgs/`` with ``--symlink-install`` into a
temporary workspace: ``vbi_interfaces`` (ament_cmake and rosidl, about a minute) and
``vbi_ros`` (ament_python, with ``sim_core``); ``tf2_msgs`` holds a ``COLCON_IGNORE``. A
bash that sources the generated ``install/setup.sh`` (and nothing of the repository) then
runs the installed ``vbi`` on the installed launch file, ``vbi launch vbi_ros
kph_graph.launch.yaml``, for a quarter of a second of sim time. The kernels run as plain
Python (``NUMBA_DISABLE_JIT=1``): numba keys its cache by the source folder, so a new
install path would compile them all again (about 45 s).
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from xml.etree import ElementTree

import pytest
from packaging.specifiers import SpecifierSet

from tests.conftest import REPO

VENV_BIN = Path(sys.executable).parent


def _setup_py_python_requires(package: Path) -> str:
    """``python_requires`` of ``package``'s setup.py, as setuptools reads it."""
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            "from setuptools._distutils.core import run_setup; "
            "print(run_setup('setup.py', stop_after='init').python_requires)",
        ],
        cwd=package,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return done.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize(
    "package", ["pyproject.toml", "vbi_interfaces", "tf2_msgs", "vbi_ros"], ids=str
)
def test_the_python_packages_accept_python_3_11_and_3_12(package: str) -> None:
    """Jazzy's Ubuntu 24.04 has Python 3.12; the pip install here runs on 3.11."""
    if package == "vbi_ros":
        required = _setup_py_python_requires(REPO / "ros2_pkgs" / "vbi_ros")
    else:
        path = REPO / package if package.endswith(".toml") else REPO / "ros2_pkgs" / package
        pyproject = path if path.is_file() else path / "pyproject.toml"
        required = tomllib.loads(pyproject.read_text())["project"]["requires-python"]
    accepted = SpecifierSet(required)
    assert {"3.11", "3.12"} <= set(accepted.filter(["3.10", "3.11", "3.12"])), required


#: The rosdep key that provides each third-party module imported by vbi_ros and sim_core
#: (a ROS package's key is its name); None: no rosdep key (pip, docs/ros.md) or optional.
ROSDEP_KEYS: dict[str, str | None] = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "numba": "python3-numba",
    "mcap": "mcap-ros2-support",  # brings mcap, which brings lz4 and zstandard
    "zstandard": "mcap-ros2-support",
    "rosbags": "python3-rosbags-pip",
    "apsw": "python3-rosbags-pip",  # a dependency of rosbags
    "distributed": None,  # vbi campaign
    "foxglove": None,  # foxglove-sdk, --foxglove
    "pyoma2": None,  # optional, the benchmarks' peer
}
OWN = {"sim_core", "vbi_ros"}


def _third_party_imports() -> set[str]:
    found: set[str] = set()
    for root in (REPO / "sim_core", REPO / "ros2_pkgs" / "vbi_ros" / "vbi_ros"):
        for path in root.rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    found |= {alias.name.split(".")[0] for alias in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - OWN


def test_package_xml_declares_every_runtime_dependency_by_its_rosdep_key() -> None:
    """Each module that the code imports is an exec_depend of vbi_ros (by its rosdep key, a
    ROS package by its name), and each exec_depend is imported."""
    root = ElementTree.parse(REPO / "ros2_pkgs" / "vbi_ros" / "package.xml").getroot()
    declared = {e.text.strip() for e in root.iter("exec_depend") if e.text}
    # Any other module is a ROS package, whose Python package is named as the package.
    keys = {module: ROSDEP_KEYS.get(module, module) for module in _third_party_imports()}
    needed = {key for key in keys.values() if key is not None}
    assert needed - declared == set(), "imported but not declared in package.xml"
    assert declared - needed == set(), "declared in package.xml but imported nowhere"


@pytest.mark.ros
@pytest.mark.slow  # about 1.5 min: a colcon build and a graph
def test_the_workspace_builds_and_the_graph_runs_from_the_install_space(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    env = {k: v for k, v in ros_env.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH")}
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    underlay = {"AMENT_PREFIX_PATH": sys.prefix, "CMAKE_PREFIX_PATH": sys.prefix}
    build = subprocess.run(
        [
            *(str(VENV_BIN / "colcon"), "--log-base", str(tmp_path / "log"), "build"),
            *("--base-paths", str(REPO / "ros2_pkgs"), "--symlink-install"),
            *(
                "--build-base",
                str(tmp_path / "build"),
                "--install-base",
                str(tmp_path / "install"),
            ),
        ],
        cwd=tmp_path,
        env={**env, **underlay},
        capture_output=True,
        text=True,
        timeout=480,
        check=False,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    install = tmp_path / "install"
    # Every package of ros2_pkgs but the ignored copy of tf2_msgs.
    assert sorted(p.name for p in install.iterdir() if p.is_dir()) == [
        "vbi_interfaces",
        "vbi_ros",
    ]
    share = install / "vbi_ros" / "share" / "vbi_ros"
    assert (share / "launch" / "kph_graph.launch.yaml").is_file()
    assert (share / "dds" / "fastdds_local.xml").is_file()
    assert (install / "vbi_ros" / "lib" / "vbi_ros" / "simulator_node").is_file()
    where = (
        "import sim_core, vbi_ros, vbi_interfaces; from vbi_ros.launcher import "
        "find_launch_file; print(sim_core.__file__, vbi_ros.__file__, vbi_interfaces.__file__, "
        "find_launch_file('vbi_ros', 'kph_graph.launch.yaml'))"
    )
    script = (
        f'. {install}/setup.sh && {sys.executable} -c "{where}" && '
        f"{install}/vbi_ros/lib/vbi_ros/vbi launch vbi_ros kph_graph.launch.yaml "
        "--real-time-factor 0 --duration 0.25 --json"
    )
    run = subprocess.run(
        ["bash", "-c", script],
        cwd=tmp_path,
        env={**env, "NUMBA_DISABLE_JIT": "1"},
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    first, summary = run.stdout.split("\n", 1)
    # The packages and the launch file come from the workspace, not from the repository.
    sim_core, vbi_ros, interfaces, launch_file = first.split()
    assert all(
        Path(p).is_relative_to(tmp_path) for p in (sim_core, vbi_ros, interfaces, launch_file)
    )
    assert Path(launch_file) == share / "launch" / "kph_graph.launch.yaml"
    result = json.loads(summary)
    assert result["reason"] == "simulator finished"
    assert result["exit_codes"] == {"wind": 0, "simulator": 0, "estimator": 0}
    assert "crossing done: 51 IMU samples" in run.stderr
