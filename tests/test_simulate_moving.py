"""``canav simulate --certificate`` with a moving target (issue 18, item 4): psi decreases in F3
at the certified gain, a forged gain is caught, tracking degrades at a hundred times less."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from canav_verify.errors import ArgumentError
from canav_verify.scenarios import load_scenario
from canav_verify.simulate import build_system
from canav_verify.simulate.control import ControlLaw
from canav_verify.simulate.movingcheck import _psi_parts, moving_check, moving_target_of
from canav_verify.simulate.run import certificate_check

ROOT = Path(__file__).resolve().parents[1]
NAME = "ref-one-robot-certified-moving"
CERT = ROOT / "certificates" / NAME / "certificate.json"


@pytest.fixture(scope="module")
def ws():
    return load_scenario(NAME)


@pytest.fixture(scope="module")
def cert():
    return json.loads(CERT.read_text())


@pytest.fixture(scope="module")
def certified(ws, cert):
    """Three mixed starts, 20 s (the target leaves its region after about 25 s)."""
    return moving_check(ws, cert, runs=3, seed=1, t_final=20.0)


def _forged(cert, upper):
    c = copy.deepcopy(cert)
    c["conditions"]["moving_target"]["laws"]["psi"]["log10_mu_min"]["upper"] = upper
    return c


def test_psi_decreases_at_the_certified_gain(certified, cert):
    d = certified.decrease
    hi = cert["conditions"]["moving_target"]["laws"]["psi"]["log10_mu_min"]["upper"]
    assert certified.certified_gain and certified.log10_mu == hi
    assert d.samples > 100 and d.intervals > 100
    assert d.max_psi_dot < 0 and d.max_reference_rate < 0
    assert d.contradictions == 0 and not certified.contradicts
    # the violation along the runs is bounded by the integrator's share (an identity of the split)
    assert 0.0 <= d.violation <= d.max_integrator_share
    # RK4's local error over dt = 0.05 s is tiny next to the scenario's metres
    assert 0.0 < d.max_local_error < 1e-3


def test_pointwise_psi_dot_matches_the_closed_form(ws):
    """One robot, no obstacle: J = (n - r_s)^2, n = ||q - x||, beta' = (R' - r)^2 - ||q||^2, so
    grad_q psi = 2 (q - x) / (n (n - r_s)) + 2 q / (kappa beta'), grad_x psi = -2 (q - x) /
    (n (n - r_s)) and, for u = -mu grad_q psi, d psi/dt = -mu ||grad_q psi||^2 + grad_x psi .
    Phi x (written here by hand, not generated)."""
    system = build_system(ws)
    kappa, mu, rs = ws.navigation.kappa, 10 ** 0.3, ws.sensing.r_s
    Rb = float(system.prepared.effective.radius) - ws.robots[0].radius
    rng = np.random.default_rng(4)
    q = rng.uniform(-12, 12, size=(40, 2))
    q = q[np.hypot(*q.T) < 17]
    x = np.tile([[4.3, -0.2]], (q.shape[0], 1))
    Phi = np.asarray(ws.target.Phi)
    n = np.linalg.norm(q - x, axis=1)
    q, x, n = q[np.abs(n - rs) > 0.8], x[np.abs(n - rs) > 0.8], n[np.abs(n - rs) > 0.8]
    beta = Rb ** 2 - np.sum(q * q, axis=1)
    a = 2 * (q - x) / (n * (n - rs))[:, None]
    gq = a + 2 * q / (kappa * beta)[:, None]
    want = -mu * np.sum(gq * gq, axis=1) + np.sum(-a * (x @ Phi.T), axis=1)
    psi_want = 2 * np.log(np.abs(n - rs)) - np.log(beta) / kappa
    psi, dot, mag, binds = _psi_parts(system, ControlLaw("psi", log10_mu=0.3), q, x)
    assert not binds.any()
    np.testing.assert_allclose(dot, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(psi, psi_want, rtol=1e-12, atol=1e-12)
    assert np.all(mag >= np.abs(dot))


def test_a_forged_gain_is_caught(ws, cert):
    """Below the witness side (log10 mu_min >= -0.631) psi increases somewhere in F3: a
    certificate claiming mu_min = 10^-1.5 is contradicted by the runs."""
    mc = moving_check(ws, _forged(cert, -1.5), runs=3, seed=1, t_final=20.0)
    assert mc.log10_mu == -1.5 and mc.contradicts
    assert mc.decrease.max_psi_dot > 0 and mc.decrease.violation > 0
    assert any("CONTRADICTION" in line for line in mc.lines())


def test_tracking_degrades_at_a_hundred_times_less(ws, cert):
    """psi's law for one robot: d (n - r_s)^2 / dt = -4 mu (n = ||q - x||, target aside), so
    from 5 m and 3 m outside the sensing ring the certified gain (4 mu ~ 4.5 m^2/s) enters
    J < delta in about 5.5 s and 2 s, and mu/100 needs hundreds of seconds."""
    mc = moving_check(ws, cert, starts=[[[-4.0, 0.0]], [[4.0, -6.0]]], t_final=30.0)
    assert mc.runs == 2
    assert mc.tracking.max < 10.0 and mc.tracking.ended_in_J_below_delta == 2
    assert mc.tracking_slower.mean > 29.0 and mc.tracking_slower.ended_in_J_below_delta == 0
    assert mc.degraded
    assert mc.tracking_slower.log10_mu == pytest.approx(mc.log10_mu - 2)


def test_no_certified_gain_is_not_simulated(ws, cert):
    """A sound side +inf (no finite certified gain) leaves nothing to cross-check."""
    mc = moving_check(ws, _forged(cert, "inf"), runs=3)
    assert not mc.certified_gain and mc.decrease is None and mc.runs == 0
    assert not mc.contradicts and mc.degraded is None
    assert json.loads(json.dumps(mc.to_dict(), allow_nan=False))["decrease"] is None
    assert "nothing to cross-check" in mc.lines()[0]


def test_certificate_check_routes_and_refuses(ws, cert):
    assert moving_target_of(cert) is not None
    static = copy.deepcopy(cert)
    static["conditions"]["moving_target"]["static"] = True
    assert moving_target_of(static) is None
    no_nav = copy.deepcopy(cert)
    del no_nav["conditions"]["navigation"]
    with pytest.raises(ArgumentError, match="kappa-scan"):
        certificate_check(ws, no_nav, runs=1, seed=0, starts="mixed", integrator="rk4",
                          law=None, kappa_scan="1,2")
    with pytest.raises(ArgumentError, match="law"):
        moving_check(ws, cert, runs=1, law="fast")
    with pytest.raises(ArgumentError, match="upper"):
        moving_check(ws, _forged(cert, "high"), runs=1)


def _canav(*args):
    return subprocess.run([sys.executable, "-m", "canav_verify.cli", *args],
                          capture_output=True, text=True, cwd=ROOT)


def _short(ws, t_final=10.0):
    d = ws.to_dict()
    d["simulation"] = {**d["simulation"], "t_final": t_final}  # [simulation] is not certified
    return d


def test_certificate_check_passes_at_the_certified_gain(ws, cert, tmp_path):
    from canav_verify.workspace import Workspace

    summary, lines, written, ok = certificate_check(
        Workspace.from_dict(_short(ws)), cert, runs=2, seed=0, starts="mixed",
        integrator="rk4", law=None, kappa_scan=None, out_dir=tmp_path)
    assert ok and summary["contradicts"] is False
    assert summary["verdict"] == "holds"  # the navigation check ran too (static target)
    m = summary["moving_target"]
    assert m["check"] == "moving-target" and m["contradicts"] is False
    assert set(m["decrease"]) >= {"violation", "max_integrator_share", "max_local_error"}
    assert json.loads(written["simulation.json"].read_text()) == json.loads(
        json.dumps(summary, default=str))
    assert any("largest violation" in line for line in lines)


def test_cli_exits_1_on_a_forged_certificate(ws, cert, tmp_path):
    wsp = tmp_path / "ws.json"
    wsp.write_text(json.dumps(_short(ws)))
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(_forged(cert, -1.5)))
    out = tmp_path / "out"
    r = _canav("simulate", str(wsp), "--certificate", str(forged), "--runs", "3", "--json",
               "--out", str(out))
    assert r.returncode == 1, r.stderr
    data = json.loads(r.stdout)
    assert data["contradicts"] is True and data["moving_target"]["contradicts"] is True
    assert json.loads((out / "simulation.json").read_text())["contradicts"] is True


@pytest.mark.slow
def test_paper_fig2_moving_certified_gain_and_tracking():
    """paper-fig2-moving: 12 mixed runs over the file's 200 s, both integrators' fixed-step
    one; psi decreases in F3 at the certified psi gain, tracking degrades at mu/100."""
    name = "paper-fig2-moving"
    c = json.loads((ROOT / "certificates" / name / "certificate.json").read_text())
    mc = moving_check(load_scenario(name), c, runs=12, seed=0)
    assert mc.certified_gain and not mc.contradicts
    assert mc.decrease.samples > 0 and mc.decrease.violation <= mc.decrease.max_integrator_share
    assert mc.degraded
    assert math.isfinite(mc.tracking.mean)


@pytest.mark.slow
def test_adaptive_integrator_agrees(ws, cert):
    mc = moving_check(ws, cert, runs=3, seed=1, t_final=20.0, integrator="adaptive")
    assert not mc.contradicts and mc.decrease.samples > 100
    assert mc.decrease.violation <= mc.decrease.max_integrator_share
    assert "rtol" in mc.integrator_error
