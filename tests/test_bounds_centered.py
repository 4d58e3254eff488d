"""Mean-value enclosures, Lagrangian relaxation, the smear rule and the target-relative frame."""

import json
import math

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.bounds.centered import (
    centered_evaluator,
    centered_parts,
    choose_multipliers,
    conjuncts,
    relaxed_forms,
)
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.frames import relative_to_target
from canav_verify.bounds.proof import ProofTree
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec

x, y = sp.symbols("x y", real=True)
HALF = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), x + y >= 1, name="half-plane")
F_INF = x**2 + y**2  # inf over HALF = 1/2 at (1/2, 1/2), on the constraint's boundary


@pytest.fixture(scope="module")
def two_robots():
    m = build_model(ModelSpec(n_robots=2, robot_radii=(1, 1), obstacles=(), R=10, r_s=3, nu=10,
                              d=4))
    return m, sp.sqrt(m.grad_q_J_norm2_engine)


def _random_boxes(rng, lo, hi, n, max_w):
    a = rng.uniform(lo, hi, size=(n, len(lo)))
    w = rng.uniform(0, max_w, size=(n, len(lo))) * rng.random((n, 1))
    return a, np.minimum(a + w, hi)


def test_centered_parts_splits_a_norm():
    p = centered_parts(sp.sqrt(x**2 + y**2), (x, y))
    assert p.outer == "sqrt" and p.inner == x**2 + y**2 and p.gradient == (2 * x, 2 * y)
    q = centered_parts(x * y, (x, y))
    assert q.outer is None and q.gradient == (y, x)


def test_centered_enclosure_contains_sampled_values(two_robots):
    """Soundness on 1e4 random boxes, including boxes through a robot on the target."""
    m, f = two_robots
    syms = list(m.q) + list(m.x)
    E = centered_evaluator(syms, [f])
    F = _compile.point_function(syms, [f])
    rng = np.random.default_rng(1)
    lo, hi = _random_boxes(rng, np.full(6, -5.0), np.full(6, 5.0), 10_000, 0.5)
    lo[:50, 0:2] = lo[:50, 4:6] - 0.01  # q_0 around x: the unit vector is undefined there
    hi[:50, 0:2] = np.maximum(hi[:50, 4:6] + 0.01, lo[:50, 0:2])
    flo, fhi, smear = E(lo, hi)
    assert smear.shape == (10_000, 6) and np.all(smear >= 0)
    for t in rng.random((4, 1, 6)):
        P = lo + t * (hi - lo)
        v = F(P)[:, 0]
        ok = np.isnan(v) | ((flo <= v) & (v <= fhi))
        assert ok.all(), np.flatnonzero(~ok)[:5]


def test_mean_value_form_is_second_order():
    """At an extremum with a dependency effect the natural width shrinks like w, the centred
    like w^2: x (1 - x) + y (1 - y) at (1/2, 1/2), whose range on a box of width w is O(w^2)."""
    f = x * (1 - x) + y * (1 - y)
    N = _compile.enclosure_evaluator((x, y), [f])
    C = centered_evaluator((x, y), [f])
    p = np.array([0.5, 0.5])

    def width(E, w):
        lo, hi = E((p - w / 2)[None], (p + w / 2)[None])[:2]
        return float(hi[0] - lo[0])

    nat = width(N, 1e-2) / width(N, 1e-3)
    cen = width(C, 1e-2) / width(C, 1e-3)
    assert 5 < nat < 20 and 50 < cen < 200, (nat, cen)
    lo, hi, smear = C((p - 5e-3)[None], (p + 5e-3)[None])
    assert lo[0] <= 0.5 <= hi[0] and hi[0] - 0.5 <= 1.01e-4
    assert np.all(smear <= 2 * 5e-3 * 1e-2 + 1e-12)  # |1 - 2x| <= w on the box, times w


def test_conjuncts_and_relaxed_forms():
    c = sp.And(x + y >= 1, x**2 < 3, sp.Or(x > 0, y > 0))
    g = conjuncts(c)
    assert set(g) == {1 - x - y, x**2 - 3}
    mult = ((g.index(1 - x - y), 2.0),)
    (low,) = relaxed_forms([F_INF], c, "inf", mult)
    assert sp.expand(low - (F_INF + 2 * (1 - x - y))) == 0
    (up,) = relaxed_forms([sp.sqrt(F_INF)], c, "sup", mult)
    assert sp.expand(up.base - (F_INF - 2 * (1 - x - y))) == 0
    assert relaxed_forms([F_INF], c, "inf", ()) == ()


