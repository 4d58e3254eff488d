"""Names are data (issue 20 item 4): hostile robot, obstacle and workspace names render in every
figure kind, the HTML and the PDF; the workspace schema refuses names over 200 characters."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import tomli_w
from test_report_support import variant

from canav_verify._input import MAX_NAME, MAX_STRING
from canav_verify.errors import WorkspaceError
from canav_verify.report import build_report, render_figures, render_report
from canav_verify.report.render import certificate_sha256, recorded_sha256
from canav_verify.report.trajectories import phi_landscape_figure
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace

LONG = "W" * (MAX_NAME - 1) + "Z"  # the longest name the schema accepts
HOSTILE = ["$\\frac{$", "<script>alert(1)</script>", LONG, "\u202eمرحبا עברית", "a$b$c\\"]


def _hostile_certificate() -> dict:
    cert = variant(3, 2, names=HOSTILE[:3])
    ws = cert["workspace"]
    ws["name"] = HOSTILE[3]
    ws["description"] = "<b>bold?</b> $x$ " * 50
    ws["obstacles"][0]["name"], ws["obstacles"][1]["name"] = HOSTILE[4], HOSTILE[0]
    return cert


def test_every_report_figure_renders_hostile_names():
    report = build_report(_hostile_certificate())
    figs = render_figures(report, dpi=30, landscape_resolution=21)
    assert {"workspace", "landscape"} <= set(figs)
    assert any(k.startswith("finding-") for k in figs)
    for key, f in figs.items():
        assert not f.error, (key, f.error)  # mathtext or layout errors are caught per figure
        assert f.png.startswith(b"\x89PNG")


def test_snr_and_trajectory_figures_render_hostile_names(tmp_path):
    from canav_verify.channel import write_channel_outputs
    from canav_verify.simulate import run_simulation

    d = load_scenario("paper-fig5").to_dict()
    d["name"] = HOSTILE[0]
    for rob, name in zip(d["robots"], HOSTILE, strict=False):
        rob["name"] = name
    for ob, name in zip(d["obstacles"], reversed(HOSTILE), strict=False):
        ob["name"] = name
    d["channel"]["grid_resolution_m"] = 2.0  # a coarse map: the names, not the map, are tested
    ws = Workspace.from_dict(d)
    paths = write_channel_outputs(ws, tmp_path / "channel", dpi=30)
    assert paths["png"].read_bytes().startswith(b"\x89PNG")
    assert "<script>" not in paths["svg"].read_text()  # text drawn as paths or escaped
    run_simulation(ws, runs=1, seed=0, out_dir=tmp_path / "sim", t_final=0.5, landscape=phi_landscape_figure)
    assert (tmp_path / "sim" / "trajectories.png").read_bytes().startswith(b"\x89PNG")


def test_html_and_pdf_with_hostile_names(tmp_path):
    """Also every text the report prints at the boundary's 10,000-character limit (fpdf2 once
    refused such a table row as "too high")."""
    pypdf = pytest.importorskip("pypdf")
    cert = _hostile_certificate()
    q = next(iter(cert["quantities"].values()))
    for key in ("region", "message", "expression", "method"):
        q[key] = key[0] * MAX_STRING
    entry = cert["conditions"]["validity"]["entries"]["test-assumption"]
    for key in ("statement", "detail", "method"):
        entry[key] = key[0] * MAX_STRING
    cert["conditions"]["lemma1"]["L"]["formula"] = "f" * MAX_STRING
    cert["findings"][-1]["kind"] = "k" * MAX_STRING
    cert["provenance"]["p" * MAX_STRING] = "v" * MAX_STRING
    paths = render_report(copy.deepcopy(cert), tmp_path, dpi=30, landscape_resolution=21)
    html = paths["html"].read_text(encoding="utf-8")
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert LONG in html and HOSTILE[3] in html
    text = "".join(p.extract_text() for p in pypdf.PdfReader(paths["pdf"]).pages)
    assert "alert(1)" in text
    sha = certificate_sha256(cert)  # both documents record the certificate they render
    assert recorded_sha256(paths["html"]) == sha == recorded_sha256(paths["pdf"])
    assert sha in html and sha in text.replace("\n", "")


@pytest.mark.parametrize("where", ["robots", "obstacles", "name"])
def test_names_over_200_characters_are_refused(where):
    d = load_scenario("ref-two-robots-one-obstacle").to_dict()
    long = "n" * (MAX_NAME + 1)
    if where == "name":
        d["name"] = long
        field = "name"
    else:
        d[where][0]["name"] = long
        field = f"{where}[0].name"
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_dict(d)
    assert str(info.value) == f"{field}: must have at most 200 characters, got 201"


def test_cli_refuses_a_10000_character_robot_name_in_one_line(tmp_path):
    d = load_scenario("ref-two-robots-one-obstacle").to_dict()
    d["robots"][0]["name"] = "r" * 10_000
    p = tmp_path / "w.toml"
    p.write_text(tomli_w.dumps(d))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "canav_verify.cli", "certify", str(p), "--out",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr == ("canav: error: robots[0].name: must have at most 200 characters, "
                        "got 10000\n")
    assert not out.exists()
