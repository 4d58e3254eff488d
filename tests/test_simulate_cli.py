"""``canav simulate``: --law, the compact table, --certificate refusals and the navigation
cross-check's contradiction on a crafted world with a known spurious minimum."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace

CERT = "certificates/paper-fig2/certificate.json"


def run(*args):
    return subprocess.run([sys.executable, "-m", "canav_verify.cli", "simulate", *args],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def crafted(tmp_path_factory, request):
    """paper-fig2 at kappa = 1 (spurious minima behind the obstacles, found by the minima
    search of test_simulate_crosscheck) and a hand-edited certificate claiming ``holds``."""
    root = request.config.rootpath
    d = load_scenario("paper-fig2").to_dict()
    d["navigation"] = {"kappa": 1.0, "log10_mu": 3.0}
    d["simulation"]["t_final"] = 40.0
    tmp = tmp_path_factory.mktemp("crafted")
    ws_path = tmp / "crafted.json"
    ws_path.write_text(json.dumps(d))
    cert = json.loads((root / CERT).read_text())
    cert["workspace"] = Workspace.from_dict(d).to_dict()
    cert["conditions"]["navigation"].update({"verdict": "holds", "kappa": 1.0, "delta": 1.0})
    # the off-saddle gain was proved at the file's kappa = 10: not a claim about this world
    cert["conditions"]["moving_target"]["off_saddle"] = None
    cert_path = tmp / "certificate.json"
    cert_path.write_text(json.dumps(cert))
    return ws_path, cert_path, tmp


def test_contradiction_of_a_holds_verdict_exits_1(crafted):
    ws_path, cert_path, tmp = crafted
    out = tmp / "out"
    r = run(str(ws_path), "--certificate", str(cert_path), "--runs", "12", "--out", str(out))
    assert r.returncode == 1, r.stderr
    assert "CONTRADICTION" in r.stdout and "spurious local minimum" in r.stdout
    wrote = [ln.split(" ", 1)[1] for ln in r.stdout.splitlines() if ln.startswith("wrote ")]
    assert sorted(p.name for p in out.iterdir()) == sorted(p.rsplit("/", 1)[1] for p in wrote)
    data = json.loads((out / "simulation.json").read_text())
    assert data["contradicts"] and any(e["kind"] == "local-minimum" for e in data["endpoints"])
    # the same file claiming "fails" is not contradicted
    cert = json.loads(cert_path.read_text())
    cert["conditions"]["navigation"]["verdict"] = "fails"
    fails = tmp / "fails.json"
    fails.write_text(json.dumps(cert))
    assert run(str(ws_path), "--certificate", str(fails), "--runs", "12").returncode == 0


def test_certificate_of_another_workspace_is_refused_naming_fields(crafted):
    _, cert_path, _ = crafted
    r = run("paper-fig2", "--certificate", str(cert_path))
    assert r.returncode == 2 and r.stdout == ""
    assert "navigation.kappa" in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args, field", [
    (["--starts", "workspace"], "--starts"),
    (["--kappa-scan", "1,x"], "--kappa-scan"),
])
def test_certificate_options_rejected(crafted, args, field):
    ws_path, cert_path, _ = crafted
    r = run(str(ws_path), "--certificate", str(cert_path), *args)
    assert r.returncode == 2 and field in r.stderr


def test_law_choice_and_compact_table():
    r = run("paper-fig2", "--law", "bogus")
    assert r.returncode == 2 and "--law" in r.stderr
    r = run("paper-fig2", "--law", "paper", "--runs", "1")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) <= 14 and "law paper" in lines[0]
    assert any(ln.startswith("note:") and "plateau" in ln for ln in lines)
    assert not any("0000000" in ln for ln in lines)  # no 16-digit floats
