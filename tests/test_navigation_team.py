"""The first certified team: ref-two-robots-certified through the navigation route (slow:
its NF proof examines about 8.2 M boxes, a few minutes on 2 cores). Its record in format 2 is
about 7 MB of JSON (180 MB in format 1): the certificate stays under the 20 MB that lets it be
committed."""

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
    assert (out / "certificate.json").stat().st_size < 20e6
    cert = json.loads((out / "certificate.json").read_text())
    nav = cert["conditions"]["navigation"]
    assert cert["verdict"] == "holds" and cert["route"] == "navigation"
    assert nav["verdict"] == "holds" and nav["leaf_counts"]["undecided"] == 0
    # the paper's route cannot hold for a team (T infinite, Lemma 1 unprovable)
    assert cert["conditions"]["lemma4"]["verdict"] != "holds"
    r2 = _canav("check", str(out / "certificate.json"))
    assert r2.returncode == 0 and "check passed" in r2.stdout, r2.stdout + r2.stderr