def test_multipliers_are_the_kkt_multipliers():
    """At (1/2, 1/2), grad(x^2 + y^2) = lambda grad(x + y): lambda = 1."""
    mult = choose_multipliers(F_INF, HALF.constraint, HALF.symbols, [0.5, 0.5], "inf")
    assert len(mult) == 1 and mult[0][1] == pytest.approx(1.0)
    # an inactive constraint gets no multiplier
    assert choose_multipliers(F_INF, HALF.constraint, HALF.symbols, [1.0, 1.0], "inf") == ()
    assert choose_multipliers(F_INF, sp.true, HALF.symbols, [0.5, 0.5], "inf") == ()


def test_centered_engine_known_answer_fewer_boxes_and_replay():
    plain = bound_inf(F_INF, HALF, gap=1e-6, budget_s=60, seed=0)
    cen = bound_inf(F_INF, HALF, gap=1e-6, budget_s=60, seed=0, centered=True, split="smear")
    for b in (plain, cen):
        assert b.status == "converged"
        assert b.lower <= 0.5 <= b.upper and b.upper - b.lower <= 1e-6
    assert cen.proof.multipliers and cen.proof.multipliers[0][1] == pytest.approx(1.0)
    assert cen.boxes < plain.boxes / 10, (cen.boxes, plain.boxes)
    r = replay(cen.proof, F_INF, HALF, cen.lower)
    assert r.ok, r.message
    # a claim above the true infimum cannot re-prove
    bad = replay(cen.proof, F_INF, HALF, 0.5 + 1e-7, refine_depth=2)
    assert not bad.ok and bad.n_failed >= 1
    # without the multipliers the relaxed leaves do not re-prove
    d = cen.proof.to_dict()
    d.pop("multipliers")
    stripped = ProofTree.from_dict(d)
    assert not replay(stripped, F_INF, HALF, cen.lower, refine_depth=0).ok


def test_centered_sup_and_sqrt_objective():
    f = sp.sqrt(x**2 + y**2)
    reg = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), x + 2 * y <= 1)
    b = bound_sup(f, reg, gap=1e-6, budget_s=60, centered=True, split="smear")
    assert b.status == "converged" and b.lower <= math.sqrt(8) <= b.upper
    assert replay(b.proof, f, reg, b.upper).ok
    b2 = bound_inf(f, HALF, gap=1e-6, budget_s=60, centered=True)
    assert b2.lower <= math.sqrt(0.5) <= b2.upper
    assert replay(b2.proof, f, HALF, b2.lower).ok


def test_multipliers_round_trip_and_validation():
    b = bound_inf(F_INF, HALF, gap=1e-6, budget_s=30, centered=True)
    tree = ProofTree.from_dict(json.loads(json.dumps(b.proof.to_dict())))
    assert tree == b.proof and tree.multipliers == b.proof.multipliers
    d = b.proof.to_dict()
    d["multipliers"] = [[0, (-1.0).hex()]]
    with pytest.raises(ArgumentError, match="multipliers"):
        ProofTree.from_dict(d)
    with pytest.raises(ArgumentError, match="smear"):
        bound_inf(F_INF, HALF, split="smear")
    with pytest.raises(ArgumentError, match="centered"):
        bound_inf(F_INF, HALF, centered="yes")


