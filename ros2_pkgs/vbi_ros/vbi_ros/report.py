"""A campaign's leaderboard, ``report.html``: the methods side by side, self-contained.

One page beside ``runs.csv`` (:func:`write_report`), with no reference outside itself (its
figures are PNG inline as ``data:`` URIs, its style inline), so it opens offline and can be
mailed. Per grid cell and channel:

* the leaderboard: one row per method and car model, after the largest number of passes
  scored: each scored mode's median error and 10-90 % band, its detection rate, the share
  of false confirmations (:mod:`sim_core.campaign.leaderboard`, the estimator benchmark's
  statistics), and the cell's wall time per run (simulation and the scoring of every
  method, which share the run);
* the same against the number of passes (every ``score.pass_counts``; without them, after
  1 and after all passes, from the rows' first- and last-pass scoring);
* a figure of the median error (10-90 % band) and the detection rate against passes.

Then the runs that failed or were lost, each with its error line, and the runs not yet
run. The truth of a false confirmation is every mode of the channel's kind in the run's
model (:func:`kind_modes`).
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

REPORT_NAME = "report.html"

Row = Mapping[str, Any]


def kind_modes(campaign: Any) -> Callable[[Row, str], list[float]]:
    """``(row, kind) -> every mode of that kind in the run's model``, Hz (the bridge of the
    run's scenario solved for its ``solver.n_modes`` modes, as the run's truth is; each
    distinct bridge, damage cases differ, solved once)."""
    from sim_core.bridges import build_bridge

    scenarios = {run.key: run.scenario for run in campaign.runs}
    solved: dict[Any, tuple[list[float], list[str]]] = {}

    def modes(row: Row) -> tuple[list[float], list[str]]:
        scenario = scenarios[str(row["key"])]
        key = (scenario.bridge, scenario.solver.n_modes)
        if key not in solved:
            found = build_bridge(scenario.bridge).modes(scenario.solver.n_modes)
            solved[key] = (
                [float(f) for f in found.frequencies_hz],
                [str(k) for k in found.kinds],
            )
        return solved[key]

    def of_kind(row: Row, kind: str) -> list[float]:
        freqs, kinds = modes(row)
        return [f for f, k in zip(freqs, kinds, strict=True) if k == kind]

    return of_kind


def _pct(value: float) -> str:
    if value is None or not math.isfinite(value):
        return "none"
    return f"{100 * value:.2f} %"


def _rate(values: Any) -> str:
    import numpy as np

    return "n/a" if values is None else f"{100 * float(np.mean(values)):.0f} %"


def _figure(stats: Mapping[Any, Any], labels: Sequence[str], title: str) -> str:
    """The error (median, 10-90 % band) and detection rate against passes, as a data URI."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from sim_core.campaign.metrics import band

    fig, axes = plt.subplots(2, len(labels), figsize=(5 * len(labels), 6.5), squeeze=False)
    series = sorted({(k[0], k[1]) for k in stats})
    for colour, (model, method) in enumerate(series):
        keys = sorted((k for k in stats if k[:2] == (model, method)), key=lambda k: k[2])
        n = np.array([k[2] for k in keys])
        style = "-" if model == "perturbed" else ":" if len(series) > 1 else "-"
        for j in range(len(labels)):
            spread = np.array([band(stats[k].errors[:, j]) for k in keys])
            capped = 100 * np.minimum(spread, 1.0)  # no peak drawn at 100 %
            err_ax, det_ax = axes[0, j], axes[1, j]
            name = f"{method} ({model})"
            err_ax.plot(n, capped[:, 0], style, marker="o", color=f"C{colour}", label=name)
            err_ax.fill_between(n, capped[:, 1], capped[:, 2], color=f"C{colour}", alpha=0.12)
            det = [100 * float(np.mean(stats[k].hits[:, j])) for k in keys]
            det_ax.plot(n, det, style, marker="o", color=f"C{colour}", label=name)
    counts = sorted({k[2] for k in stats})
    for j, label in enumerate(labels):
        axes[0, j].set_yscale("log")
        axes[0, j].set_ylabel(f"{label}: |f - f_mode| / f_mode (%)")
        axes[0, j].set_title(f"{label}: median error, 10-90 % band (none: 100 %)", fontsize=9)
        axes[1, j].set_ylabel(f"{label}: detected (%)")
        axes[1, j].set_ylim(-5, 105)
        axes[1, j].set_xlabel("passes")
        for ax in axes[:, j]:
            ax.set_xticks(counts, [str(n) for n in counts])
            ax.grid(True, which="both", alpha=0.3)
    axes[1, 0].legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


