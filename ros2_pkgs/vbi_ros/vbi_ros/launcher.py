"""Start a node graph as one process per node, supervise it, and stop it cleanly.

The launch description mirrors ``launch_ros`` (its YAML front end)::

    launch:
      - node:
          pkg: vbi_ros
          exec: simulator_node
          name: simulator
          namespace: ""
          on_exit: shutdown          # the run ends when this node ends (exit 0 = success)
          param:
            - {name: duration_s, value: 60.0}
            - {from: params.yaml}    # a ROS parameter file (node: ros__parameters: ...)
          remap:
            - {from: /vehicle/imu/data_raw, to: /car/imu}

Each node runs as ``python -m <module> --ros-args ...`` of this interpreter. Its output is
prefixed with its name. The graph stops (SIGINT, then SIGTERM, then SIGKILL, each after a grace
period) when a node marked ``on_exit: shutdown`` ends, when any other node dies (named, with
its exit status), or on Ctrl-C / SIGTERM of the launcher.

The node processes get the launcher's environment (see :func:`node_environment`), plus, when
the RMW is Fast DDS and the user has chosen no Fast DDS profile, the profile of
``vbi_ros/dds/fastdds_local.xml`` (:data:`FASTDDS_PROFILE`): a 50 ms heartbeat period of
reliable writers instead of 3 s, so that the end of a run does not wait seconds for the last
acknowledgements.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import yaml

from sim_core.errors import SimCoreError

# Executables of the vbi_ros package: the console scripts a ROS user would `ros2 run`.
EXECUTABLES: dict[str, str] = {
    "wind_node": "vbi_ros.nodes.wind_node",
    "simulator_node": "vbi_ros.nodes.simulator_node",
    "estimator_node": "vbi_ros.nodes.estimator_node",
    "recorder_node": "vbi_ros.nodes.recorder_node",
    "player_node": "vbi_ros.nodes.player_node",
}


# The Fast DDS profile of local graphs: a short heartbeat of reliable writers, nothing else.
FASTDDS_PROFILE = Path(__file__).resolve().parent / "dds" / "fastdds_local.xml"
# Where Fast DDS looks for a profile: the variable Fast DDS 2.x reads (the 2.14 of the Jazzy
# wheels reads only this one) and its Fast DDS 3 name; the file it loads from the working
# directory unless SKIP_DEFAULT_XML_FILE=1 (and that file's Fast DDS 3 name).
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
WORKING_DIRECTORY_PROFILES = ("DEFAULT_FASTRTPS_PROFILES.xml", "DEFAULT_FASTDDS_PROFILES.xml")
FASTDDS_RMWS = ("", "rmw_fastrtps_cpp")  # "": RMW_IMPLEMENTATION unset, the wheels' default


def node_environment(base: Mapping[str, str], cwd: str | Path | None = None) -> dict[str, str]:
    """The environment of the node processes: ``base``, made ready for the children.

    The ROS wheels' bootstrap flag is dropped (each child must set its own library path),
    output is unbuffered, and :data:`FASTDDS_PROFILE` becomes ``FASTRTPS_DEFAULT_PROFILES_FILE``
    if the RMW is Fast DDS (``RMW_IMPLEMENTATION`` unset or ``rmw_fastrtps_cpp``) and the user
    chose no profile: neither variable of :data:`PROFILE_VARIABLES` is set (even to an empty
    value), and no default profile file that Fast DDS would load is in the working directory
    ``cwd`` (that of the children, the current one by default).
    """
    env = dict(base)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env.setdefault("PYTHONUNBUFFERED", "1")
    folder = Path.cwd() if cwd is None else Path(cwd)
    users = any(name in env for name in PROFILE_VARIABLES) or (
        env.get("SKIP_DEFAULT_XML_FILE") != "1"
        and any((folder / name).is_file() for name in WORKING_DIRECTORY_PROFILES)
    )
    fastdds = env.get("RMW_IMPLEMENTATION", "") in FASTDDS_RMWS
    # An install without the package data (a colcon build) keeps Fast DDS's defaults.
    if fastdds and not users and FASTDDS_PROFILE.is_file():
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)
    return env


class LaunchError(SimCoreError):
    """A launch description is invalid, or a node of the graph failed."""


@dataclass(frozen=True)
class NodeSpec:
    """One node of a launch description (the fields of ``launch_ros.actions.Node``).

    Attributes:
        package: ROS package of the executable (``vbi_ros``).
        executable: executable name, a key of :data:`EXECUTABLES`.
        name: node name (``__node`` remapping); also the prefix of its output.
        namespace: node namespace (``__ns``), empty for the root.
        parameters: parameter dicts and parameter-file paths, applied in order.
        remappings: ``(from, to)`` topic remappings.
        shutdown_on_exit: the run ends when this node ends.
    """

    package: str
    executable: str
    name: str
    namespace: str = ""
    parameters: tuple[Mapping[str, Any] | str, ...] = ()
    remappings: tuple[tuple[str, str], ...] = ()
    shutdown_on_exit: bool = False


def load_description(path: str | Path) -> list[NodeSpec]:
    """Read a launch description in the ``launch_ros`` YAML format (see the module doc)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LaunchError(f"{path}: no such launch file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LaunchError(f"{path}: cannot read launch file ({first})") from None
    if not isinstance(data, Mapping) or not isinstance(data.get("launch"), list):
        raise LaunchError(f"{path}: expected a top-level 'launch:' list")
    specs = []
    for index, entry in enumerate(data["launch"]):
        where = f"{path}: launch[{index}]"
        if not isinstance(entry, Mapping) or set(entry) != {"node"}:
            raise LaunchError(f"{where}: expected a 'node:' entry")
        specs.append(_node_from_yaml(entry["node"], where, path.parent))
    return specs


def _node_from_yaml(node: Any, where: str, base: Path) -> NodeSpec:
    known = {"pkg", "exec", "name", "namespace", "param", "remap", "on_exit"}
    if not isinstance(node, Mapping):
        raise LaunchError(f"{where}.node: expected a table")
    unknown = sorted(set(node) - known)
    if unknown:
        raise LaunchError(f"{where}.node: unknown key '{unknown[0]}' (known: {sorted(known)})")
    for key in ("pkg", "exec", "name"):
        if not isinstance(node.get(key), str) or not node[key]:
            raise LaunchError(f"{where}.node.{key}: required string")
    params: list[Mapping[str, Any] | str] = []
    inline: dict[str, Any] = {}
    for item in node.get("param", []) or []:
        if isinstance(item, Mapping) and set(item) == {"from"}:
            params.append(str((base / str(item["from"])).resolve()))
        elif isinstance(item, Mapping) and set(item) == {"name", "value"}:
            inline[str(item["name"])] = item["value"]
        else:
            raise LaunchError(f"{where}.node.param: expected {{name, value}} or {{from}}: {item}")
    if inline:
        params.append(inline)
    remaps = []
    for item in node.get("remap", []) or []:
        if not isinstance(item, Mapping) or set(item) != {"from", "to"}:
            raise LaunchError(f"{where}.node.remap: expected {{from, to}}: {item}")
        remaps.append((str(item["from"]), str(item["to"])))
    on_exit = node.get("on_exit")
    if on_exit not in (None, "shutdown"):
        raise LaunchError(f"{where}.node.on_exit: only 'shutdown' is supported, got {on_exit!r}")
    spec = NodeSpec(
        package=node["pkg"],
        executable=node["exec"],
        name=node["name"],
        namespace=str(node.get("namespace", "") or ""),
        parameters=tuple(params),
        remappings=tuple(remaps),
        shutdown_on_exit=on_exit == "shutdown",
    )
    _check_spec(spec, where)
    return spec


def _check_spec(spec: NodeSpec, where: str) -> None:
    if spec.package != "vbi_ros":
        raise LaunchError(f"{where}: package '{spec.package}' is not launchable here (vbi_ros)")
    if spec.executable not in EXECUTABLES:
        raise LaunchError(
            f"{where}: unknown executable '{spec.executable}' (known: {', '.join(EXECUTABLES)})"
        )


def node_command(spec: NodeSpec, param_files: Sequence[str]) -> list[str]:
    """The command line that starts ``spec`` with its parameter files and remappings."""
    _check_spec(spec, spec.name)
    command = [sys.executable, "-m", EXECUTABLES[spec.executable], "--ros-args"]
    command += ["-r", f"__node:={spec.name}"]
    if spec.namespace:
        command += ["-r", f"__ns:={spec.namespace}"]
    for path in param_files:
        command += ["--params-file", path]
    for source, target in spec.remappings:
        command += ["-r", f"{source}:={target}"]
    return command


def write_params_file(spec: NodeSpec, values: Mapping[str, Any], folder: Path) -> str:
    """A ROS parameter file for one node (``/**`` matches it whatever its namespace)."""
    path = folder / f"{spec.name}.params.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": dict(values)}}), encoding="utf-8")
    return str(path)


