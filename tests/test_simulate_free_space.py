"""No integrator steps out of F' under any law: starts within 1e-3 m of each boundary kind.

paper-fig5 has all four kinds: the workspace disc R', real obstacles, the channel's thin virtual
discs (radius ~0.71 m) and a teammate. The paper's law with mu = 10^3 has huge speeds there.
"""

from __future__ import annotations

import numpy as np
import pytest

from canav_verify.scenarios import load_scenario
from canav_verify.simulate import build_system, monte_carlo
from canav_verify.simulate.control import ControlLaw

GAP = 5e-4  # clearance of the start (m), within 1e-3 m of the boundary


@pytest.fixture(scope="module")
def fig5():
    return build_system(load_scenario("paper-fig5"))


def _discs(system):
    C, rho = system._obstacle_discs
    virtual = [getattr(o, "is_virtual", False) for o in system.prepared.effective.obstacles]
    return C, rho, np.array(virtual)


def _inner_virtual(system):
    """The virtual disc farthest inside R' (both sides of it are reachable)."""
    C, _, virtual = _discs(system)
    idx = np.nonzero(virtual)[0]
    return int(idx[np.argmin(np.linalg.norm(C[idx], axis=1))])


def _start(system, kind):
    """Model-frame configuration with robot 0 at clearance GAP from a boundary of ``kind``."""
    C, rho, virtual = _discs(system)
    r = system._robot_radii
    R = float(system.prepared.effective.radius)
    x = system.to_model(system.workspace.target.start)
    q = np.zeros((2, 2))
    if kind == "obstacle":
        m = int(np.nonzero(~virtual)[0][0])
        u = (C[m] - x) / np.linalg.norm(C[m] - x)  # behind the disc, seen from the target
        q[0] = C[m] + (rho[m] + r[0] + GAP) * u
    elif kind == "virtual":  # beside the disc along the boundary (it lies near R')
        m = _inner_virtual(system)
        n = C[m] / np.linalg.norm(C[m])
        q[0] = C[m] + (rho[m] + r[0] + GAP) * np.array([-n[1], n[0]])
    elif kind == "boundary":
        u = -x / np.linalg.norm(x)
        q[0] = (R - r[0] - GAP) * u
    q[1] = x + [system.workspace.sensing.r_s, 0.0]  # the teammate on its ring, out of the way
    if kind == "teammate":
        q[0], q[1] = [0.0, 0.0], [0.0, r[0] + r[1] + GAP]
    beta = system.aux(q.reshape(1, -1), x[None])["beta_terms"][0]
    assert np.all(beta > 0), kind
    assert np.min(system.clearance(beta[None])) == pytest.approx(GAP, rel=1e-3)
    return q.reshape(1, -1)


def _chords_clear(system, traj_q):
    """Independent re-check of every stored step's chord, and its clearance."""
    q = system.to_model(traj_q[0]).reshape(traj_q.shape[1], -1)
    q = q[np.all(np.isfinite(q), axis=1)]
    return bool(np.all(system.chord_clear(q[:-1], q[1:])))


def test_chord_check_refuses_jumps_across_thin_discs_and_teammates(fig5):
    C, rho, virtual = _discs(fig5)
    r = fig5._robot_radii
    m = _inner_virtual(fig5)
    s = rho[m] + r[0]
    far = np.array([0.0, 10.0])
    n = C[m] / np.linalg.norm(C[m])
    t = np.array([-n[1], n[0]])  # along the boundary: both sides of the disc lie in F'
    a = np.concatenate([C[m] - (s + 0.1) * t, far])[None]
    b = np.concatenate([C[m] + (s + 0.1) * t, far])[None]
    beside = np.concatenate([C[m] + (s + 0.6) * t, far])[None]
    assert fig5.chord_clear(a, a + 1e-3)[0]
    assert not fig5.chord_clear(a, b)[0]          # both ends in F', the chord crosses the disc
    assert fig5.chord_clear(b, beside)[0]
    p, d = np.array([0.0, 0.0]), r[0] + r[1] + 0.5
    before = np.concatenate([p, p + [d, 0.0]])[None]
    swapped = np.concatenate([p + [d, 0.0], p])[None]  # the robots pass through each other
    assert not fig5.chord_clear(before, swapped)[0]


LAWS = [ControlLaw("paper", log10_mu=3.0),
        pytest.param(ControlLaw("scheduled", log10_mu=3.0), marks=pytest.mark.slow),
        pytest.param(ControlLaw("psi", log10_mu=3.0), marks=pytest.mark.slow)]
KINDS = ["boundary", "obstacle", "virtual", "teammate"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("law", LAWS, ids=["paper", "scheduled", "psi"])
def test_rk4_never_leaves_free_space_from_starts_near_boundaries(fig5, kind, law):
    q0 = _start(fig5, kind)
    res = monte_carlo(fig5, starts=fig5.from_model(q0.reshape(1, -1, 2)), law=law,
                      t_final=0.3, store=True, store_every=1)
    run = res.runs[0]
    assert run.outcome in ("completed", "integration-failed"), run.messages
    assert min(run.min_clearance.values()) > 0
    assert _chords_clear(fig5, res.trajectories["q"])


@pytest.mark.parametrize("kind", [pytest.param(k, marks=pytest.mark.slow) if k != "virtual"
                                  else k for k in KINDS])
def test_adaptive_never_leaves_free_space_from_starts_near_boundaries(fig5, kind):
    q0 = _start(fig5, kind)
    res = monte_carlo(fig5, starts=fig5.from_model(q0.reshape(1, -1, 2)), law=ControlLaw("paper", log10_mu=3.0),
                      t_final=0.2, integrator="adaptive", store=True, store_every=1)
    run = res.runs[0]
    assert run.outcome in ("completed", "integration-failed"), run.messages
    assert min(run.min_clearance.values()) > 0
    assert _chords_clear(fig5, res.trajectories["q"])


def test_fig5_mixed_seed5_case_has_no_collision(fig5):
    # the case: 2 of 20 runs "collided" in the first step (a 14 m jump into an
    # obstacle, a teammate crossed) under the paper's law
    res = monte_carlo(fig5, runs=20, starts="mixed", seed=5, law=ControlLaw("paper", log10_mu=3.0), t_final=0.5,
                      store=False)
    assert res.n_collisions == 0
    assert all(min(r.min_clearance.values()) > 0 for r in res.runs)
