"""One run of a campaign, from its :class:`~sim_core.campaign.spec.RunSpec` to its row.

:func:`execute_run` is what a Dask worker executes: it simulates the run offline
(:func:`sim_core.vbi.simulate.run_crossing`), scores it (:mod:`sim_core.campaign.scoring`)
and returns its row, JSON-ready. It never raises for a failure of the run itself: the row
then has ``status = "failed"`` and the error's one line, and the campaign goes on. A method
other than ``estimator`` that fails (a plug-in that raises, returns garbage or runs out of
time) gives its one line in the row's ``method_errors[channel][method]``, and the run's
other methods keep their results. A failure of the run's surroundings (:func:`environmental`:
a full disk, no memory left) gives ``status = "lost"`` instead, which ``--resume`` runs
again. All the run's randomness comes from its scenario's seed, so a row is the same on
every worker and every scheduler, apart from :data:`VOLATILE`: ``simulate_s`` (the
simulation's wall time; ``wall_s`` - ``simulate_s`` is the scoring's), ``wall_s`` and
``worker``.
"""

from __future__ import annotations

import errno
import shutil
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim_core.campaign.scoring import Feeds, score_channel, score_pass_counts
from sim_core.campaign.spec import RunSpec
from sim_core.vbi.budget import MemoryBudgetError
from sim_core.vbi.simulate import CrossingResult, run_crossing

#: Fields of a row that depend on where and how fast it ran, not on the run.
VOLATILE = ("simulate_s", "wall_s", "worker")
#: ``bag_writer(result, scenario, path)``: writes the run's vehicle streams as a bag.
BagWriterFn = Callable[[CrossingResult, Any, str], None]
#: ``OSError`` numbers of the machine, not of the run: no space (or quota) left, an I/O
#: error, a read-only file system, no memory, too many open files.
ENVIRONMENTAL_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.ENOMEM, errno.EMFILE, errno.ENFILE}
)


def environmental(exc: BaseException) -> bool:
    """Whether ``exc`` is a failure of where the run ran, not of the run: another attempt
    on a machine with room may succeed. ``MemoryError`` and a refused memory budget depend
    on the memory free at the time; an ``OSError`` on :data:`ENVIRONMENTAL_ERRNOS` (its
    cause is searched too: a bag writer wraps the disk's error in its own)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        if isinstance(current, (MemoryError, MemoryBudgetError)):
            return True
        if isinstance(current, OSError) and current.errno in ENVIRONMENTAL_ERRNOS:
            return True
        current = current.__cause__ or current.__context__
    return False


@dataclass(frozen=True)
class RunOutcome:
    """A finished run: its row, and (change campaigns) channel -> per-pass spectra."""

    row: dict[str, Any]
    spectra: dict[str, tuple[Any, ...]] = field(default_factory=dict)


def worker_name() -> str:
    """The Dask worker's name (its address if unnamed), or the host name outside Dask."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        return socket.gethostname()
    return str(worker.name if worker.name is not None else worker.address)


def base_row(spec: RunSpec) -> dict[str, Any]:
    """The fields every row has, from the grid point (before the run)."""
    car = spec.scenario.test_car
    return {
        "key": spec.key,
        "cell": spec.cell,
        "run_id": spec.run_id,
        "status": "",
        "error": None,
        **{k: list(v) if isinstance(v, tuple) else v for k, v in spec.point.items()},
        "scenario_seed": spec.scenario.seed,
        "speed_mps": car.speed_mps,
        "mean_wind_mps": spec.scenario.wind.mean_speed_mps if spec.scenario.wind.enabled else 0.0,
        "n_passes": car.passes,
        "lost_cables": list(getattr(spec.scenario.bridge.cable_stayed, "lost_cables", ())),
    }


def execute_run(
    spec: RunSpec, *, bag_path: str | None = None, bag_writer: BagWriterFn | None = None
) -> RunOutcome:
    """Simulate and score one run; a failure is returned as a failed row.

    Args:
        spec: the run.
        bag_path: with ``bag_writer``, where the run's bag is written (on the worker's disk);
            what a previous attempt left there (a run without a finished row) is removed
            first, and a bag cut short by a failure is removed too.
        bag_writer: writes the bag (the ``vbi`` command passes its MCAP writer; sim_core
            has none).
    """
    start = time.perf_counter()
    row = base_row(spec)
    spectra: dict[str, tuple[Any, ...]] = {}
    try:
        result = run_crossing(spec.scenario)
        row["simulate_s"] = result.wall_s
        row.update({"modes_hz": {}, "estimates_hz": {}, "errors": {}, "all_pass_peaks_hz": {}})
        for channel in spec.channels:
            # each method is fed the record once: score_channel's estimator is by_passes'
            # exact one, and the paper's method is the same for both car models
            feeds = Feeds(result, timeout_s=spec.timeout_s)
            scored = score_channel(
                result,
                spec.scenario,
                channel,
                spec.estimator[channel],
                # with pass_counts, every method is scored in by_passes below
                ("estimator",) if spec.pass_counts else spec.methods,
                keep_spectra=spec.keep_spectra,
                feeds=feeds,
                method_settings=spec.method_settings,
            )
            row["modes_hz"][channel] = scored.modes_hz
            row["estimates_hz"][channel] = scored.estimates_hz
            row["errors"][channel] = scored.errors
            row["all_pass_peaks_hz"][channel] = scored.all_pass_peaks_hz
            failures = dict(scored.method_errors)
            if spec.keep_spectra:
                spectra[channel] = scored.pass_spectra
            if spec.pass_counts:
                row.setdefault("by_passes", {})[channel] = {
                    model: score_pass_counts(
                        result,
                        spec.scenario,
                        channel,
                        spec.estimator[channel],
                        spec.methods,
                        spec.pass_counts,
                        model,
                        feeds=feeds,
                        method_settings=spec.method_settings,
                        failures=failures,
                    )
                    for model in spec.car_models
                }
            if failures:  # only a run with a failed method has the key
                row.setdefault("method_errors", {})[channel] = failures
        if bag_writer is not None and bag_path is not None:
            _remove(bag_path)
            bag_writer(result, spec.scenario, bag_path)
            row["bag"] = bag_path
        row["status"] = "ok"
    except Exception as exc:  # a run's failure is data: the campaign goes on
        text = str(exc).strip().splitlines()
        row = base_row(spec)
        row["status"] = "lost" if environmental(exc) else "failed"
        row["error"] = f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")
        spectra = {}
        if bag_path is not None:
            _remove(bag_path)
    row["wall_s"] = time.perf_counter() - start
    row["worker"] = worker_name()
    return RunOutcome(row=row, spectra=spectra)


def _remove(path: str) -> None:
    """Remove a run's bag (a folder, or a file), if there is one; never raise."""
    target = Path(path)
    try:
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        elif target.exists() or target.is_symlink():
            target.unlink()
    except OSError:
        pass
