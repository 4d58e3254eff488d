"""The paper's regions: membership against a literal numpy transcription of eqs 21-26, interval
soundness of the compiled constraints, root boxes, and known answers on the symbolic model."""

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.engine import bound_inf, prove_empty
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.certificates import paper_regions as pr
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.codegen import numpy_evaluator
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec

DELTA, EPS = 6.0, 30.0  # large, so that every set of eqs 21-26 is well populated in a sample
TARGET = pr.Target((1.0, -0.5), 1.5)


@pytest.fixture(scope="module")
def model():
    spec = ModelSpec(n_robots=2, robot_radii=(1, "1.5"), obstacles=((6, 6, 2),), R="19.1",
                     r_s=3, nu=10, d=4.5)
    return build_model(spec)


def _literal_membership(m, P):
    """Eqs 21-26 transcribed set by set with numpy (independent of the SymPy Booleans)."""
    ev = numpy_evaluator(m, ["J", "beta_terms"])
    out = ev(P[:, :4], P[:, 4:])
    J, beta = out["J"], out["beta_terms"]
    keys = ev.keys["beta_terms"]
    N, B = m.N, m.spec.boundary_index
    Bp = (beta > 0) & (beta < EPS)  # eq 21, one column per pair
    q = P[:, :4].reshape(-1, 2, 2)
    apart = np.linalg.norm(q[:, 0] - q[:, 1], axis=1) >= 4.5
    Fd = (J >= 0) & (J < DELTA) & apart  # eq 22
    col = {k: i for i, k in enumerate(keys)}
    obst = [col[k] for k in keys if N <= k[1] < B]
    robo = [col[k] for k in keys if k[1] < N]
    bnd = [col[k] for k in keys if k[1] == B]
    F0 = Bp[:, obst].any(axis=1) & ~Fd  # eq 23
    F1 = Bp[:, robo].any(axis=1) & ~Fd  # eq 24
    F2 = Bp[:, bnd].any(axis=1) & ~Fd  # eq 25
    Fp = (beta >= 0).all(axis=1)  # eq 12 (effective workspace)
    dF = (beta == 0).any(axis=1)
    F3 = Fp & ~(Fd | F0 | F1 | F2 | dF)  # eq 26
    x_in = np.hypot(P[:, 4] - 1.0, P[:, 5] + 0.5) <= 1.5
    return {"F_d": Fd & x_in, "F0": F0 & x_in, "F1": F1 & x_in, "F2": F2 & x_in,
            "F3": F3 & x_in}


def test_membership_matches_a_literal_transcription(model):
    regions = {
        "F_d": pr.region_F_d(model, DELTA, TARGET),
        "F0": pr.region_F0(model, DELTA, EPS, TARGET),
        "F1": pr.region_F1(model, DELTA, EPS, TARGET),
        "F2": pr.region_F2(model, DELTA, EPS, TARGET),
        "F3": pr.region_F3(model, DELTA, EPS, TARGET),
        "F3r": pr.region_F3(model, DELTA, EPS, TARGET, form="reduced"),
    }
    rng = np.random.default_rng(0)
    # half uniform over the root box, half near the target's sweet-spot ring (F_d)
    P = rng.uniform(regions["F3"].lo, regions["F3"].hi, size=(6000, 6))
    x = rng.uniform([-0.5, -2.0], [2.5, 1.0], size=(3000, 2))
    ang = rng.uniform(0, 2 * np.pi, size=(3000, 2))
    rad = rng.uniform(2.0, 4.0, size=(3000, 2))
    ring = np.concatenate([x[:, :1] + rad[:, :1] * np.cos(ang[:, :1]),
                           x[:, 1:] + rad[:, :1] * np.sin(ang[:, :1]),
                           x[:, :1] + rad[:, 1:] * np.cos(ang[:, 1:]),
                           x[:, 1:] + rad[:, 1:] * np.sin(ang[:, 1:]), x], axis=1)
    P = np.concatenate([P, ring])
    truth = _literal_membership(model, P)
    for name, region in regions.items():
        want = truth["F3" if name == "F3r" else name]
        assert 50 < want.sum() < len(P) - 50, name  # both members and non-members sampled
        got = region.margin(P) > 0
        assert np.array_equal(got, want), name


def test_compiled_constraints_are_sound_on_boxes(model):
    printed = pr.region_F3(model, DELTA, EPS, TARGET)
    reduced = pr.region_F3(model, DELTA, EPS, TARGET, form="reduced")
    rng = np.random.default_rng(1)
    for w in (2.0, 0.3, 0.05):
        lo = rng.uniform(printed.lo, printed.hi - w, size=(400, 6))
        hi = lo + w
        yes_p, no_p = printed.classify(lo, hi)
        yes_r, no_r = reduced.classify(lo, hi)
        # the reduced form is never less decisive than the printed one (see cond_F3)
        assert np.all(yes_r[yes_p]) and np.all(no_r[no_p])
        pts = lo[:, None, :] + rng.uniform(size=(400, 30, 6)) * w
        inside = _literal_membership(model, pts.reshape(-1, 6))["F3"].reshape(400, 30)
        assert np.all(inside[yes_r]) and not np.any(inside[no_r])


