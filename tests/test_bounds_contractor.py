"""HC4-revise contraction (issue 21): soundness on random constraints, proof records, checker."""

from __future__ import annotations

import dataclasses

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds import witness
from canav_verify.bounds.contractor import Contractor, box_contractor, relations
from canav_verify.bounds.engine import bound_sup, prove_empty
from canav_verify.bounds.proof import BOUNDED, ProofTree
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.checker.contract import check_contractions
from canav_verify.intervals import raw
from canav_verify.intervals.rounding import round_down, round_up

X, Y, Z = sp.symbols("x y z", real=True)
SYMS = (X, Y, Z)


def _random_expr(rng, depth):
    """A random expression over x, y, z with every node the contractor inverts."""
    if depth == 0 or rng.random() < 0.2:
        k = rng.integers(0, 4)
        return SYMS[k] if k < 3 else sp.Rational(int(rng.integers(-5, 6)), int(rng.integers(1, 4)))
    a = _random_expr(rng, depth - 1)
    op = rng.integers(0, 9)
    if op == 0:
        return a + _random_expr(rng, depth - 1)
    if op == 1:
        return a - _random_expr(rng, depth - 1)
    if op == 2:
        return a * _random_expr(rng, depth - 1)
    if op == 3:
        return a / (_random_expr(rng, depth - 1) ** 2 + 1)
    if op == 4:
        return a**2
    if op == 5:
        return sp.sqrt(a**2 + sp.Rational(1, 3))
    if op == 6:
        return a**3
    if op == 7:
        return sp.Abs(a)
    return sp.Max(a, _random_expr(rng, depth - 1)) if rng.random() < 0.5 else \
        sp.Min(a, _random_expr(rng, depth - 1))


def _checker_50_digits(rels):
    fns = [(sp.lambdify(SYMS, e, modules="mpmath"), a, b) for e, a, b in rels]

    def holds(point) -> bool:
        with mpmath.workdps(50):
            args = [mpmath.mpf(float(v)) for v in point]
            return all(a <= f(*args) <= b for f, a, b in fns)

    return holds


def test_contraction_never_removes_a_satisfying_point():
    """Random boxes and constraints: every sampled point that satisfies the constraints (at 50
    digits) lies in the contracted box; boxes found empty hold no satisfying sample."""
    rng = np.random.default_rng(21)
    n_kept = n_checked = 0
    ops = set()
    for trial in range(60):
        cons = []
        for _ in range(int(rng.integers(1, 3))):
            e = _random_expr(rng, 3)
            c = sp.Rational(int(rng.integers(-4, 5)), 2)
            cons.append(e <= c if rng.random() < 0.5 else e >= c)
        rels = relations(sp.And(*cons))
        if not rels:
            continue
        C = Contractor(SYMS, [e for e, _, _ in rels])
        ops |= {node[0] for node in C.nodes}
        lo = rng.uniform(-3, 1, size=(8, 3))
        hi = lo + rng.uniform(0.1, 3, size=(8, 3))
        clo, chi, empty = C(lo, hi, [(a, b) for _, a, b in rels])
        holds = _checker_50_digits(rels)
        assert np.all(clo >= lo) and np.all(chi <= hi)
        for k in range(8):
            pts = rng.uniform(lo[k], hi[k], size=(40, 3))
            # also points on the contracted box's faces, where a rounding error would show
            face = rng.uniform(clo[k], chi[k], size=(10, 3))
            j = rng.integers(0, 3, size=10)
            face[np.arange(10), j] = np.where(rng.random(10) < 0.5, clo[k, j], chi[k, j])
            for p in np.concatenate([pts, np.clip(face, lo[k], hi[k])]):
                n_checked += 1
                if not holds(p):
                    continue
                n_kept += 1
                assert not empty[k], (trial, cons, lo[k], hi[k], p)
                assert np.all(clo[k] <= p) and np.all(p <= chi[k]), (trial, cons, p)
    assert n_kept > 100  # the test did exercise satisfying points
    # ... and every inverse of the generated raw-array pass (intervals.raw and the wrapped ones)
    assert ops >= {"add", "shift", "neg", "scale", "mul", "pow", "recip", "sqrt", "abs", "max",
                   "min"}, ops
    assert n_checked > 10 * n_kept // 10


