"""The committed reports are current: the HTML regenerates byte for byte from the committed
certificate. Regenerate with ``python -m canav_verify.report.bundled``."""

from __future__ import annotations

from pathlib import Path

import pytest

from canav_verify.certificates.bundled import bundled_names

ROOT = Path(__file__).resolve().parents[1]


# paper-fig4's report simulates eq 51's runs and its noise-variance grid (~25-35 s), and
# paper-fig2-moving's its kappa = 1500 runs with the moving-target checks (~15-18 s): slow; the
# other reports (paper-fig2 among them, the same world) are the fast representatives
SLOW_REPORTS = {"paper-fig4", "paper-fig2-moving"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_REPORTS
                                  else n for n in bundled_names()])
def test_committed_html_report_is_current(name, tmp_path):
    from canav_verify.report.bundled import regenerate_reports

    committed = ROOT / "reports" / name / "report.html"
    assert committed.exists(), "regenerate with: python -m canav_verify.report.bundled"
    assert (ROOT / "reports" / name / "report.pdf").exists()
    regenerate_reports(ROOT / "certificates", tmp_path, [name], formats=("html",),
                       echo=lambda *a: None)
    fresh = (tmp_path / name / "report.html").read_text(encoding="utf-8")
    assert fresh == committed.read_text(encoding="utf-8"), (
        "stale report; regenerate with: python -m canav_verify.report.bundled")
