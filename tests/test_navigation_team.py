"""The first certified team: ref-two-robots-certified through the navigation route (slow:
its NF proof examines about 0.8 M boxes, 20-30 s on 2 cores, and certify at the file's own
bracket budgets takes a few minutes). Its NF record in format 2 is about 3.5 MB of JSON (180 MB
in format 1 for last round's 8.2 M boxes): it stays under the 20 MB that lets a team's
certificate be committed (the committed one uses the bundled bracket budgets; at the file's
200,000 boxes per bracket the brackets' trees make the whole certificate about 60 MB)."""

import json
import subprocess
import sys

import pytest


def _canav(*args):
    return subprocess.run([sys.executable, "-m", "canav_verify.cli", *args],
                          capture_output=True, text=True, timeout=3600)


@pytest.mark.slow
def test_ref_two_robots_certified_is_certified_through_nf_and_re_checks(tmp_path):
    out = tmp_path / "c"
    r = _canav("certify", "ref-two-robots-certified", "--out", str(out), "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("navigation function certified")
    cert = json.loads((out / "certificate.json").read_text())
    assert len(json.dumps(cert["proof"]["navigation"])) < 20e6
    nav = cert["conditions"]["navigation"]
    assert cert["verdict"] == "holds" and cert["route"] == "navigation"
    assert nav["verdict"] == "holds" and nav["leaf_counts"]["undecided"] == 0
    # the paper's route cannot hold for a team (T infinite, Lemma 1 unprovable)
    assert cert["conditions"]["lemma4"]["verdict"] != "holds"
    r2 = _canav("check", str(out / "certificate.json"))
    assert r2.returncode == 0 and "check passed" in r2.stdout, r2.stdout + r2.stderr