_STYLE = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td.name { text-align: left; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
img { max-width: 100%; }
"""


def _table(
    caption: str,
    labels: Sequence[str],
    keys: Sequence[Any],
    stats: Mapping[Any, Any],
    *,
    with_passes: bool,
    css_class: str,
) -> list[str]:
    from sim_core.campaign.metrics import band

    e = html.escape
    head = ["method", "car model"] + (["passes"] if with_passes else [])
    for label in labels:
        head += [f"{label} median", f"{label} 10-90 %", f"{label} detected"]
    head += ["false confirmations", "runs"]
    out = [
        f'<table class="{css_class}"><caption>{e(caption)}</caption>',
        "<tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>",
    ]
    for key in keys:
        s = stats[key]
        cells = [f'<td class="name">{e(key[1])}</td>', f'<td class="name">{e(key[0])}</td>']
        if with_passes:
            cells.append(f"<td>{key[2]}</td>")
        for j in range(len(labels)):
            median, p10, p90 = band(s.errors[:, j])
            cells += [
                f"<td>{_pct(median)}</td>",
                f"<td>{_pct(p10)} - {_pct(p90)}</td>",
                f"<td>{_rate(s.hits[:, j])}</td>",
            ]
        cells += [f"<td>{_rate(s.false)}</td>", f"<td>{s.errors.shape[0]}</td>"]
        out.append('<tr class="method">' + "".join(cells) + "</tr>")
    out.append("</table>")
    return out


def render(campaign: Any, rows: Mapping[str, Row], *, wall_s: float | None = None) -> str:
    """The page's HTML for ``campaign`` and its rows (run key -> latest row)."""
    import numpy as np

    from sim_core.campaign.leaderboard import statistics
    from sim_core.campaign.scoring import SPECS
    from sim_core.campaign.summary import cells

    e = html.escape
    of_kind = kind_modes(campaign)
    done = list(rows.values())
    bad = [r for r in done if r.get("status") != "ok"]
    pending = [run.key for run in campaign.runs if run.key not in rows]
    body = [
        f"<h1>Campaign {e(campaign.name)}: methods side by side</h1>",
        f"<p>{e(campaign.description)}</p>" if campaign.description else "",
        f'<p class="counts">{len(campaign.runs)} runs: {len(done) - len(bad)} finished, '
        f"{sum(r.get('status') == 'failed' for r in bad)} failed, "
        f"{sum(r.get('status') == 'lost' for r in bad)} lost, {len(pending)} not run; "
        f"source {e(campaign.source)}"
        + (f"; {wall_s:.1f} s wall in the last session" if wall_s is not None else "")
        + "</p>",
        f"<p>error = |f - f_mode| / f_mode of the peak nearest the mode, any status (none: "
        f"the method gave no peak); detected = a confirmed peak within "
        f"{100 * campaign.hit_fraction:g} % of the mode; false confirmation = an estimate "
        f"holding a confirmed peak with no mode of the channel's kind within "
        f"{100 * campaign.hit_fraction:g} %; truth: each run's own model modes. Median and "
        "10-90 % band over the finished runs of a cell (a run without a peak counts as the "
        "largest error). Without <code>score.pass_counts</code> the rows keep no peak's "
        "status: detection then counts the nearest peak within the fraction, and false "
        "confirmations are n/a.</p>",
    ]
    for cell, members in cells(campaign, rows).items():
        ok = [r for r in members if r.get("status") == "ok"]
        walls = [float(r["wall_s"]) for r in ok if "wall_s" in r]
        sims = [float(r["simulate_s"]) for r in ok if "simulate_s" in r]
        timing = (
            f"wall time per run: median {np.median(walls):.1f} s "
            f"({min(walls):.1f} - {max(walls):.1f} s), of which simulation "
            f"{np.median(sims):.1f} s; the methods share each run"
            if walls and sims
            else "no finished run"
        )
        body.append(f"<h2>{e(cell or 'all runs')}</h2>")
        body.append(
            f'<p class="timing">{len(ok)} of {len(members)} runs finished; {e(timing)}</p>'
        )
        for channel in campaign.channels:
            spec = SPECS[channel]
            stats = statistics(
                ok,
                channel,
                campaign.methods_of(channel),
                campaign.hit_fraction,
                lambda row, kind=spec.kind: of_kind(row, kind),  # type: ignore[misc]
            )
            if not stats:
                body.append(f"<p>{e(channel)} channel: no finished run to score.</p>")
                continue
            modes = len(next(iter(stats.values())).errors[0])
            labels = [f"{spec.label}{j + 1}" for j in range(modes)]
            order = {m: k for k, m in enumerate(campaign.methods_of(channel))}
            keys = sorted(stats, key=lambda k: (order.get(k[1], 99), k[0] != "perturbed", k[2]))
            most = max(k[2] for k in keys)
            board = [k for k in keys if k[2] == most]
            body += _table(
                f"{channel} channel: leaderboard after {most} pass{'es' if most > 1 else ''}",
                labels,
                board,
                stats,
                with_passes=False,
                css_class="leaderboard",
            )
            body += _table(
                f"{channel} channel: against the number of passes",
                labels,
                keys,
                stats,
                with_passes=True,
                css_class="passes",
            )
            uri = _figure(stats, labels, f"{campaign.name}, {cell or 'all runs'}, {channel}")
            body.append(
                f'<p><img class="figure" alt="{e(channel)}: error and detection against '
                f'passes" src="{uri}"></p>'
            )
    if bad:
        body.append("<h2>Failed and lost runs</h2>")
        body.append('<table class="failures"><tr><th>run</th><th>status</th><th>error</th></tr>')
        body += [
            f'<tr class="failure"><td class="name">{e(str(r["key"]))}</td>'
            f'<td class="name">{e(str(r.get("status")))}</td>'
            f'<td class="name">{e(str(r.get("error")))}</td></tr>'
            for r in bad
        ]
        body.append("</table>")
    if pending:
        body.append(f"<h2>Not run ({len(pending)})</h2><p>{e(', '.join(pending))}</p>")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{e(campaign.name)}: report</title><style>{_STYLE}</style></head>"
        "<body>\n" + "\n".join(b for b in body if b) + "\n</body></html>\n"
    )


def write_report(
    campaign: Any, rows: Mapping[str, Row], out: Path, *, wall_s: float | None = None
) -> Path:
    """Write ``out/report.html`` whole (a temporary file renamed over it); its path.

    Raises:
        CliError: the file cannot be written (the rows stay in ``runs.jsonl``).
    """
    from vbi_ros.cli.common import CliError

    path = out / REPORT_NAME
    tmp = path.with_suffix(".html.part")
    page = render(campaign, rows, wall_s=wall_s)
    try:
        tmp.write_text(page, encoding="utf-8")
        tmp.replace(path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise CliError(f"{path}: cannot write the report ({exc.strerror or exc})") from None
    return path
