"""The PDF report: its extracted text holds the verdict table and the re-check command."""

from __future__ import annotations

import io
import re

import pypdf
from test_report_support import variant

from canav_verify.report import build_report, render_figures, report_pdf


def _text(pdf_bytes: bytes) -> str:
    reader = pypdf.PdfReader(io.BytesIO(pdf_bytes))
    return "\n".join(page.extract_text() for page in reader.pages)


def test_pdf_text_holds_the_verdict_table():
    cert = variant(2, 1)
    report = build_report(cert)
    figs = render_figures(report, svg=False, dpi=40, landscape_resolution=31)
    pdf = report_pdf(report, figs)
    assert pdf.startswith(b"%PDF-")
    text = _text(pdf)
    flat = re.sub(r"\s+", " ", text)
    assert "Summary verdicts" in flat and "what would make it hold" in flat
    for row in report.verdict_rows:
        assert row.condition in flat
        assert row.verdict.upper() in flat
        assert f"{row.gain_label} = {row.gain}" in flat
    summary = flat[flat.index("Summary verdicts"):flat.index("2. Workspace")]
    # the verdicts appear in the table in the order of the conditions
    pos = [summary.index(row.condition) for row in report.verdict_rows]
    assert pos == sorted(pos)
    for name in cert["quantities"]:
        assert name in flat.replace(" ", "") or name in text.replace("\n", "")
    assert "canav check FOLDER/certificate.json" in flat
    assert "Finding 1" in flat


def test_pdf_is_reproducible_with_source_date_epoch(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    report = build_report(variant(1, 0, with_findings=False))
    figs = render_figures(report, svg=False, dpi=30, landscape_resolution=21)
    assert report_pdf(report, figs) == report_pdf(report, figs)
