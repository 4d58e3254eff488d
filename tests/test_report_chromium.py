"""Every committed HTML report, laid out by a real browser (issue 19's acceptance).

Headless Chromium (Debian's ``chromium``: ``apt-get install chromium``; ``.ci/run`` installs it)
loads a copy of each ``reports/*/report.html`` with a measuring script appended (the reports
themselves carry no script), at 1400 and 800 px, and the test asserts: no horizontal overflow,
every figure drawn with a non-zero size, and the summary table is the document's first table.
Skipped, with the reason, where no Chromium is installed. About 2 s per page load: slow.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPORTS = Path(__file__).resolve().parents[1] / "reports"
BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome")
                if shutil.which(b)), None)
WIDTHS = (1400, 800)

MEASURE = """<script>
window.addEventListener("load", function () {
  var d = document.documentElement;
  var figs = [].map.call(document.querySelectorAll("figure svg"), function (e) {
    var r = e.getBoundingClientRect(); return [e.parentNode.id, r.width, r.height]; });
  var t = document.querySelector("table"), s = t ? t.closest("section") : null;
  var out = {scrollWidth: d.scrollWidth, clientWidth: d.clientWidth, figures: figs,
             figureCount: document.querySelectorAll("figure").length,
             firstTableSection: s ? s.id : null};
  var pre = document.createElement("pre"); pre.id = "canav-measure";
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
});
</script>"""

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(BROWSER is None, reason="no chromium installed (Debian: "
                                 "apt-get install chromium); .ci/run installs it")]


def _measure(page: Path, width: int) -> dict:
    out = subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         f"--window-size={width},1000", "--virtual-time-budget=10000", "--dump-dom",
         page.as_uri()], capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="canav-measure">([^<]*)</pre>', out.stdout)
    assert m, f"{BROWSER} produced no measurement: {out.stderr[-500:]}"
    return json.loads(m.group(1).replace("&quot;", '"'))


@pytest.mark.parametrize("name", sorted(p.name for p in REPORTS.iterdir()
                                        if (p / "report.html").exists()))
def test_committed_report_lays_out_in_chromium(name, tmp_path):
    page = tmp_path / "report.html"
    text = (REPORTS / name / "report.html").read_text(encoding="utf-8")
    page.write_text(text.replace("</body>", MEASURE + "</body>"), encoding="utf-8")
    for width in WIDTHS:
        m = _measure(page, width)
        assert m["scrollWidth"] <= m["clientWidth"], (width, "horizontal overflow", m)
        assert m["figureCount"] == len(m["figures"]) > 0
        for key, w, h in m["figures"]:
            assert w > 0 and h > 0, (width, key, w, h)
        assert m["firstTableSection"] == "summary", (width, m["firstTableSection"])
