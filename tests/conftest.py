"""Shared test helpers: isolated ROS 2 environments and real node processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def pytest_configure(config: pytest.Config) -> None:
    """Compile the kernels into their on-disk cache once, before any test starts (in the
    xdist controller, or the only process): on a fresh clone the first simulation compiles
    them (about a minute), which would otherwise fall inside some test's wait for its
    graph, and the test processes would compile them at the same time."""
    if hasattr(config, "workerinput") or config.option.collectonly:
        return
    import hashlib
    import tempfile

    from sim_core.kernels import default_cache_dir

    sources = sorted((REPO / "sim_core" / "kernels").glob("*.py"))
    digest = hashlib.sha1(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    cache = Path(os.environ.get("NUMBA_CACHE_DIR") or default_cache_dir())
    stamp = cache / f".vbi-warm-{digest}"
    if stamp.exists():
        return
    with tempfile.TemporaryDirectory(prefix="vbi-kernels-") as out:
        done = [
            subprocess.run(
                [
                    *(sys.executable, "-m", "vbi_ros.cli.main", "simulate", "--preset", preset),
                    *("--duration", "1.0", "--out", f"{out}/{preset}", "--quiet"),
                ],
                check=False,
                capture_output=True,
                cwd=REPO,
            ).returncode
            for preset in ("kph", "yang2004")
        ]
    if not any(done) and cache.is_dir():
        stamp.touch()


@pytest.fixture
def ros_env() -> Iterator[dict[str, str]]:
    """Environment for a test graph that hears nothing but itself.

    A ``ROS_DOMAIN_ID`` reserved through ``domain_coordinator`` (so parallel test runs never
    share one) and discovery limited to this host.
    """
    from domain_coordinator import domain_id

    with domain_id() as domain:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(domain)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env.pop("ROS_STATIC_PEERS", None)
        env["PYTHONUNBUFFERED"] = "1"
        yield env


def start_process(
    args: Sequence[str], env: dict[str, str], **kwargs: object
) -> subprocess.Popen[str]:
    """Start a real process of this venv's interpreter with ``args``."""
    return subprocess.Popen(
        [sys.executable, *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,  # type: ignore[arg-type]
    )


def stop_process(proc: subprocess.Popen[str], grace_s: float = 5.0) -> tuple[str, str]:
    """End ``proc`` by its own PID: SIGINT first, then SIGTERM, then SIGKILL; its output."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:
            break
        proc.send_signal(sig)
        try:
            proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            continue
    out, err = proc.communicate()
    return out, err


def run_to_end(
    args: Sequence[str], env: dict[str, str], timeout_s: float = 600.0
) -> tuple[int, str, str]:
    """Run a process of this venv's interpreter to its end: (status, stdout, stderr).

    On timeout it is stopped by its PID (SIGINT first) and the timeout re-raised.
    """
    proc = start_process(args, env)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        stop_process(proc)
        raise
    return proc.returncode, out, err


@pytest.fixture
def tiny_disk(tmp_path: Path) -> Iterator[Path]:
    """An empty 2 MB tmpfs to fill up (root and mount permission; skipped otherwise),
    unmounted afterwards, lazily if a file on it is still open."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mount)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield mount
    finally:
        if subprocess.run(["umount", str(mount)], check=False).returncode != 0:
            subprocess.run(["umount", "-l", str(mount)], check=False)


def node_children(parent: int) -> dict[int, str]:
    """``{pid: module}`` of the live processes started by ``parent`` that run
    ``python -m vbi_ros.nodes.*`` (read from /proc)."""
    found = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
            status = (proc / "status").read_text()
        except OSError:
            continue
        ppid = next(int(s.split()[1]) for s in status.splitlines() if s.startswith("PPid:"))
        modules = [p.decode() for p in cmdline if p.startswith(b"vbi_ros.nodes.")]
        if ppid == parent and modules:
            found[int(proc.name)] = modules[0]
    return found