def test_raw_narrowing_ignores_nan_candidates():
    """A NaN candidate end (inf - inf in a backward step) means no information, never empty;
    rounding a NaN outward gives no information either (+inf/NaN up, -inf/NaN down)."""
    empty = np.zeros(3, dtype=bool)
    lo, hi = raw.narrow(np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0]),
                        np.array([np.nan, 0.5, 2.0]), np.array([np.nan, np.nan, 3.0]), empty)
    assert list(lo[:2]) == [0.0, 0.5] and list(hi[:2]) == [1.0, 1.0]
    assert list(empty) == [False, False, True]
    for v in (np.nan, -np.nan):
        u, d = round_up(np.array([v]))[0], round_down(np.array([v]))[0]
        assert np.isnan(u) or u == np.inf
        assert np.isnan(d) or d == -np.inf


def test_a_signalling_nan_candidate_is_no_information():
    """The one-ulp step down of a negative NaN (what inf - inf and inf / inf give) is a
    signalling NaN, which np.fmax does not ignore: narrowing must still keep the old end. Found
    on paper-fig3's sup_moving_target_V0, whose boxes the contractor emptied around a feasible
    witness: the minimal case is y / x^2 on x in [-1, 1], y in [1/2, 2] (y / x^2 >= 4 at
    (1/2, 1)), with or without a cut."""
    s_nan = round_down(np.array([-np.nan]))
    empty = np.zeros(1, dtype=bool)
    lo, hi = raw.narrow(np.array([0.5]), np.array([2.0]), s_nan, round_up(np.array([-np.nan])),
                        empty)
    assert not empty[0] and lo[0] == 0.5 and hi[0] == 2.0
    C = Contractor((X, Y), [Y / X**2])
    for cut in ((-np.inf, np.inf), (4.0, np.inf)):
        clo, chi, emptied = C(np.array([[-1.0, 0.5]]), np.array([[1.0, 2.0]]), [cut])
        assert not emptied[0]
        assert clo[0, 0] <= 0.5 <= chi[0, 0] and clo[0, 1] <= 1.0 <= chi[0, 1]


def test_contractor_known_answer_disc():
    """x^2 + y^2 <= 2 on x in [-4, 4], y = 0: x contracts to [-sqrt 2, sqrt 2], outward."""
    (rel,) = relations(X**2 + Y**2 <= 2)
    C = Contractor((X, Y), [rel[0]])
    lo, hi, empty = C(np.array([[-4.0, 0.0]]), np.array([[4.0, 0.0]]), [rel[1:]])
    assert not empty[0]
    s = mpmath.sqrt(2)
    assert lo[0, 0] <= -s and hi[0, 0] >= s
    assert hi[0, 0] - float(s) < 1e-14 and -float(s) - lo[0, 0] < 1e-14


def _one_robot_region():
    r = sp.sqrt(X**2 + Y**2)
    J = (r - 3) ** 2
    return J, Region((X, Y), ([-10.0, -10.0], [10.0, 10.0]), sp.And(r <= 9, J >= 1), name="J>=1")


def test_contracted_sup_is_sound_and_replays():
    """sup (x + 2 y) over {||q|| <= 9, J >= 1} is 9 sqrt 5 (on the circle); the contracted run
    brackets it, records contractions, round-trips through JSON and re-proves in arb."""
    _, reg = _one_robot_region()
    f = X + 2 * Y
    b = bound_sup(f, reg, gap=1e-3, contract=True, budget_s=30)
    exact = 9 * mpmath.sqrt(5)
    assert b.status == "converged"
    assert b.lower <= exact <= b.upper
    tree = b.proof
    assert tree.contract_ids.size > 0
    assert ProofTree.from_dict(tree.to_dict()) == tree
    r = replay(ProofTree.from_dict(tree.to_dict()), f, reg, b.upper)
    assert r.ok, r.message
    # a claim below the true sup must fail
    assert not replay(tree, f, reg, float(exact) - 0.01).ok


def test_checker_rejects_a_contraction_that_hides_points():
    """f = x on [0, 1], sup claim 0.5 (false): a record contracting the root to [0, 0.5]
    would let the one leaf prove the claim; the checker refuses the contraction."""
    reg = Region((X,), ([0.0], [1.0]), sp.true)
    tree = ProofTree(kind="sup", bound=0.5, symbols=("x",), root_lo=[0.0], root_hi=[1.0],
                     split_parent=[], split_dim=[], leaf_codes=[BOUNDED], contract_ids=[0],
                     contract_lo=[[0.0]], contract_hi=[[0.5]])
    c = check_contractions(tree, X, reg.constraint, reg.symbols, 0.5)
    assert not c.ok
    assert not replay(tree, X, reg, 0.5).ok
    # the honest record (removing [0, 0.5) where x < 1 = the true sup) is accepted
    good = dataclasses.replace(tree, bound=1.0, contract_lo=[[0.5]], contract_hi=[[1.0]])
    assert check_contractions(good, X, reg.constraint, reg.symbols, 1.0).ok
    assert replay(good, X, reg, 1.0).ok