def test_relative_frame_is_the_same_set(two_robots):
    m, f = two_robots
    q = m.q
    syms = list(q) + list(m.x)
    cons = sp.And(sp.sqrt((q[0] - q[2]) ** 2 + (q[1] - q[3]) ** 2) <= 3.5,
                  (m.x[0] - 1) ** 2 + m.x[1] ** 2 <= 0.01, m.J >= 0.5)
    reg = Region(syms, ([-10.0] * 4 + [0.9, -0.1], [10.0] * 4 + [1.1, 0.1]), cons)
    rel, (g,) = relative_to_target(reg, f, q, m.x)
    assert g.free_symbols.isdisjoint(m.x)  # no obstacles: the objective forgets the target
    rng = np.random.default_rng(2)
    P = rng.uniform(reg.lo, reg.hi, size=(4000, 6))
    Y = P.copy()
    Y[:, :4] -= np.tile(P[:, 4:], 2)
    a = reg.margin(P) >= 0
    b = rel.margin(Y) >= 0
    near = np.abs(reg.margin(P)) < 1e-9
    assert np.array_equal(a[~near], b[~near]) and a.any() and (~a).any()
    fv = _compile.point_function(syms, [f])(P)[:, 0]
    gv = _compile.point_function(rel.symbols, [g])(Y)[:, 0]
    assert np.allclose(fv, gv, rtol=1e-10, atol=1e-9)
    # a point outside the old root box stays outside, though the new root box holds it
    Z = np.array([[9.05, 0.0, 5.95, 0.0, 1.05, 0.0]])  # q0x = 10.1 > 10, all else holds
    Q = np.array([[10.1, 0.0, 7.0, 0.0, 1.05, 0.0]])
    assert reg.margin(Q)[0] > 0 and not reg.feasible(Q)[0]  # only the root box excludes it
    assert rel.lo[0] <= Z[0, 0] <= rel.hi[0] and rel.margin(Z)[0] < 0
    with pytest.raises(ArgumentError, match="anchor"):
        relative_to_target(reg, f, q, (m.x[0],))
    with pytest.raises(ArgumentError, match="moving"):
        relative_to_target(reg, f, q[:3], m.x)


# ---- rotation about the target ----------------------------------------------------------------
def test_rotation_invariance_is_proved_or_refused(two_robots):
    from canav_verify.bounds.frames import is_rotation_invariant
    from canav_verify.symbolic.functions import UnitX, UnitY

    a, b, c, d = sp.symbols("a b c d", real=True)
    mv = (a, b, c, d)
    assert is_rotation_invariant(sp.sqrt((a - c) ** 2 + (b - d) ** 2), mv)
    assert is_rotation_invariant(UnitX(a, b) * UnitX(c, d) + UnitY(a, b) * UnitY(c, d), mv)
    assert is_rotation_invariant(a * d - b * c, mv)  # a cross product: rotations keep it
    assert not is_rotation_invariant(a, mv)
    assert not is_rotation_invariant(UnitX(a, b) * UnitX(c, d), mv)
    assert not is_rotation_invariant(UnitX(a, 1) * UnitX(c, 1), mv)  # argument not equivariant
    assert not is_rotation_invariant(sp.sqrt((a + 1) ** 2 + b**2), mv)  # ||y + x||, x fixed
    assert is_rotation_invariant(sp.And(a**2 + b**2 <= 4, c**2 + d**2 > 1), mv)
    m, f = two_robots
    rel, forms = relative_to_target(
        Region(list(m.q) + list(m.x), ([-10.0] * 4 + [0.9, -0.1], [10.0] * 4 + [1.1, 0.1])),
        [f, m.J], m.q, m.x)
    assert all(is_rotation_invariant(e, rel.symbols[:4]) for e in forms)


def test_reduce_rotation_known_answer_and_soundness():
    """One robot, x in a disc: inf ||grad J|| over {J >= delta} is 2 sqrt(delta); the reduced
    relaxed problem's sound side is a sound side of the original problem."""
    from canav_verify.bounds.frames import reduce_rotation

    m = build_model(ModelSpec(n_robots=1, robot_radii=(1,), obstacles=(), R=20, r_s=3, nu=10,
                              d=4))
    f = sp.sqrt(m.grad_q_J_norm2_engine)
    q, xs = m.q, m.x
    cons = sp.And(q[0] ** 2 + q[1] ** 2 <= 19**2, m.J >= sp.Rational(1, 2),
                  (xs[0] - 1) ** 2 + xs[1] ** 2 <= 0.01)
    reg = Region(list(q) + list(xs), ([-19.0, -19.0, 0.9, -0.1], [19.0, 19.0, 1.1, 0.1]), cons)
    rel, forms = relative_to_target(reg, f, q, xs)
    red, forms_r, dropped = reduce_rotation(rel, forms, rel.symbols[:2])
    assert red.hi[1] == red.lo[1] == 0.0 and red.lo[0] == 0.0
    assert len(dropped) >= 1  # the workspace disc and the old root box are not invariant
    b = bound_inf(list(forms_r), red, gap=1e-6, budget_s=60, centered=True, split="smear")
    w = bound_inf(f, reg, gap=1e-2, budget_s=30)  # the original problem's witness side
    assert b.lower <= 2 * math.sqrt(0.5) <= w.upper
    assert b.lower >= 2 * math.sqrt(0.5) * (1 - 1e-5)
    assert replay(b.proof, list(forms_r), red, b.lower).ok
    # every feasible point of the original region, rotated so that y_0 is on the half axis,
    # is a feasible point of the reduced region with the same objective
    rng = np.random.default_rng(3)
    P = rng.uniform(reg.lo, reg.hi, size=(3000, 4))
    P = P[reg.margin(P) > 1e-9]
    Y = P.copy()
    Y[:, :2] -= P[:, 2:]
    Y[:, 0], Y[:, 1] = np.hypot(Y[:, 0], Y[:, 1]), 0.0
    assert P.shape[0] > 100 and np.all(red.margin(Y) >= 0)
    fo = _compile.point_function(reg.symbols, [f])(P)[:, 0]
    fr = _compile.point_function(red.symbols, [forms_r[0]])(Y)[:, 0]
    assert np.allclose(fo, fr, rtol=1e-9, atol=1e-9)


