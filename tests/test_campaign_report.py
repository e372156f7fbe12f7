"""``report.html``: a campaign scoring three methods (estimator, no-cancel, paper; the car
model exact and perturbed) on two tiny runs, its leaderboard and figures checked with a
parser, then rendered in headless Chromium (Debian's ``chromium``; skipped where it is
absent): the DOM the browser built holds the table rows, and every figure decoded to a
picture of non-zero size."""

from __future__ import annotations

import base64
import os
import shutil
import struct
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

from sim_core.campaign import load
from sim_core.campaign.run import execute_run
from tests.test_campaign import write_campaign

THREE_METHODS = """
[score]
channels = ["vertical"]
methods = ["estimator", "no-cancel", "paper"]
hit_fraction = 0.03
pass_counts = [1]
car_models = ["exact", "perturbed"]
"""


class Page(HTMLParser):
    """The tables' rows by class, the images' sources, the failure rows."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.images: list[dict[str, str]] = []
        self._table: str | None = None
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "table":
            self._table = a.get("class", "")
            self.tables.setdefault(self._table, [])
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []
        elif tag == "img":
            self.images.append(a)

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._row is not None and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._table is not None and self._row is not None:
            self.tables[self._table].append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None


def parse(text: str) -> Page:
    page = Page()
    page.feed(text)
    return page


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any, dict[str, Any]]:
    """The report of two runs (seeds 1, 2), scored in this process."""
    from vbi_ros.report import write_report

    folder = tmp_path_factory.mktemp("report")
    path = write_campaign(folder, seeds="[1, 2]")
    text = path.read_text(encoding="utf-8")
    path.write_text(text[: text.index("[score]")] + THREE_METHODS, encoding="utf-8")
    campaign = load(path)
    rows = {run.key: execute_run(run).row for run in campaign.runs}
    assert all(r["status"] == "ok" for r in rows.values()), rows
    return write_report(campaign, rows, folder), campaign, rows


def check_structure(page: Page) -> None:
    board = page.tables["leaderboard"]
    head, body = board[0], board[1:]
    assert head[:2] == ["method", "car model"] and "V1 median" in head and "V2 detected" in head
    assert {(r[0], r[1]) for r in body} == {
        (m, c) for m in ("estimator", "no-cancel", "paper") for c in ("exact", "perturbed")
    }
    assert all(r[-1] == "2" for r in body)  # two runs counted in every row
    assert len(page.tables["passes"]) == 1 + 6
    (figure,) = [i for i in page.images if i.get("class") == "figure"]
    assert figure["src"].startswith("data:image/png;base64,")
    width, height = png_size(base64.b64decode(figure["src"].split(",", 1)[1]))
    assert width > 100 and height > 100


def test_the_report_holds_one_row_per_method_and_car_model(report: Any) -> None:
    path, _, rows = report
    text = path.read_text(encoding="utf-8")
    check_structure(parse(text))
    assert "http://" not in text and "https://" not in text  # nothing fetched from outside
    # the estimator's V1 median over the two runs, as the rows have it after one pass
    from sim_core.campaign.metrics import band, mode_error

    errors = []
    for row in rows.values():
        peaks = row["by_passes"]["vertical"]["exact"]["estimator"]["1"]
        found = peaks["confirmed_hz"] + peaks["tentative_hz"]
        errors.append(mode_error(found, row["modes_hz"]["vertical"][0]))
    median = band(errors)[0]
    board = parse(text).tables["leaderboard"]
    (estimator,) = [r for r in board[1:] if r[:2] == ["estimator", "exact"]]
    assert estimator[2] == f"{100 * median:.2f} %"


def test_the_false_confirmations_truth_is_the_runs_model(report: Any) -> None:
    """The report's modes of the kind start with the two the run scored."""
    from vbi_ros.report import kind_modes

    _, campaign, rows = report
    of_kind = kind_modes(campaign)
    for row in rows.values():
        assert of_kind(row, "vertical")[:2] == row["modes_hz"]["vertical"]


CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
#: Written into a copy of the report: what the browser decoded of every image.
SIZES_SCRIPT = """<script>
window.addEventListener("load", () => {
  const out = document.createElement("table");
  out.className = "decoded";
  for (const img of document.images) {
    const row = out.insertRow();
    row.insertCell().textContent = img.naturalWidth;
    row.insertCell().textContent = img.naturalHeight;
  }
  document.body.appendChild(out);
});
</script>"""


def test_the_report_renders_in_headless_chromium(report: Any, tmp_path: Path) -> None:
    browser = shutil.which("chromium")
    if browser is None:
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    path, _, _ = report
    probe = tmp_path / "probe.html"
    probe.write_text(
        path.read_text(encoding="utf-8").replace("</body>", SIZES_SCRIPT + "</body>"),
        encoding="utf-8",
    )
    env = {**os.environ, "HOME": str(tmp_path)}
    common = [browser, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(
        [*common, "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    page = parse(dom.stdout)
    check_structure(page)
    decoded = page.tables["decoded"]
    assert len(decoded) == len(page.images) >= 1
    assert all(int(w) > 0 and int(h) > 0 for w, h in decoded), decoded
