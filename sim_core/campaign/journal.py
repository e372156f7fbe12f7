"""A campaign's rows on disk: ``runs.jsonl`` is the journal, ``runs.csv`` is made from it.

``runs.jsonl`` holds one JSON row per line, appended with one ``write`` of the whole line
and synced as each run finishes, so a crash leaves at most a torn last line (no newline),
which :func:`open_journal` cuts off. ``runs.csv`` holds the same rows flattened: appended
beside the journal while a campaign runs, and rewritten from the journal (a temporary file
renamed over it) when a campaign starts and when it ends, so it never holds a row the
journal lacks, a row twice, or a header of another campaign.

When a run's row supersedes an older one (a ``lost`` run that ran again), the journal is
compacted the same way: each run's latest row, in the order the runs finished.

:func:`open_journal` reads the journal strictly: a line that is not UTF-8, not JSON, or not
a row of this campaign is refused with one line naming the file and the line number (it
would otherwise mix rows of other campaigns, or be a disk's damage).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sim_core.campaign.errors import CampaignError
from sim_core.campaign.scoring import SPECS, WHEN
from sim_core.campaign.spec import Campaign

JSONL = "runs.jsonl"
CSV = "runs.csv"
#: Row statuses: a finished run (``ok``, ``failed``) and a run to run again (``lost``).
STATUSES = ("ok", "failed", "lost")
#: The nested fields of an ``ok`` row, each keyed by channel.
PER_CHANNEL = ("modes_hz", "estimates_hz", "errors", "all_pass_peaks_hz")


def csv_columns(campaign: Campaign) -> list[str]:
    """The CSV header: the grid point, then per channel the modes, then per method and pass
    count the estimates and each mode's error, then the bag, wall time and worker."""
    columns = ["key", "cell", "run_id", "status", "error", "seed", *campaign.axes]
    columns += ["scenario_seed", "speed_mps", "mean_wind_mps", "n_passes", "lost_cables"]
    for channel in campaign.channels:
        label = SPECS[channel].label
        columns += [f"{channel}.{label}{j + 1}_hz" for j in range(2)]
        for method in campaign.methods_of(channel):
            for when in WHEN:
                prefix = f"{channel}.{method}.{when}"
                columns.append(f"{prefix}.estimates_hz")
                columns += [f"{prefix}.{label}{j + 1}_error" for j in range(2)]
        columns.append(f"{channel}.all_pass_peaks_hz")
        if campaign.plugin_channels:  # a campaign with plug-ins: the failed methods' lines
            columns.append(f"{channel}.method_errors")
    return [*columns, "bag", "simulate_s", "wall_s", "worker"]


def flatten(row: Mapping[str, Any]) -> dict[str, Any]:
    """A row in the CSV's columns (lists as space-separated values)."""
    out: dict[str, Any] = {}
    for key, value in row.items():
        if key in PER_CHANNEL or key == "method_errors":
            continue
        out[key] = _cell(value)
    for channel, modes in row.get("modes_hz", {}).items():
        label = SPECS[channel].label
        for j, f in enumerate(modes):
            out[f"{channel}.{label}{j + 1}_hz"] = _cell(f)
        for method, by_when in row["estimates_hz"][channel].items():
            for when, found in by_when.items():
                prefix = f"{channel}.{method}.{when}"
                out[f"{prefix}.estimates_hz"] = _cell(found)
                for j, e in enumerate(row["errors"][channel][method][when]):
                    out[f"{prefix}.{label}{j + 1}_error"] = _cell(e)
        out[f"{channel}.all_pass_peaks_hz"] = _cell(row["all_pass_peaks_hz"][channel])
    for channel, failed in row.get("method_errors", {}).items():
        out[f"{channel}.method_errors"] = "; ".join(f"{m}: {line}" for m, line in failed.items())
    return out


def _cell(value: Any) -> Any:
    if isinstance(value, list):
        return " ".join(repr(v) if isinstance(v, float) else str(v) for v in value)
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else value


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``runs.jsonl`` in file order, leniently (a torn last line or a line
    that is not JSON is skipped): for reading a finished campaign's rows."""
    if not path.exists():
        return []
    rows = []
    with path.open(encoding="utf-8", errors="replace") as stream:
        for line in stream:
            if not line.endswith("\n"):
                break
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict):
                rows.append(row)
    return rows


