"""A report a researcher can read and cite (issue 19 item 3, issue 20 item 1, issue 14 item 6).

Built from the committed certificates (validated, not re-certified) and laid out without
figures, so each test takes about a second: proved impossibilities stated and linked to their
findings, never-negative sides clamped with the clamp recorded, skipped quantities, the
workspace's names, the geometry table, unchecked metadata marked, provenance, PDF outline.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import pytest

from canav_verify._input import provenance_extras
from canav_verify.checker import UNCHECKED
from canav_verify.report import build_report, report_html, report_pdf
from canav_verify.report.contents import NONNEGATIVE, QUANTITY_CONDITION, status_text
from canav_verify.report.critical_points import critical_positions, plot_critical_points
from canav_verify.report.figureset import _svg, figure_specs

ROOT = Path(__file__).resolve().parents[1] / "certificates"
FORBIDDEN = ("[inf, inf]", "[-inf, -inf]", "≥ -inf", "T ≥ inf", "≥ inf (", "μ > inf")
SUBNORMAL = re.compile(r"\d(?:\.\d+)?e-3(?:0[89]|[1-9]\d)\b")  # |v| < 1e-307


def _cert(name: str) -> dict:
    return json.loads((ROOT / name / "certificate.json").read_text(encoding="utf-8"))


def _text(doc: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", " ", doc))


@pytest.fixture(scope="module")
def fig3():
    return build_report(_cert("paper-fig3"))


def test_a_proved_impossibility_is_stated_and_linked_to_its_finding(fig3):
    rows = {r.key: r for r in fig3.verdict_rows}
    unmeetable = [f for f in fig3.findings if f.kind == "condition-unmeetable"]
    assert unmeetable, "paper-fig3 proves inf ||grad J|| = 0 on F3 (the collinear point)"
    k = unmeetable[0].index
    for key in ("lemma4", "lemma6"):  # T = +inf is proved, so S = 0 is too
        assert rows[key].verdict_label == "impossible"
        assert (k, "condition-unmeetable") in rows[key].findings
        assert f"finding {k}" in rows[key].hint
    assert rows["lemma4"].bracket_text == "T = +∞ (proved)"
    doc = report_html(fig3, {})
    assert f'href="#finding-{k}"' in doc and f'id="finding-{k}"' in doc
    assert 'class="verdict impossible' in doc


@pytest.mark.parametrize("name", sorted(p.name for p in ROOT.iterdir()
                                        if (p / "certificate.json").exists()))
def test_no_nonsense_number_in_any_committed_certificate_report(name):
    text = _text(report_html(build_report(_cert(name)), {}))
    for s in FORBIDDEN:
        assert s not in text, s
    assert not SUBNORMAL.search(text), SUBNORMAL.search(text).group(0)


def test_never_negative_sides_are_clamped_at_zero_and_say_so(fig3):
    cert = _cert("paper-fig3")
    rows = {q.name: q for q in fig3.quantities}
    negative = [n for n in NONNEGATIVE if n in cert["quantities"]
                and float(cert["quantities"][n]["lower"]) < 0]
    assert negative, "paper-fig3 records outward-rounded negative sides (e.g. -1e-323)"
    for n in negative:
        assert rows[n].lower == 0.0 and "clamped at 0" in rows[n].clamp
    untouched = [q for q in fig3.quantities if q.name not in NONNEGATIVE]
    assert any(q.lower < 0 for q in untouched)  # eps_ij may be negative: never clamped
    assert all(not q.clamp for q in untouched)


def test_skipped_quantities_say_why(fig3):
    skipped = [q for q in fig3.quantities if q.name.startswith("inf_eps_ij:") and q.boxes <= 1]
    assert skipped and all(q.status_label.startswith("skipped (") for q in skipped)
    assert status_text("time cap", 5) == "time cap"  # the newer vocabulary as it is
    assert status_text("empty-region", 0) == "empty region"
    assert status_text("skipped", 1, message="witness below epsilon") == \
        "skipped (witness below epsilon)"


def test_one_naming_from_the_workspace_file(fig3):
    ws = _cert("paper-fig3")["workspace"]
    robots = [r["name"] for r in ws["robots"]]
    text = _text(report_html(fig3, {}))
    for key in ("robot0", "obstacle1"):  # only as the geometry table's certificate keys
        assert text.count(key) == text.count(f"certificate key {key}")
    assert all(f.text.count("robot0") == 0 for f in fig3.findings)
    assert any(robots[0] in f.text for f in fig3.findings)
    assert {q.display_name for q in fig3.quantities} >= {f"inf_eps_ij:{robots[0]}-building-north"}


def test_geometry_table_lists_every_disc_virtual_or_not():
    cert = _cert("paper-fig5")
    r = build_report(cert)
    rows = {g.name: g for g in r.geometry}
    for o in cert["effective_workspace"]["obstacles"]:
        g = rows[o["name"]]
        assert ("virtual" in g.note) == (o["source"] != "real")
    assert {rob["name"] for rob in cert["workspace"]["robots"]} <= set(rows)
    assert any(g.what == "base station" for g in r.geometry)
    assert dict(r.channel)["receiver"] == cert["workspace"]["channel"]["receiver"]


def test_every_finding_belongs_to_a_condition():
    for p in ROOT.iterdir():
        if (p / "certificate.json").exists():
            r = build_report(_cert(p.name))
            assert all(f.condition for f in r.findings), p.name
    assert set(QUANTITY_CONDITION.values()) <= {c.key for c in r.conditions}


def test_static_target_says_lemma6_holds_trivially():
    r = build_report(_cert("ref-one-robot-certified"))
    row = next(v for v in r.verdict_rows if v.key == "lemma6")
    assert row.hint.startswith("static target (Φ = 0): Lemma 6 holds trivially")
    assert "static" in r.verdict_text


def test_moving_target_shows_the_three_laws_side_by_side():
    r = build_report(_cert("ref-one-robot-certified-moving"))
    table = r.condition("moving_target").table
    assert [row[0].split()[0] for row in table[1:]] == ["paper", "scheduled", "psi"]
    assert build_report(_cert("ref-one-robot-certified")).condition("moving_target").table == ()


def test_unchecked_metadata_is_marked_and_covers_the_checker_list(fig3):
    assert set(UNCHECKED) <= set(fig3.unchecked)
    assert fig3.is_unchecked("provenance") and fig3.is_unchecked("quantities.*.boxes")
    assert not fig3.is_unchecked("quantities.*.lower")
    doc = report_html(fig3, {})
    assert doc.count('class="unchecked"') >= 5


def test_provenance_extras_and_their_report_rows(tmp_path):
    f = tmp_path / "w.toml"
    f.write_bytes(b"name = 'x'\n")
    a, b = provenance_extras(f), provenance_extras(b"name = 'x'\n")
    assert a["workspace_sha256"] == b["workspace_sha256"] and len(a["workspace_sha256"]) == 64
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", a["created_utc"])
    cert = _cert("ref-one-robot-empty")
    cert["provenance"].update(b, unchecked=list(UNCHECKED))
    r = build_report(cert)
    items = dict(r.provenance.items)
    assert items["created_utc"] == b["created_utc"]
    assert items["workspace_sha256"] == b["workspace_sha256"]
    assert "git_dirty" in items or b["git_dirty"] is None


def test_pdf_has_an_outline_internal_links_and_tags(fig3):
    pypdf = pytest.importorskip("pypdf")
    import io

    from PIL import Image

    from canav_verify.report.figureset import RenderedFigure

    buf = io.BytesIO()
    Image.new("RGB", (40, 40), "white").save(buf, format="PNG")
    figs = {"workspace": RenderedFigure("workspace", "workspace", "a caption", png=buf.getvalue())}
    reader = pypdf.PdfReader(io.BytesIO(report_pdf(fig3, figs)))
    titles = [o.title for o in reader.outline if not isinstance(o, list)]
    assert titles[:2] == ["1. Summary verdicts", "2. Workspace"]
    links = [a for page in reader.pages for a in page.get("/Annots") or ()
             if a.get_object().get("/Subtype") == "/Link"]
    assert links  # summary -> findings, conditions -> findings
    assert "/StructTreeRoot" in reader.trailer["/Root"] or "/MarkInfo" in reader.trailer["/Root"]


def test_svg_figures_have_an_escaped_title_and_desc():
    from matplotlib.figure import Figure

    svg = _svg(Figure(figsize=(1, 1)), "Figure: <b>&", "a caption with \"quotes\"")
    head = svg[:svg.index(">", svg.index("<svg")) + 1]
    assert 'role="img"' in head and 'aria-label="Figure: &lt;b&gt;&amp;"' in head
    assert "<title>Figure: &lt;b&gt;&amp;</title>" in svg
    assert "<desc>a caption with &quot;quotes&quot;</desc>" in svg


def test_critical_points_figure_by_morse_index(fig3):
    nav = fig3.certificate.conditions.navigation
    xs = critical_positions(nav)
    assert 1 <= len(xs) <= 3
    fig = plot_critical_points(fig3.scene, nav)
    assert len(fig.axes) == len(xs)
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    indices = {min(cp["index"], 2) for cp in nav.critical_points
               if (round(cp["x"][0], 9), round(cp["x"][1], 9)) in xs}
    assert {"index 1: saddle"} <= labels if 1 in indices else True
    assert ("undecided boxes (each robot's range)" in labels) == bool(nav.undecided_boxes)
    none = build_report(_cert("ref-one-robot-certified"))
    assert plot_critical_points(none.scene, none.certificate.conditions.navigation) is None


def test_certify_records_the_provenance_extras_and_the_unchecked_list():
    from test_report_support import base_certificate

    p = base_certificate()["provenance"]
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", p["created_utc"])
    assert "git_dirty" in p and "workspace_sha256" in p
    assert p["unchecked"] == list(UNCHECKED)


def test_the_check_summary_says_what_was_verified():
    from canav_verify.checker import CheckItem, CheckReport
    from canav_verify.cli import _verified_summary

    rep = CheckReport((CheckItem("schema", True), CheckItem("sup_J:sound-side", True,
                                                             "1200 leaves re-proved in arb"),
                       CheckItem("sup_J:witness", True), CheckItem("lemma4:T_eq32", True),
                       CheckItem("lemma4:verdict", True),
                       CheckItem("navigation:proof", True, "30 leaves re-proved"),
                       CheckItem("findings", True, "2 finding(s) re-derived")), 1.0)
    s = _verified_summary(rep)
    assert s.startswith("verified: 2 proof trees (1,230 leaves), 1 witnesses, 1 recorded "
                        "numbers, 1 verdicts, 2 finding(s) re-derived")
    assert all(u in s for u in UNCHECKED)


def test_the_noise_receiver_report_draws_sigma2_with_the_trajectories():
    """issue 17: eq 51's report has the noise-variance figure; a packet-dropping one has not."""
    keys = {f.key for f in figure_specs(build_report(_cert("paper-fig4")))}
    assert {"noise-variance", "trajectories"} <= keys
    assert "noise-variance" not in {f.key for f in figure_specs(build_report(_cert("paper-fig3")))}
