"""The control laws chosen by ``[simulation] law``: psi's gradient against finite differences,
the relation grad phi = phi (1 - w) grad psi, the workspace/CLI choice and the plateau advice."""

from __future__ import annotations

import math

import numpy as np
import pytest

from canav_verify.errors import WorkspaceError
from canav_verify.scenarios import load_scenario
from canav_verify.simulate import build_system, monte_carlo
from canav_verify.simulate.control import ControlLaw, law_velocity
from canav_verify.simulate.options import SimOptions
from canav_verify.simulate.starts import sample_starts
from canav_verify.workspace import Workspace


@pytest.fixture(scope="module")
def two():
    return build_system(load_scenario("ref-two-robots-one-obstacle"))


def _psi(system, q, x):
    out = system.aux(q, x)
    return np.log(out["J"]) - np.sum(np.log(out["beta_terms"]), axis=1) / system.kappa


def _configs(system, n=6, seed=3):
    q, _ = sample_starts(system, n, rng=np.random.default_rng(seed), kind="uniform")
    x = np.broadcast_to(system.to_model(system.workspace.target.start), (n, 2)).copy()
    return q, x


def test_psi_law_is_minus_mu_grad_psi_by_finite_differences(two):
    q, x = _configs(two)
    law = ControlLaw("psi", log10_mu=1.0)
    u, _, under, over = law_velocity(law, two.log_phi(q, x), two.kappa)
    assert not under.any() and not over.any()
    h = 1e-6
    fd = np.zeros_like(q)
    for k in range(q.shape[1]):
        e = np.zeros(q.shape[1])
        e[k] = h
        fd[:, k] = (_psi(two, q + e, x) - _psi(two, q - e, x)) / (2 * h)
    assert np.allclose(u, -10.0 * fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_the_three_laws_share_directions_with_the_paper_identity(two):
    q, x = _configs(two)
    res = two.log_phi(q, x)
    k = two.kappa
    up, lp, _, _ = law_velocity(ControlLaw("paper"), res, k)
    us, ls, _, _ = law_velocity(ControlLaw("scheduled"), res, k)
    ui, li, _, _ = law_velocity(ControlLaw("psi"), res, k)
    for u in (us, ui):
        cos = np.sum(u * up, axis=1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(up, axis=1))
        assert np.allclose(cos, 1.0, atol=1e-12)
    # grad phi = phi (1 - w) grad psi with w = J^kappa / (J^kappa + beta') (eq 27)
    out = two.aux(q, x)
    J, beta = out["J"], np.prod(out["beta_terms"], axis=1)
    phi = (J**k / (J**k + beta)) ** (1 / k)
    w = J**k / (J**k + beta)
    assert np.allclose(np.exp(lp - li), phi * (1 - w), rtol=1e-9)
    assert np.allclose(np.exp(ls - li), phi, rtol=1e-9)  # scheduled = phi * psi law


def test_law_from_the_workspace_file_and_its_validation():
    ws = load_scenario("paper-fig3")
    opts = SimOptions.from_workspace(ws)
    assert opts.law.kind == ws.simulation.law == "scheduled"
    assert opts.law.log10_mu == ws.navigation.log10_mu_value == 3.0
    assert opts.law.v_max == ws.simulation.v_max == 2.0
    paper = SimOptions.from_workspace(ws, law="paper").law
    assert paper.kind == "paper" and paper.log10_mu == ws.navigation.log10_mu_value
    assert paper.v_max is None
    d = ws.to_dict()
    d["simulation"]["law"] = "fast"
    with pytest.raises(WorkspaceError, match=r"^simulation\.law: .*'fast'") as err:
        Workspace.from_dict(d)
    assert "\n" not in str(err.value)


def test_plateau_run_says_why_and_what_to_change():
    ws = load_scenario("paper-fig2")
    res = monte_carlo(ws, runs=1, law="paper", t_final=2.0, store=False)
    run = res.runs[0]
    assert run.stuck and run.stuck_kind == "plateau"
    advice = " ".join(res.advice())
    assert "plateau" in advice and 'law = "psi"' in advice and "mu" in advice
    # the psi law leaves the same start (same direction, no plateau)
    moved = monte_carlo(ws, runs=1, law="psi", t_final=2.0, store=False).runs[0]
    assert not moved.stuck
    assert math.dist(moved.final_q[0], moved.q0[0]) > 1.0
