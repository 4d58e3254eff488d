"""The HTML report: parses, names every verdict and quantity, escapes markup, no network."""

from __future__ import annotations

from functools import lru_cache
from html.parser import HTMLParser

import pytest
from test_report_support import base_certificate, variant

from canav_verify.errors import ArgumentError
from canav_verify.report import build_report, render_figures, render_report, report_html

FAST = {"dpi": 40, "landscape_resolution": 31}
SCRIPT = "<script>alert(1)</script>"


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.attrs, self.text, self.errors = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs += [(tag, k, v or "") for k, v in attrs]

    def handle_data(self, data):
        self.text.append(data)


def _parse(html: str) -> _Collector:
    p = _Collector()
    p.feed(html)
    p.close()
    return p


def _html(cert, **kw) -> str:
    report = build_report(cert, **kw)
    figs = render_figures(report, png=False, dpi=FAST["dpi"],
                          landscape_resolution=FAST["landscape_resolution"])
    return report_html(report, figs)


@lru_cache(maxsize=1)
def _two_robots_html() -> str:
    return _html(variant(2, 1))


def test_html_parses_and_names_every_verdict_and_quantity():
    cert = variant(2, 1)
    html = _two_robots_html()
    p = _parse(html)
    text = " ".join(p.text)
    assert p.tags[0] == "html" and "table" in p.tags and "svg" in p.tags
    for key, cond in cert["conditions"].items():
        if cond is None:  # noise_goal exists for eq 51's receiver only (issue 17)
            continue
        assert cond["verdict"] in text, key
    for row in build_report(cert).verdict_rows:
        assert row.condition in text and row.hint in text
    for name in cert["quantities"]:
        assert name in text
    for entry in cert["conditions"]["validity"]["entries"]:
        assert entry in text
    assert "canav check FOLDER/certificate.json" in text
    with_witness = {f"fig-finding-{i}" for i, f in enumerate(cert["findings"], 1)
                    if f.get("witness")}
    assert with_witness  # the variant adds one finding with a witness
    assert {"fig-workspace", "fig-landscape", *with_witness} <= {v for t, k, v in p.attrs
                                                                 if k == "id"}


def test_markup_in_names_and_texts_is_escaped():
    cert = variant(2, 1, names=[SCRIPT, "b&<i>"])
    cert["workspace"]["name"] = SCRIPT
    cert["workspace"]["description"] = '<img src="x" onerror="alert(1)">'
    cert["findings"][-1]["text"] = "--><script>alert(2)</script><b>bold</b>"
    cert["workspace"]["obstacles"][0]["name"] = "--><script>alert(3)</script>"
    html = _html(cert)
    assert "<script" not in html.lower()
    p = _parse(html)
    assert not {"script", "img"} & set(p.tags)
    assert not [a for a in p.attrs if a[1].startswith("on")]
    text = "".join(p.text)
    assert SCRIPT in text and '<img src="x" onerror="alert(1)">' in text
    assert "&lt;script&gt;" in html and "&lt;b&gt;bold&lt;/b&gt;" in html


def test_html_is_self_contained():
    html = _two_robots_html()
    p = _parse(html)
    assert not {"script", "link", "iframe", "object", "embed"} & set(p.tags)
    for tag, key, value in p.attrs:
        if key in ("src", "href", "xlink:href", "action", "data"):
            assert not value.lower().startswith(("http:", "https:", "//", "file:")), (tag, value)
            assert value.startswith(("#", "data:image/png;base64,")), (tag, key, value[:40])
    assert "@import" not in html and "url(http" not in html.replace(" ", "")


def test_render_report_writes_both_documents_atomically(tmp_path):
    paths = render_report(base_certificate(), tmp_path / "out", **FAST)
    assert set(paths) == {"html", "pdf"}
    assert paths["html"].read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert paths["pdf"].read_bytes().startswith(b"%PDF-")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["report.html", "report.pdf"]
    only = render_report(base_certificate(), tmp_path / "html-only", formats="html", **FAST)
    assert set(only) == {"html"}


def test_bad_options_write_nothing(tmp_path):
    for kw in ({"formats": ("html", "docx")}, {"formats": ()}, {"dpi": 5},
               {"landscape_resolution": 3}):
        with pytest.raises(ArgumentError, match=next(iter(kw))):
            render_report(base_certificate(), tmp_path / "x", **kw)
    cert = base_certificate()
    cert["schema"] = "other/1"
    with pytest.raises(ArgumentError, match="certificate.schema"):
        render_report(cert, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_simulation_and_sweep_sections(tmp_path):
    from canav_verify.simulate import run_simulation
    from canav_verify.workspace import Workspace

    cert = base_certificate()
    sim = run_simulation(Workspace.from_dict(cert["workspace"]), runs=2, t_final=2.0)
    rows = [{"delta": d, "epsilon": e, "kappa": k, "T": [10.0 * d / e, "inf" if d > 0.4 else
                                                          100.0 * d / e],
             "log10_S": ["-inf" if k < 5 else -k, 1.0 - k]}
            for d in (0.25, 0.5) for e in (1.0, 2.0) for k in (4.0, 8.0)]
    html = _html(cert, simulation=sim, sweep=rows)
    p = _parse(html)
    ids = {v for t, k, v in p.attrs if k == "id"}
    assert {"simulation", "sweeps", "fig-trajectories", "fig-sweep-T", "fig-sweep-S"} <= ids
    text = " ".join(p.text)
    assert "Certified against empirical κ" in text and "κ of the simulated law" in text
