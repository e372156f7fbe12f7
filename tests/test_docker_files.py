"""docker/Dockerfile, docker/compose.yaml and .dockerignore agree with the project.

No Docker engine is needed: the files are read and checked against the Makefile, pyproject.toml,
the launcher's node table and ``vbi launch``'s own wiring of the graph; the last test runs the
compose services' commands as local processes, which is what the containers run.
"""

from __future__ import annotations

import contextlib
import fnmatch
import itertools
import json
import re
import shlex
import signal
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.conftest import REPO, run_to_end, stop_process

DOCKER = REPO / "docker"
DOCKERFILE = DOCKER / "Dockerfile"
COMPOSE = DOCKER / "compose.yaml"
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def _compose() -> dict[str, Any]:
    data = yaml.safe_load(COMPOSE.read_text(encoding="utf-8"))
    assert isinstance(data, dict) and isinstance(data.get("services"), dict)
    return data


def _interpolate(value: str, env: dict[str, str] | None = None) -> str:
    """Compose's ``${VAR:-default}`` and ``${VAR}``, from ``env`` (none set: the defaults)."""
    env = env or {}

    def one(match: re.Match[str]) -> str:
        name, default = match.group(1), match.group(3) or ""
        return env.get(name) or default

    return re.sub(r"\$\{(\w+)(:-([^}]*))?\}", one, value)


def _ros_params(command: list[str]) -> dict[str, str]:
    """The ``-p name:=value`` pairs of a node's ``--ros-args``."""
    assert command and command[0] == "--ros-args", command
    params = {}
    for flag, arg in itertools.pairwise(command):
        if flag == "-p":
            name, value = arg.split(":=", 1)
            params[name] = _interpolate(value)
    return params


def _seconds(duration: str) -> float:
    """A compose duration (``20s``, ``1m30s``, ``500ms``) in seconds."""
    units = {"h": 3600.0, "m": 60.0, "s": 1.0, "ms": 1e-3, "us": 1e-6}
    parts = re.findall(r"(\d+(?:\.\d+)?)(ms|us|h|m|s)", str(duration))
    assert parts and "".join(n + u for n, u in parts) == str(duration), duration
    return sum(float(n) * units[u] for n, u in parts)


def _dockerfile_runs() -> list[str]:
    """The Dockerfile's instructions, continuation lines joined, comments left out."""
    lines = [
        line
        for line in DOCKERFILE.read_text(encoding="utf-8").splitlines()
        if not line.lstrip().startswith("#")
    ]
    return [i.strip() for i in re.sub(r"\\\n", " ", "\n".join(lines)).split("\n") if i.strip()]


def _node_modules() -> dict[str, str]:
    """Node name -> module, as ``vbi launch`` starts them."""
    from vbi_ros.cli.launch import NODE_EXECUTABLES
    from vbi_ros.launcher import EXECUTABLES

    return {name: EXECUTABLES[exe] for name, exe in NODE_EXECUTABLES.items()}


def test_compose_has_one_service_per_node_running_its_module() -> None:
    services = _compose()["services"]
    modules = _node_modules()
    assert set(services) == set(modules)
    for name, service in services.items():
        entrypoint = service["entrypoint"]
        assert entrypoint == ["python", "-m", modules[name]], (name, entrypoint)
        path = REPO / "ros2_pkgs" / "vbi_ros" / (modules[name].replace(".", "/") + ".py")
        assert path.is_file(), path
        _ros_params(service.get("command", ["--ros-args"]))  # well-formed ROS arguments


def test_compose_services_stop_on_sigint_with_a_grace_period_on_one_network() -> None:
    data = _compose()
    services = data["services"]
    networks = set(data.get("networks") or {})
    assert networks, "compose defines no network"
    for name, service in services.items():
        assert service.get("stop_signal") == "SIGINT", name
        # rclpy ends a node cleanly on SIGINT; the default 10 s grace may cut a bag's close.
        assert _seconds(service["stop_grace_period"]) >= 10.0, name
        assert set(service["networks"]) <= networks and service["networks"], name
        assert service.get("network_mode") is None, name
        env = service["environment"]
        # LOCALHOST would keep every container deaf to the others.
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET", name
        assert _interpolate(str(env["ROS_DOMAIN_ID"])).isdigit(), name
        build = service["build"]
        assert (COMPOSE.parent / build["context"] / build["dockerfile"]).resolve() == DOCKERFILE
    recorder = services["recorder"]
    others = [_seconds(s["stop_grace_period"]) for n, s in services.items() if n != "recorder"]
    assert _seconds(recorder["stop_grace_period"]) >= max(others)