def test_root_boxes_contain_the_exact_sets(model):
    r = pr.region_F3(model, DELTA, EPS, TARGET)
    assert r.names == ("q0x", "q0y", "q1x", "q1y", "xx", "xy")
    R = Fraction("19.1")
    assert Fraction(float(r.hi[0])) >= R and Fraction(float(r.lo[0])) <= -R
    assert r.lo[4] <= 1.0 - 1.5 and r.hi[5] >= -0.5 + 1.5
    e = pr.region_E(model)
    assert e.names == ("q0x", "q0y", "q1x", "q1y")
    assert e.margin(np.array([[19.0, 0, 0, 0]]))[0] > 0
    assert e.margin(np.array([[19.2, 0, 0, 0]]))[0] < 0


def test_lemma1_and_b_prime_regions(model):
    L1 = pr.region_lemma1(model, 0.5)
    close = np.array([[0.0, 0.0, 3.9, 0.0]])  # ||q0 - q1|| = 3.9 <= d - delta = 4
    far = np.array([[0.0, 0.0, 4.1, 0.0]])
    assert L1.margin(close)[0] > 0 > L1.margin(far)[0]
    Bp = pr.region_B_prime(model, (0, 2), 2.0)  # robot 0 and the obstacle at (6, 6), r = 2
    # q0 at distance 3.2 from the centre: beta'_02 = 3.2^2 - (1 + 2)^2 = 1.24 in (0, 2)
    q = np.array([[6 - (3.2 / math.sqrt(2)), 6 - (3.2 / math.sqrt(2)), -10.0, -10.0]])
    assert Bp.margin(q)[0] > 0
    q_out = np.array([[6 - (3.4 / math.sqrt(2)), 6 - (3.4 / math.sqrt(2)), -10.0, -10.0]])
    assert Bp.margin(q_out)[0] < 0  # beta' = 2.56 >= epsilon
    with pytest.raises(ArgumentError, match="key"):
        pr.region_B_prime(model, (0, 9), 2.0)


def test_target_and_x_dependence_are_validated(model):
    with pytest.raises(ArgumentError, match="radius"):
        pr.Target((0.0, 0.0), 0.0)
    with pytest.raises(ArgumentError, match="target"):
        pr.region_F_d(model, 0.5, None)
    with pytest.raises(ArgumentError, match="form"):
        pr.cond_F3(model, 0.5, 2.0, form="nice")


def test_one_robot_model_inf_grad_norm_is_two_sqrt_delta():
    """One robot, no obstacles, target fixed at (4, 0): ||grad_q J|| = 2 |n - r_s| from the
    model's engine form; its inf over {J >= delta} inside the workspace is 2 sqrt(delta)."""
    m = build_model(ModelSpec(n_robots=1, robot_radii=(1,), obstacles=(), R=20, r_s=3, nu=10,
                              d=4))
    fix = {m.x[0]: 4, m.x[1]: 0}
    delta = sp.Rational(1, 2)
    f = sp.sqrt(m.grad_q_J_norm2_engine).xreplace(fix)
    cons = sp.And(pr.cond_E(m), m.J.xreplace(fix) >= delta)
    region = Region(m.q, ([-20.0, -20.0], [20.0, 20.0]), cons, name="one robot, J >= delta")
    b = bound_inf(f, region, gap=1e-2, budget_s=60)
    assert b.status == "converged"
    assert b.lower <= math.sqrt(2) <= b.upper and b.relative_gap <= 1e-2
    assert replay(b.proof, f, region, b.lower).ok


def test_fd_meets_no_b_prime_far_from_the_target():
    """Assumption 2 of the paper on a clear case: the obstacle is far from every sweet-spot
    ring, so F_d(delta) and B'_01(eps) are disjoint; the engine proves it and the tree replays."""
    m = build_model(ModelSpec(n_robots=1, robot_radii=(1,), obstacles=((15, 0, 2),), R=20,
                              r_s=3, nu=10, d=4))
    target = pr.Target((-4.0, 0.0), 0.5)
    meet = pr.region_F_d(m, 0.5, target).with_constraint(pr.cond_B_prime(m, (0, 1), 2.0),
                                                         name="F_d & B'_01")
    e = prove_empty(meet, budget_s=60)
    assert e.empty is True
    assert replay(e.tree, None, meet).ok