def test_reduce_rotation_refuses_a_non_invariant_objective(two_robots):
    from canav_verify.bounds.frames import reduce_rotation

    m, f = two_robots
    reg = Region(list(m.q) + list(m.x), ([-10.0] * 4 + [0.9, -0.1], [10.0] * 4 + [1.1, 0.1]))
    rel, _ = relative_to_target(reg, f, m.q, m.x)
    y = rel.symbols
    with pytest.raises(ArgumentError, match="not proved invariant"):
        reduce_rotation(rel, y[0] + y[2], y[:4])
    with pytest.raises(ArgumentError, match="moving"):
        reduce_rotation(rel, f, y[:3])


@pytest.mark.parametrize("arith", ["float", "ball", "interval"])
def test_sign_enclosure(arith):
    """sign (the derivative of Abs) in all three printers: encloses sampled values, exact ends."""
    from canav_verify.intervals import Interval, arb_lambdify, interval_lambdify

    e = sp.sign(x)
    rng = np.random.default_rng(4)
    ends = np.round(rng.uniform(-2, 2, size=(300, 2)), 1)  # many ends exactly at 0
    ends.sort(axis=1)
    if arith == "float":
        fn = interval_lambdify([x], [e])
        (out,) = fn(Interval(ends[:, 0], ends[:, 1]))
        lo, hi = out.lo, out.hi
    else:
        from canav_verify.intervals.arb_interval import ArbInterval
        from canav_verify.intervals.arb_printer import box_to_arb

        fn = arb_lambdify([x], [e], arithmetic=arith)
        side = box_to_arb if arith == "ball" else ArbInterval.from_floats
        lo, hi = [], []
        for a, b in ends:
            (v,) = fn(side(a, b))
            lo.append(float(v.lower()) if arith == "ball" else float(v.lo))
            hi.append(float(v.upper()) if arith == "ball" else float(v.hi))
        lo, hi = np.array(lo), np.array(hi)
    for t in np.linspace(0, 1, 7):
        v = np.sign(ends[:, 0] + t * (ends[:, 1] - ends[:, 0]))
        assert np.all((lo <= v) & (v <= hi))
    if arith != "ball":  # a ball cannot hold [0, h] exactly: its enclosure may be [-1, 1]
        assert np.array_equal(lo, np.sign(ends[:, 0]))
        assert np.array_equal(hi, np.sign(ends[:, 1]))


def test_mean_value_form_refuses_jumps():
    """A jump hidden from the derivative (Heaviside, sign, Piecewise) would make it unsound."""
    from canav_verify.bounds.centered import is_mean_value_safe

    assert is_mean_value_safe(sp.Max(0, x) ** 2 + sp.Abs(y) + sp.sqrt(x**2 + y**2))
    for jump in (sp.Heaviside(x), sp.sign(x) * y, sp.Piecewise((1, x > 0), (0, True))):
        assert not is_mean_value_safe(jump)
        with pytest.raises(ArgumentError, match="jump"):
            centered_evaluator((x, y), [jump + x])
    # a step at x = 0: the derivative is 0 on both sides, so a mean-value form from the centre
    # of [-1, 1] would miss the step and claim inf >= Heaviside(0) = 1/2 instead of 0
    reg = Region((x, y), ([-1.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ArgumentError, match="jump"):
        bound_inf(sp.Heaviside(x) + y, reg, centered=True)
    b = bound_inf(sp.Heaviside(x) + y, reg)
    assert b.lower <= 0.0