def test_the_recorder_writes_into_the_bags_volume_the_image_prepares() -> None:
    data = _compose()
    assert "bags" in (data.get("volumes") or {})
    recorder = data["services"]["recorder"]
    mounts = {v.split(":")[0]: v.split(":")[1] for v in recorder["volumes"]}
    assert "bags" in mounts
    target = mounts["bags"]
    params = _ros_params(recorder["command"])
    output = params.get("output", "")
    # The bag goes into the volume: its own path, or the working directory (the default name).
    assert output.startswith(target + "/") if output else recorder["working_dir"] == target
    # The image creates the mount point for its non-root user (a named volume takes its owner).
    runs = " ".join(_dockerfile_runs())
    assert re.search(rf"mkdir (-p )?{re.escape(target)}\b", runs), target
    assert re.search(rf"chown \S+ {re.escape(target)}\b", runs), target


def test_the_simulator_waits_for_the_subscribers_vbi_launch_makes_it_wait_for() -> None:
    """The compose graph is ``vbi launch --record``'s: the same start condition."""
    from vbi_ros.cli.launch import build_graph
    from vbi_ros.cli.main import build_parser

    services = _compose()["services"]
    parser, _ = build_parser()
    args = parser.parse_args(
        ["launch", "--nodes", ",".join(services), "--record", "/nonexistent/bag"]
    )
    specs, _ = build_graph(args, Path("/nonexistent/result.json"))
    simulator = next(s for s in specs if s.executable == "simulator_node")
    expected = {k: str(v) for k, v in simulator.parameters[0].items() if k.startswith("min_")}
    got = _ros_params(services["simulator"]["command"])
    assert {k: v for k, v in got.items() if k.startswith("min_")} == expected
    assert float(got["start_timeout_s"]) >= 30.0  # containers start slower than processes


def _makefile_pip_steps() -> tuple[str, list[str], str, str]:
    """(pip's pinned version, the project's extras, the interface and the tf2_msgs folders)
    of ``make setup``."""
    text = (REPO / "Makefile").read_text(encoding="utf-8")
    pip_pin = re.search(r"pip install .*\bpip==([\w.]+)", text)
    project = re.search(r"pip install .*-e '\.\[([\w,-]+)\]'", text)
    iface_dir = re.search(r"^IFACE_DIR := (\S+)", text, re.MULTILINE)
    tf2_dir = re.search(r"^TF2_DIR := (\S+)", text, re.MULTILINE)
    assert pip_pin and project and iface_dir and tf2_dir, "the Makefile's setup steps changed"
    assert "--no-build-isolation ./$(IFACE_DIR)" in text
    assert "--no-build-isolation ./$(TF2_DIR)" in text
    return pip_pin.group(1), project.group(1).split(","), iface_dir.group(1), tf2_dir.group(1)


def test_the_dockerfile_installs_as_make_setup_does() -> None:
    runs = _dockerfile_runs()
    assert runs[0] == "FROM python:3.11-slim"
    assert PYPROJECT["project"]["requires-python"].startswith(">=3.11,")  # the image's 3.11
    apt = next(r for r in runs if "apt-get install" in r)
    for package in ("cmake", "g++", "make"):  # make: cmake's generator without ninja
        assert re.search(rf"\s{re.escape(package)}(\s|$)", apt), package
    pip_version, extras, iface_dir, tf2_dir = _makefile_pip_steps()
    install = " ".join(r for r in runs if r.startswith("RUN") and "pip install" in r)
    commands = [shlex.split(c) for c in re.split(r"&&", install.removeprefix("RUN "))]
    pips = [c for c in commands if c[:4] == ["python", "-m", "pip", "install"]]
    assert [c[4:] for c in pips] == [
        [f"pip=={pip_version}"],
        # The image needs no dev tools, and a non-editable install.
        [".[" + ",".join(e for e in extras if e != "dev") + "]"],
        ["--no-build-isolation", f"./{iface_dir}"],
        ["--no-build-isolation", f"./{tf2_dir}"],
    ]
    assert all(e in PYPROJECT["project"]["optional-dependencies"] for e in extras)


def test_the_image_runs_vbi_as_a_non_root_user() -> None:
    runs = _dockerfile_runs()
    users = [r.split()[1] for r in runs if r.startswith("USER ")]
    assert users and users[-1] not in ("root", "0"), users
    last_user = max(i for i, r in enumerate(runs) if r.startswith("USER "))
    last_install = max(i for i, r in enumerate(runs) if "install" in r)
    assert last_install < last_user  # installs as root, runs as the user
    entrypoint = next(r for r in runs if r.startswith("ENTRYPOINT "))
    assert json.loads(entrypoint.removeprefix("ENTRYPOINT ")) == ["vbi"]
    assert "vbi" in PYPROJECT["project"]["scripts"]


