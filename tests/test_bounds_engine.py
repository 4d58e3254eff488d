"""Branch and bound on expressions built by hand: known answers, containment, determinism."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canav_verify.bounds.engine import bound_inf, bound_sup, prove_empty
from canav_verify.bounds.proof import OUTSIDE
from canav_verify.bounds.region import Region
from canav_verify.bounds.witness import search_witness
from canav_verify.errors import ArgumentError

x, y = sp.symbols("x y", real=True)
SQ = Region((x, y), ([0.0, 0.0], [1.0, 1.0]), name="unit-square")
HALF = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), x + y >= 1, name="half-plane")


def _grid(region, n=201):
    g = [np.linspace(a, b, n) for a, b in zip(region.lo, region.hi, strict=True)]
    return np.stack([m.ravel() for m in np.meshgrid(*g, indexing="ij")], axis=1)


def test_sup_of_polynomial_over_box_known_answer():
    # sup x (1 - x) y over [0,1]^2 = 1/4 at (1/2, 1)
    b = bound_sup(x * (1 - x) * y, SQ, gap=1e-4, budget_s=30)
    assert b.status == "converged" and b.kind == "sup" and b.region == "unit-square"
    assert b.lower <= 0.25 <= b.upper
    assert b.relative_gap <= 1e-4
    assert b.witness["x"] == pytest.approx(0.5, abs=1e-2)
    assert b.witness["y"] == pytest.approx(1.0, abs=1e-6)
    assert b.boxes > 1 and b.proof.n_leaves == b.proof.n_splits + 1


def test_inf_under_a_constraint_known_answer():
    # inf x^2 + y^2 over {x + y >= 1} in [-2,2]^2 = 1/2 at (1/2, 1/2)
    b = bound_inf(x**2 + y**2, HALF, gap=1e-4, budget_s=30)
    assert b.status == "converged"
    assert b.lower <= 0.5 <= b.upper
    assert b.relative_gap <= 1e-4
    assert b.witness["x"] + b.witness["y"] >= 1  # the witness is feasible
    assert np.any(b.proof.leaf_codes == OUTSIDE)  # the constraint pruned boxes


def _one_robot(delta=sp.Rational(1, 2), r_s=3, R=20, r0=1, target=(4, 0)):
    """One robot, no obstacles, target fixed: J = (n - r_s)^2, ||grad_q J|| = 2 |n - r_s|."""
    qx, qy = sp.symbols("q0x q0y", real=True)
    n = sp.sqrt((qx - target[0]) ** 2 + (qy - target[1]) ** 2)
    J = (n - r_s) ** 2
    grad_norm = sp.sqrt(4 * (n - r_s) ** 2)
    region = Region((qx, qy), ([-(R - r0)] * 2, [R - r0] * 2),
                    sp.And(J >= delta, qx**2 + qy**2 <= (R - r0) ** 2), name="one-robot")
    return grad_norm, region


def test_one_robot_inf_grad_norm_is_two_sqrt_delta():
    f, region = _one_robot()
    b = bound_inf(f, region, gap=1e-2, budget_s=30)
    truth = 2 * math.sqrt(0.5)
    assert b.status == "converged" and b.relative_gap <= 1e-2
    assert b.lower <= truth <= b.upper
    assert b.upper == pytest.approx(truth, rel=1e-6)  # the witness sits on J = delta


def test_empty_region_is_proved_empty():
    empty = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), sp.And(x + y >= 1, x**2 + y**2 < 0.4),
                   name="empty")
    b = bound_inf(x**2 + y**2, empty, budget_s=30)
    assert b.status == "empty-region" and b.lower == b.upper == math.inf
    assert b.witness is None and np.all(b.proof.leaf_codes == OUTSIDE)
    s = bound_sup(x, empty, budget_s=30)
    assert s.status == "empty-region" and s.lower == s.upper == -math.inf
    e = prove_empty(empty)
    assert e.empty is True and e.tree.kind == "empty"
    assert np.all(e.tree.leaf_codes == OUTSIDE)
    found = prove_empty(HALF)
    assert found.empty is False
    assert found.witness["x"] + found.witness["y"] >= 1


def test_thin_nonempty_region_gets_a_witness():
    # a band of width 2e-6 around the circle of radius 1: nonempty, hard to hit by sampling
    band = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]),
                  sp.And(x**2 + y**2 >= 1, x**2 + y**2 <= 1 + 2e-6), name="band")
    e = prove_empty(band, budget_s=30, n_samples=16)
    assert e.empty is False
    r2 = e.witness["x"] ** 2 + e.witness["y"] ** 2
    assert 1 <= r2 <= 1 + 2e-6


def test_determinism_same_seed_same_bracket_and_tree():
    f, region = _one_robot()
    a = bound_inf(f, region, gap=1e-3, max_boxes=20_000, budget_s=60, seed=3)
    b = bound_inf(f, region, gap=1e-3, max_boxes=20_000, budget_s=60, seed=3)
    for field in ("lower", "upper", "witness", "boxes", "status"):
        assert getattr(a, field) == getattr(b, field)
    assert a.proof == b.proof
    assert a.proof.to_dict() == b.proof.to_dict()


def test_budget_stop_keeps_a_sound_bracket():
    b = bound_sup(x * (1 - x) * y, SQ, gap=1e-12, max_boxes=200, budget_s=30)
    assert b.status == "budget" and "box budget" in b.message
    assert b.lower <= 0.25 <= b.upper
    full = bound_sup(x * (1 - x) * y, SQ, gap=1e-12, max_open=8, budget_s=30)
    assert full.status == "budget" and "open list" in full.message
    assert full.lower <= 0.25 <= full.upper


def test_unbounded_enclosure_gives_infinite_sound_side():
    # 1 / x on [-1, 1] minus nothing: the sup is +inf, never a guess
    r = Region((x,), ([-1.0], [1.0]), name="line")
    b = bound_sup(1 / x, r, max_boxes=2_000, budget_s=30)
    assert b.upper == math.inf and b.status == "budget"
    assert b.to_dict()["upper"] == "inf"


def test_progress_is_reported():
    calls = []
    bound_sup(x * (1 - x) * y, SQ, gap=1e-4, budget_s=30,
              progress=lambda *a: calls.append(a))
    assert calls
    boxes, lower, upper, seconds = calls[-1]
    assert lower <= upper and boxes > 0 and seconds >= 0


@pytest.mark.parametrize("kw, name", [
    (dict(budget_s=0), "budget_s"), (dict(budget_s=math.inf), "budget_s"),
    (dict(gap=-1.0), "gap"), (dict(max_boxes=0), "max_boxes"), (dict(seed=-1), "seed"),
    (dict(progress=3), "progress"), (dict(batch=0), "batch"),
])
def test_arguments_are_validated(kw, name):
    with pytest.raises(ArgumentError, match=name):
        bound_sup(x, SQ, **kw)


def test_foreign_symbols_are_rejected():
    z = sp.Symbol("z")
    with pytest.raises(ArgumentError, match="f: symbols"):
        bound_sup(x + z, SQ)
    with pytest.raises(ArgumentError, match="constraint"):
        Region((x,), ([0.0], [1.0]), z > 0)
    with pytest.raises(ArgumentError, match="root"):
        Region((x, y), ([0.0, 1.0], [1.0, 0.0]))


_coef = st.integers(-3, 3)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_coef, min_size=6, max_size=6), st.floats(-2, 1), st.floats(0.25, 2),
       st.booleans(), st.sampled_from(["sup", "inf"]))
def test_brackets_contain_dense_sample_and_witness_extremes(c, a, w, constrained, kind):
    f = (c[0] * x**3 + c[1] * x * y**2 + c[2] * x * y + c[3] * y**2 + c[4] * x + c[5])
    cons = (x - a) ** 2 + (y - a) ** 2 <= (0.8 * w) ** 2 if constrained else sp.true
    region = Region((x, y), ([a - w, a - w], [a + w, a + w]), cons, name="poly")
    bound = bound_sup if kind == "sup" else bound_inf
    b = bound(f, region, gap=1e-3, max_boxes=40_000, budget_s=30, n_samples=256)
    P = _grid(region)
    keep = region.margin(P) > 1e-9
    vals = sp.lambdify((x, y), f, "numpy")(P[keep, 0], P[keep, 1]) + 0 * P[keep, 0]
    ws = search_witness(f, region, sense="max" if kind == "sup" else "min", n_samples=256)
    tol = 1e-9 * (1 + np.abs(vals).max())
    if kind == "sup":
        assert vals.max() <= b.upper + tol and ws.value <= b.upper
    else:
        assert vals.min() >= b.lower - tol and ws.value >= b.lower
    assert b.lower <= b.upper
    # the witness side is attained at a feasible witness
    wv = float(f.subs({x: b.witness["x"], y: b.witness["y"]}))
    assert region.feasible(np.array([[b.witness["x"], b.witness["y"]]]))[0]
    assert (b.lower <= wv) if kind == "sup" else (wv <= b.upper)