def test_tree_rejects_a_contraction_outside_its_box():
    with pytest.raises(Exception, match="contracted inside"):
        ProofTree(kind="sup", bound=1.0, symbols=("x",), root_lo=[0.0], root_hi=[1.0],
                  split_parent=[], split_dim=[], leaf_codes=[BOUNDED], contract_ids=[0],
                  contract_lo=[[-0.5]], contract_hi=[[0.5]]).leaves()


def test_prove_empty_with_contraction_replays():
    """{J >= 1, J <= 1/2} is empty: contraction proves it and the checker re-proves it."""
    J, reg = _one_robot_region()
    empty = reg.with_constraint(J <= sp.Rational(1, 2))
    res = prove_empty(empty, contract=True, n_samples=0)
    assert res.empty is True
    assert res.tree.contract_ids.size > 0
    assert replay(res.tree, None, empty).ok


def test_coarsened_contracted_tree_replays():
    """Coarsening keeps the contractions of the boxes that remain (renumbered)."""
    from canav_verify.bounds.coarsen import coarsen

    _, reg = _one_robot_region()
    f = X + 2 * Y
    b = bound_sup(f, reg, gap=1e-3, contract=True, budget_s=30)
    c = coarsen(b.proof, reg, f, b.upper)
    assert c.n_leaves <= b.proof.n_leaves
    assert replay(c, f, reg, b.upper).ok


def test_witness_polish_waits_for_the_contractor(monkeypatch):
    """With contraction the witness search's local polish is deferred: a query settled at the
    root never polishes (the witness side is still a feasible point's rounded value); a query
    that needs more batches polishes once; without contraction the polish runs first."""
    calls = []
    original = witness.WitnessSearch.polish

    def counting(self, starts, **kw):
        if np.atleast_2d(starts).shape[0]:  # the search calls it with no start when it has none
            calls.append(np.atleast_2d(starts).shape[0])
        return original(self, starts, **kw)

    monkeypatch.setattr(witness.WitnessSearch, "polish", counting)
    disc = Region((X, Y), ([-10.0, -10.0], [10.0, 10.0]), X**2 + Y**2 <= 81, name="disc")
    b = bound_sup(X, disc, gap=1e-2, contract=True, budget_s=30)
    assert b.status == "converged" and b.lower <= 9 <= b.upper and b.boxes <= 3
    assert calls == []
    assert disc.feasible(np.array([[b.witness["x"], b.witness["y"]]]))[0]
    b = bound_sup(X, disc, gap=1e-2, contract=False, budget_s=30)
    assert b.lower <= 9 <= b.upper and calls  # the eager search polished
    calls.clear()
    _, reg = _one_robot_region()
    b = bound_sup(X + 2 * Y, reg, gap=1e-6, contract=True, budget_s=30)
    assert b.lower <= 9 * mpmath.sqrt(5) <= b.upper and len(calls) >= 1


def test_fused_truth_of_the_contractor_is_sound_at_50_digits():
    """``contract(..., truth=True)`` classifies boxes from its first forward pass: a box it
    calls inside has every sampled point satisfying the constraint (at 50 digits), a box it
    calls outside has none; it agrees with Region.classify on most boxes; a constraint with a
    disjunction is not fused."""
    reg = Region(SYMS, ([-3.0] * 3, [3.0] * 3),
                 sp.And(X**2 + Y**2 <= 4, sp.Abs(Z - X) >= sp.Rational(1, 2), X * Y < 1),
                 name="fused")
    contract = box_contractor(reg)
    assert contract.classifies
    assert not box_contractor(Region(SYMS, ([-1.0] * 3, [1.0] * 3),
                                     sp.Or(X >= 0, Y >= 0))).classifies
    rng = np.random.default_rng(7)
    lo = rng.uniform(-3, 2.5, size=(300, 3))
    hi = np.minimum(lo + rng.uniform(0.01, 1.5, size=(300, 3)), 3.0)
    _, _, _, yes, no = contract(lo, hi, -np.inf, np.zeros(300, bool), truth=True)
    c_yes, c_no = reg.classify(lo, hi)
    assert yes.any() and no.any() and not (yes & no).any()
    assert np.mean((yes == c_yes) & (no == c_no)) > 0.9
    holds = _checker_50_digits(relations(reg.constraint))
    for k in np.flatnonzero(yes | no):
        for p in rng.uniform(lo[k], hi[k], size=(12, 3)):
            ok = holds(p) and float(p[0] * p[1]) != 1.0  # x y < 1 is strict
            assert ok if yes[k] else not ok, (k, p)