def test_dockerignore_keeps_out_local_state_but_not_what_the_build_needs() -> None:
    patterns = [
        line.strip()
        for line in (REPO / ".dockerignore").read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.startswith("#")
    ]

    def ignored(path: str) -> bool:
        return any(
            fnmatch.fnmatch(path, p.rstrip("/")) or fnmatch.fnmatch(path.split("/")[0], p)
            for p in patterns
        )

    for path in (".venv", "out", ".git"):
        assert ignored(path), path
    # pyproject's readme, the packages, the messages and the Makefile the image mirrors.
    needed = [
        "pyproject.toml",
        PYPROJECT["project"]["readme"],
        "sim_core/scenario.py",
        "ros2_pkgs/vbi_ros/vbi_ros/nodes/wind_node.py",
        "ros2_pkgs/vbi_interfaces/CMakeLists.txt",
        "ros2_pkgs/vbi_interfaces/pyproject.toml",
    ]
    for path in needed:
        assert (REPO / path).exists(), path
        assert not ignored(path), path


def test_the_fastdds_profile_is_a_unicast_discovery_profile() -> None:
    root = ET.parse(DOCKER / "fastdds_peers.xml").getroot()
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    assert root.tag == f"{{{ns['f']}}}dds"
    participant = root.find("f:profiles/f:participant", ns)
    assert participant is not None and participant.get("is_default_profile") == "true"
    builtin = participant.find("f:rtps/f:builtin", ns)
    assert builtin is not None
    assert builtin.find("f:metatrafficUnicastLocatorList/f:locator", ns) is not None
    peers = builtin.findall("f:initialPeersList/f:locator/f:udpv4/f:address", ns)
    assert len(peers) >= 2


#: Where the Dockerfile copies the repository (``WORKDIR /opt/vbi``, ``COPY . .``).
IMAGE_REPO = "/opt/vbi"


def _profile_env(service: dict) -> dict[str, str]:
    """The service's Fast DDS profile variable, with the image's repository path mapped to
    this checkout (so that a local run uses the same profile)."""
    value = _interpolate(str(service["environment"]["FASTRTPS_DEFAULT_PROFILES_FILE"]))
    return {"FASTRTPS_DEFAULT_PROFILES_FILE": value.replace(IMAGE_REPO, str(REPO), 1)}


def test_the_services_get_the_heartbeat_profile_vbi_launch_gives() -> None:
    from vbi_ros.launcher import FASTDDS_PROFILE

    assert re.search(rf"^WORKDIR {IMAGE_REPO}$", DOCKERFILE.read_text(), re.MULTILINE)
    for name, service in _compose()["services"].items():
        local = Path(_profile_env(service)["FASTRTPS_DEFAULT_PROFILES_FILE"])
        assert local.resolve() == FASTDDS_PROFILE.resolve(), name


@pytest.mark.ros
def test_the_compose_services_run_the_graph_as_processes(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """Each service's entrypoint and command, started in compose's order (depends_on), then
    stopped as compose stops them (its stop_signal, within its grace): a complete bag."""
    services = _compose()["services"]
    # The foxglove service listens on loopback here, on a free port (in its container: every
    # interface, published on the host's loopback).
    settings = {
        "VBI_REAL_TIME_FACTOR": "0.0",
        "VBI_DURATION_S": "2.0",
        "VBI_FOXGLOVE_HOST": "127.0.0.1",
        "VBI_FOXGLOVE_PORT": "0",
    }
    bags = tmp_path / "bags"
    bags.mkdir()
    order = [n for n in services if n != "simulator"] + ["simulator"]
    assert set(services["simulator"]["depends_on"]) == set(order[:-1])
    running: dict[str, subprocess.Popen[str]] = {}
    try:
        for name in order:
            service = services[name]
            entrypoint = service["entrypoint"]
            assert entrypoint[0] == "python"
            command = [_interpolate(str(a), settings) for a in service["command"]]
            cwd = bags if service.get("working_dir") == "/bags" else tmp_path
            running[name] = subprocess.Popen(
                [sys.executable, *entrypoint[1:], *command],
                env={**ros_env, **_profile_env(service)},
                cwd=cwd,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
        simulator = running.pop("simulator")
        _, sim_err = simulator.communicate(timeout=240)
        assert simulator.returncode == 0, sim_err[-3000:]
        for name in reversed(order[:-1]):
            proc = running.pop(name)
            grace = _seconds(services[name]["stop_grace_period"])
            proc.send_signal(signal.SIGINT)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=grace)
            assert proc.returncode == 0, (name, stop_process(proc)[1][-3000:])
    finally:
        for proc in running.values():
            stop_process(proc)
    (bag,) = list(bags.iterdir())
    status, out, err = run_to_end(["-m", "vbi_ros.cli.main", "info", str(bag), "--json"], ros_env)
    assert status == 0, err
    info = json.loads(out)
    assert info["complete"], info
    counts = {t["name"]: t["count"] for t in info["topics"]}
    assert counts["/vehicle/imu/data_raw"] == 401
    assert counts["/vehicle/gnss/fix"] == 21
    assert counts["/clock"] == 401