def latest(rows: Iterable[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Run key -> its last row, in the order of those last rows."""
    out: dict[str, dict[str, Any]] = {}
    for row in rows:
        key = str(row["key"])
        out.pop(key, None)
        out[key] = dict(row)
    return out


def _problem(row: Any, campaign: Campaign, ids: Mapping[str, str]) -> str | None:
    """Why ``row`` is not a row of ``campaign``, or None."""
    if not isinstance(row, dict):
        return f"not a JSON object but {type(row).__name__}"
    key = row.get("key")
    if not isinstance(key, str):
        return "no run key"
    if key not in ids:
        return f"run {key!r} is not in this campaign"
    if row.get("run_id") != ids[key]:
        return f"run {key!r} has run_id {row.get('run_id')!r}, not {ids[key]!r}"
    status = row.get("status")
    if status not in STATUSES:
        return f"run {key!r} has status {status!r} (not one of {', '.join(STATUSES)})"
    if status == "ok":
        for name in PER_CHANNEL:
            table = row.get(name)
            if not isinstance(table, dict) or any(c not in table for c in campaign.channels):
                return f"run {key!r} is ok but its {name} lacks a channel"
    return None


def open_journal(path: Path, campaign: Campaign) -> list[dict[str, Any]]:
    """Cut the journal's torn last line, then read every row, checked against ``campaign``.

    Raises:
        CampaignError: a line that is not UTF-8, not JSON, or not a row of ``campaign`` (the
            message names the file and the line), or the file cannot be read or cut.
    """
    if not path.exists():
        return []
    try:
        data = path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            with path.open("r+b") as stream:
                stream.truncate(keep)
            data = data[:keep]
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read ({exc.strerror})") from None
    ids = {r.key: r.run_id for r in campaign.runs}
    rows = []
    for number, raw in enumerate(data.split(b"\n")[:-1], start=1):
        where = f"{path} line {number}"
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            problem: str | None = "not UTF-8 text"
        else:
            if not text.strip():
                continue
            try:
                row = json.loads(text)
            except (json.JSONDecodeError, RecursionError) as exc:
                problem = f"not JSON ({getattr(exc, 'msg', 'nested too deeply')})"
            else:
                problem = _problem(row, campaign, ids)
        if problem is not None:
            raise CampaignError(
                f"{where}: {problem}: not a row of campaign '{campaign.name}'; repair or "
                "delete that line, or use another --out"
            )
        rows.append(row)
    return rows


def write_atomically(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all: a temporary file beside it, synced, renamed over.

    Raises:
        OSError: the file cannot be written (the temporary file is removed).
    """
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with tmp.open("w", encoding="utf-8", newline="") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    with contextlib.suppress(OSError):  # the rename itself, on file systems that allow it
        folder = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)


def jsonl_line(row: Mapping[str, Any]) -> str:
    """One row as its journal line (strict JSON: no NaN)."""
    return json.dumps(row, allow_nan=False) + "\n"


def csv_text(campaign: Campaign, rows: Iterable[Mapping[str, Any]]) -> str:
    """The whole ``runs.csv`` of ``rows``: the campaign's header and a line per row."""
    buffer = io.StringIO()
    writer = csv.DictWriter(
        buffer, fieldnames=csv_columns(campaign), restval="", extrasaction="ignore"
    )
    writer.writeheader()
    for row in rows:
        writer.writerow(flatten(row))
    return buffer.getvalue()


def rewrite(
    out_dir: Path, campaign: Campaign, rows: Mapping[str, Mapping[str, Any]], *, journal: bool
) -> None:
    """Write ``runs.csv`` (and with ``journal`` ``runs.jsonl``) from ``rows`` (key -> the
    latest row), each whole or not at all.

    Raises:
        CampaignError: a file cannot be written (the message names it and the error).
    """
    targets = [(out_dir / CSV, csv_text(campaign, rows.values()))]
    if journal:
        targets.insert(0, (out_dir / JSONL, "".join(jsonl_line(r) for r in rows.values())))
    for path, text in targets:
        try:
            write_atomically(path, text)
        except OSError as exc:
            raise CampaignError(f"{path}: cannot write ({exc.strerror or exc})") from None


class Journal:
    """Appends finished runs' rows: ``runs.jsonl`` first (one ``write`` per line, synced),
    then their CSV line (flushed)."""

    def __init__(self, campaign: Campaign, out_dir: Path) -> None:
        self.out_dir = out_dir
        self._fd = os.open(
            out_dir / JSONL, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_CLOEXEC, 0o644
        )
        self._csv = (out_dir / CSV).open("a", encoding="utf-8", newline="")
        self._writer = csv.DictWriter(
            self._csv, fieldnames=csv_columns(campaign), restval="", extrasaction="ignore"
        )

    def append(self, row: Mapping[str, Any]) -> None:
        """Append one row to both files.

        Raises:
            OSError: the journal or the CSV cannot be written (a full disk): the campaign
                must stop; at most a torn journal line is left, which a resume cuts off.
        """
        data = jsonl_line(row).encode("utf-8")
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        os.fsync(self._fd)
        self._writer.writerow(flatten(row))
        self._csv.flush()

    def close(self) -> None:
        """Close both files (a CSV line that cannot be flushed any more is dropped: the CSV
        is rewritten from the journal when the campaign ends or resumes)."""
        with contextlib.suppress(OSError):
            os.close(self._fd)
        with contextlib.suppress(OSError):
            self._csv.close()
