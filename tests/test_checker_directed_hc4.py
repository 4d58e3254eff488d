"""Issues 16, 21: the checker's vectorised HC4 in directed rounding (:mod:`.directed_hc4`).

It must never remove a point that satisfies the constraints (checked at 50 digits at sampled
points of random boxes under random constraints), refuse tampered contraction records (a kept
box shrunk beyond what contraction proves, an emptied box that holds a feasible point), and
agree with the checker's arb HC4 (:mod:`.contract`) on the records both decide.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp
from test_brackets_contracted import _sup_J

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.certificates import certify as certify_module
from canav_verify.checker import fpu_mode
from canav_verify.checker.contract import check_contractions
from canav_verify.checker.contraction_replay import directed_records
from canav_verify.checker.directed_hc4 import DirectedHC4, conjuncts
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.tree_reader import read_tree

pytestmark = pytest.mark.skipif(not fpu_mode.available(),
                                reason=f"no directed rounding: {fpu_mode.reason()}")

X, Y, Z = SYMS = sp.symbols("x y z", real=True)


def _random_expr(rng, depth: int):
    """A random expression of the node types the directed HC4 narrows (and unit vectors)."""
    if depth == 0 or rng.random() < 0.2:
        if rng.random() < 0.75:
            return SYMS[rng.integers(3)]
        return sp.Rational(int(rng.integers(-7, 8)), int(rng.integers(1, 4)))
    a, b = _random_expr(rng, depth - 1), _random_expr(rng, depth - 1)
    op = rng.integers(11)
    return [a + b, a - b, a * b, a / (1 + b ** 2), a ** 2, a ** 3, sp.sqrt(a ** 2 + b ** 2),
            abs(a) + b, sp.Max(a, b), sp.Min(a, b), sp.Rational(3, 2) * a - b ** 4][op]


def _value(f, p):
    """``f`` at the point ``p`` (exact doubles) to 50 digits; None where undefined."""
    with mpmath.workdps(50):
        try:
            v = f(*(mpmath.mpf(float(t)) for t in p))
        except (ZeroDivisionError, ValueError):
            return None
        return v if isinstance(v, mpmath.mpf) and mpmath.isfinite(v) else None


def _never_removes(cases: int, n: int, points: int, seed: int):
    """Random problems: the points that satisfy every constraint at 50 digits (the candidates
    picked in doubles with a loose margin) stay in the contracted box."""
    rng = np.random.default_rng(seed)
    narrowed = emptied = checked = 0
    for _ in range(cases):
        exprs = [_random_expr(rng, 3) for _ in range(2)]
        fs = [sp.lambdify(SYMS, e, "mpmath") for e in exprs]
        gs = [sp.lambdify(SYMS, e, "numpy") for e in exprs]
        c = rng.uniform(-3, 3, size=(n, 3))
        w = rng.uniform(0.01, 3, size=(n, 3))
        lo, hi = c - w, c + w
        P = (lo[:, None, :] + rng.random((n, points, 3)) * (hi - lo)[:, None, :]).reshape(-1, 3)
        with np.errstate(all="ignore"):
            G = [np.broadcast_to(np.asarray(g(*P.T), float), (len(P),)) for g in gs]
        # ranges through values the expressions take, so that some points satisfy both
        ranges = []
        for v in G:
            v = v[np.isfinite(v)]
            if not v.size:
                break
            a, b = np.sort(rng.choice(v, 2))
            ranges.append((float(a), float(b)) if rng.random() < 0.5 else (float(a), math.inf))
        if len(ranges) < 2:
            continue
        C_lo, C_hi, empty = DirectedHC4(SYMS, exprs)(lo, hi, ranges)
        narrowed += int(((C_lo > lo) | (C_hi < hi)).any(axis=1).sum())
        emptied += int(empty.sum())
        with np.errstate(all="ignore"):
            loose = np.ones(len(P), bool)
            for v, (a, b) in zip(G, ranges, strict=True):
                tol = 1e-6 * (1 + np.abs(v))
                loose &= np.isfinite(v) & (v >= a - tol) & (v <= b + tol)
        for j in np.flatnonzero(loose):
            v = [_value(f, P[j]) for f in fs]
            if any(t is None for t in v):
                continue
            margin = [mpmath.mpf(10) ** -30 * (1 + abs(t)) for t in v]
            if all(a + m <= t <= b - m for t, m, (a, b) in zip(v, margin, ranges, strict=True)):
                i = j // points
                checked += 1
                assert not empty[i], (exprs, ranges, lo[i], hi[i], P[j])
                assert (C_lo[i] <= P[j]).all() and (P[j] <= C_hi[i]).all(), \
                    (exprs, ranges, P[j], C_lo[i], C_hi[i])
    return checked, narrowed, emptied


def test_the_directed_hc4_never_removes_a_point_that_satisfies_the_constraints():
    checked, narrowed, emptied = _never_removes(24, 12, 24, 2026)
    assert checked > 300 and narrowed > 20 and emptied > 5, (checked, narrowed, emptied)


@pytest.mark.slow
def test_the_directed_hc4_never_removes_a_point_on_many_random_problems():
    checked, narrowed, emptied = _never_removes(200, 24, 48, 7)
    assert checked > 10000 and narrowed > 500 and emptied > 50, (checked, narrowed, emptied)


def _stub(kind, pre_lo, pre_hi, lo, hi):
    """A one-dimensional-record tree as :func:`directed_records` reads it."""
    pre_lo, pre_hi = np.atleast_2d(pre_lo).astype(float), np.atleast_2d(pre_hi).astype(float)
    lo, hi = np.atleast_2d(lo).astype(float), np.atleast_2d(hi).astype(float)
    ids = np.arange(len(pre_lo))
    return SimpleNamespace(kind=kind, root_lo=np.array([-2.0, -2.0]),
                           root_hi=np.array([2.0, 2.0]), contractions=(ids, pre_lo, pre_hi, lo,
                                                                       hi))


DISC = SimpleNamespace(constraint=X ** 2 + Y ** 2 <= 1, symbols=(X, Y))
NAN = [np.nan, np.nan]


def test_an_emptied_box_that_holds_a_feasible_point_is_refused():
    # [0.5, 2]^2 holds (0.6, 0.6) of the unit disc; [0.8, 2]^2 does not meet the disc
    tree = _stub("empty", [[0.5, 0.5], [0.8, 0.8]], [[2, 2], [2, 2]], [NAN, NAN], [NAN, NAN])
    assert directed_records(tree, [], DISC, math.nan, [0, 1]).tolist() == [False, True]


def test_a_kept_box_shrunk_beyond_what_contraction_proves_is_refused():
    # sup (x + y) over the unit disc is sqrt 2: B = [0, 1]^2, B' = [0, 0.5] x [0, 1]; the
    # removed part holds (0.8, 0.55) with x + y = 1.35 in the disc: refused at the claim 1.2,
    # accepted at the true claim 1.5; B' = B minus a sliver beyond the disc is accepted
    f = [X + Y]
    tree = _stub("sup", [[0, 0], [0, 0]], [[1, 1], [1, 1]], [[0, 0], [0, 0]],
                 [[0.5, 1], [1, 1]])
    assert directed_records(tree, f, DISC, 1.2, [0, 1]).tolist() == [False, True]
    assert directed_records(tree, f, DISC, 1.5, [0, 1]).tolist() == [True, True]
    sliver = _stub("sup", [[0, 0]], [[1.5, 1]], [[0, 0]], [[1.0, 1]])
    assert directed_records(sliver, f, DISC, 1.2, [0]).tolist() == [True]


def test_conjuncts_move_the_number_to_the_bound_outward():
    (e, a, b), = conjuncts(X ** 2 + Y ** 2 - sp.Rational(1, 10) >= 0)
    assert e == X ** 2 + Y ** 2 and b == math.inf
    assert a < 0.1 <= math.nextafter(a, 1) and sp.Rational(a) <= sp.Rational(1, 10)


@pytest.fixture(scope="module")
def contracted():
    """ref-one-robot-empty's sup_J over F3, bounded with contraction as certify runs it, its
    recorded tree as the checker reads it, and a false claim just below the witness side."""
    spec, c = _sup_J()
    opts = SearchOptions(budget_s=3000, max_boxes=3000, gap=1e-9, seed=c.seed,
                         split="absolute", contract=True)
    b = certify_module._widen_sound_side(bound_sup(spec.expr, spec.region, options=opts))
    f = certify_module._last(spec.expr)
    tree = read_tree(json.loads(json.dumps(coarsen(b.proof, spec.region, f, b.sound).to_dict())))
    return spec, b, [f], tree, b.lower - 1e-6 * abs(b.lower)


def test_certify_records_re_prove_in_directed_rounding(contracted):
    spec, b, forms, tree, _ = contracted
    n = tree.contractions[0].size
    assert n > 100 and np.isnan(tree.contractions[3][:, 0]).any()  # kept and emptied boxes
    assert directed_records(tree, forms, spec.region, b.upper, np.arange(n)).all()
    res = replay_tree(tree, forms, spec.region, b.upper)
    assert res.ok and res.n_hc4_arb == 0 and res.n_hc4_directed > 0, res


def _forged(tree, rows, lo, hi):
    """``tree`` with the records ``rows`` only, their contracted corners replaced."""
    ids, pre_lo, pre_hi, _, _ = (a[rows] for a in tree.contractions)
    return SimpleNamespace(kind=tree.kind, root_lo=tree.root_lo, root_hi=tree.root_hi,
                           contractions=(ids, pre_lo, pre_hi, lo, hi))


def test_records_that_remove_the_witness_beyond_a_false_claim_are_refused(contracted):
    """At a claim below the witness side the witness is a feasible point beyond it: a record
    whose box holds it may neither empty the box nor keep a box without it."""
    spec, b, forms, tree, false = contracted
    w = np.array([b.witness[n] for n in spec.region.names])
    _, pre_lo, pre_hi, lo, hi = tree.contractions
    rows = np.flatnonzero((pre_lo <= w).all(axis=1) & (w <= pre_hi).all(axis=1))
    assert rows.size >= 3
    gone = np.full((rows.size, w.size), np.nan)
    assert not directed_records(_forged(tree, rows, gone, gone), forms, spec.region, false,
                                np.arange(rows.size)).any()
    cut_lo = pre_lo[rows].copy()
    cut_lo[:, 0] = np.nextafter(w[0], np.inf)  # the kept box starts just beyond the witness
    ok = cut_lo[:, 0] <= pre_hi[rows, 0]
    forged = _forged(tree, rows[ok], cut_lo[ok], pre_hi[rows[ok]])
    assert ok.any() and not directed_records(forged, forms, spec.region, false,
                                             np.arange(int(ok.sum()))).any()
    # the untouched records at the true claim re-prove (the forgery is what is refused)
    assert directed_records(_forged(tree, rows, lo[rows], hi[rows]), forms, spec.region,
                            b.upper, np.arange(rows.size)).all()


def test_the_directed_and_the_arb_hc4_agree_on_the_records_both_decide(contracted):
    spec, b, forms, tree, false = contracted
    n = tree.contractions[0].size
    rows = np.random.default_rng(7).choice(n, size=120, replace=False)
    sub = _forged(tree, rows, tree.contractions[3][rows], tree.contractions[4][rows])
    for claim in (b.upper, false):
        d = directed_records(sub, forms, spec.region, claim, np.arange(rows.size))
        a = _arb_verdicts(sub, forms, spec.region, claim)
        assert d.any() and (d == a).mean() >= 0.97, (claim, d.sum(), a.sum())
    assert not d.all()  # the false claim leaves records that neither re-proves


def _arb_verdicts(tree, forms, region, claim):
    out = []
    for k in range(tree.contractions[0].size):
        one = _forged(tree, [k], tree.contractions[3][[k]], tree.contractions[4][[k]])
        rec = SimpleNamespace(kind=one.kind, root_lo=np.asarray(one.root_lo),
                              root_hi=np.asarray(one.root_hi),
                              contractions=lambda one=one: tuple(a.copy()
                                                                 for a in one.contractions))
        out.append(check_contractions(rec, forms, region.constraint, region.symbols,
                                      claim).ok)
    return np.array(out)