@dataclass
class _Running:
    spec: NodeSpec
    process: subprocess.Popen[bytes]
    threads: list[threading.Thread] = field(default_factory=list)


@dataclass
class LaunchResult:
    """How a launched graph ended."""

    exit_code: int
    reason: str
    exit_codes: dict[str, int | None]


class GraphLauncher:
    """Start, supervise and stop the processes of a launch description.

    Args:
        specs: the nodes, started in this order and stopped in reverse (the recorder, if
            first, is stopped last and so records everything the others sent).
        env: environment of the node processes (``ROS_DOMAIN_ID`` etc.), completed by
            :func:`node_environment`; the launcher's own environment if None.
        output: where the prefixed node output goes.
        grace_s: wait after each of SIGINT and SIGTERM before the next signal.
    """

    def __init__(
        self,
        specs: Sequence[NodeSpec],
        *,
        env: Mapping[str, str] | None = None,
        output: TextIO | None = None,
        grace_s: float = 5.0,
    ) -> None:
        names = [s.name for s in specs]
        duplicates = {n for n in names if names.count(n) > 1}
        if duplicates:
            raise LaunchError(f"node names must be unique: {sorted(duplicates)}")
        self._specs = list(specs)
        self._env = node_environment(os.environ if env is None else env)
        self._output = output or sys.stdout
        self._grace_s = grace_s
        self._lock = threading.Lock()
        self._running: list[_Running] = []
        self._stop = threading.Event()
        self._stop_reason = ""

    def request_stop(self, reason: str) -> None:
        """Ask the supervision loop to stop the graph (thread- and signal-safe)."""
        if not self._stop.is_set():
            self._stop_reason = reason
            self._stop.set()

    def run(
        self,
        param_values: Mapping[str, Mapping[str, Any]] | None = None,
        *,
        on_started: Callable[[], None] | None = None,
        poll_s: float = 0.05,
    ) -> LaunchResult:
        """Run the graph to its end; return how it ended.

        Args:
            param_values: extra parameters per node name, written to a parameter file that
                comes after the node's own parameters.
            on_started: called once all processes are started.
        """
        with tempfile.TemporaryDirectory(prefix="vbi-launch-") as tmp:
            folder = Path(tmp)
            for spec in self._specs:
                self._start(spec, folder, (param_values or {}).get(spec.name, {}))
            if on_started:
                on_started()
            exit_code, reason = self._supervise(poll_s)
            self._stop_all()
        codes = {r.spec.name: r.process.returncode for r in self._running}
        return LaunchResult(exit_code=exit_code, reason=reason, exit_codes=codes)

    def _start(self, spec: NodeSpec, folder: Path, extra: Mapping[str, Any]) -> None:
        files = []
        for index, item in enumerate([*spec.parameters, dict(extra)]):
            if isinstance(item, str):
                files.append(item)
            elif item:
                sub = folder / f"{index}"
                sub.mkdir(exist_ok=True)
                files.append(write_params_file(spec, item, sub))
        process = subprocess.Popen(
            node_command(spec, files),
            env=self._env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,  # Ctrl-C in a terminal reaches the launcher only
        )
        running = _Running(spec, process)
        for stream in (process.stdout, process.stderr):
            thread = threading.Thread(
                target=self._pump, args=(spec.name, stream), daemon=True, name=f"out-{spec.name}"
            )
            thread.start()
            running.threads.append(thread)
        self._running.append(running)

    def _pump(self, name: str, stream: Any) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode("utf-8", errors="replace").rstrip("\n")
            with self._lock:
                self._output.write(f"[{name}] {line}\n")
                self._output.flush()
        stream.close()

    def _supervise(self, poll_s: float) -> tuple[int, str]:
        while not self._stop.wait(poll_s):
            for running in self._running:
                code = running.process.poll()
                if code is None:
                    continue
                name = running.spec.name
                if running.spec.shutdown_on_exit and code == 0:
                    return 0, f"{name} finished"
                return (code or 1), f"node '{name}' exited with status {code}"
        return 130, self._stop_reason or "stopped"

    def _stop_all(self) -> None:
        for group in (self._running[1:][::-1], self._running[:1]):
            self._signal_group(group)
        for running in self._running:
            for thread in running.threads:
                thread.join(timeout=2.0)

    def _signal_group(self, group: Sequence[_Running]) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [r for r in group if r.process.poll() is None]
            if not alive:
                return
            for running in alive:
                running.process.send_signal(sig)
            deadline = time.monotonic() + self._grace_s
            for running in alive:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    running.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            if sig is signal.SIGKILL:
                return
            with self._lock:
                for running in alive:
                    if running.process.poll() is None:
                        self._output.write(
                            f"[launch] {running.spec.name} did not stop on {sig.name}\n"
                        )
