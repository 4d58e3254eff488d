"""The checker's fast arithmetic: directed rounding that encloses, paths that agree.

* every operation of :mod:`canav_verify.checker.directed` encloses the exact result (exact
  fractions; square roots by squaring), on random intervals including subnormal and huge ends;
* the rounding mode is always restored, also after an exception;
* the generated code in the fast arithmetic encloses the exact value (mpmath, 50 digits) at
  random points of random boxes, for the model's nodes (Max, Abs, UnitX, Piecewise, sqrt);
* the fast and the arb paths accept the same committed trees and NF records and reject the
  same tampering; every NF leaf the fast pass proves, arb proves too (a drift detector for the
  claim semantics);
* contraction records are re-proved through the checker's own slabs, and a contraction that
  hides points of the region is rejected.
"""

from __future__ import annotations

import base64
import copy
import dataclasses
import json
import math
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.checker import fpu_mode
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.contraction_replay import slabs
from canav_verify.checker.directed import Batch, Unsupported
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.navigation_fast import prove_leaves
from canav_verify.checker.navigation_replay import _Checker, _leaf_ok, recheck_navigation
from canav_verify.checker.rebuilt_regions import CheckRegion, quantity_region
from canav_verify.checker.tree_reader import read_tree
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import SADDLE_RADIAL, SADDLES, NavigationTree, pack_field
from canav_verify.pipeline import prepare
from canav_verify.symbolic.functions import UnitX
from canav_verify.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1] / "certificates"
NEAREST = fpu_mode._MODES[2] if fpu_mode._MODES else None

pytestmark = pytest.mark.skipif(not fpu_mode.available(),
                                reason=f"fast arithmetic off: {fpu_mode.reason()}")

_ENDS = st.one_of(st.floats(-1e6, 1e6, allow_nan=False), st.floats(-1e300, 1e300),
                  st.floats(-1e-300, 1e-300), st.sampled_from([0.0, -0.0, 5e-324, -5e-324,
                                                              1.0, 3.0, 0.1]))


@st.composite
def intervals(draw):
    a, b = draw(_ENDS), draw(_ENDS)
    return (a, b) if a <= b else (b, a)


def _pts(iv, t):
    """The two ends and an interior point (exact fractions)."""
    a, b = Fraction(iv[0]), Fraction(iv[1])
    return [a, b, a + (b - a) * Fraction(t)]


def _encloses(res, value: Fraction) -> bool:
    return Fraction(float(res.lo)) <= value <= Fraction(float(res.hi)) if (
        math.isfinite(res.lo) and math.isfinite(res.hi)) else (
        (res.lo == -math.inf or Fraction(float(res.lo)) <= value)
        and (res.hi == math.inf or value <= Fraction(float(res.hi))))


def _b(iv):
    return Batch(np.array([iv[0]]), np.array([iv[1]]))


def _one(res):
    return Batch(float(np.asarray(res.lo).reshape(-1)[0]), float(np.asarray(res.hi).reshape(-1)[0]))


def test_the_self_test_passes_and_the_mode_is_restored_after_an_exception():
    assert fpu_mode.self_test() == ""
    assert fpu_mode._LIB.fegetround() == NEAREST
    with pytest.raises(ZeroDivisionError), fpu_mode.rounding(fpu_mode.UP):
        assert fpu_mode._LIB.fegetround() == fpu_mode.UP
        raise ZeroDivisionError
    assert fpu_mode._LIB.fegetround() == NEAREST
    with pytest.raises(Unsupported):
        _b((1.0, 2.0)) * object()
    assert fpu_mode._LIB.fegetround() == NEAREST
    assert float((np.array([1.0]) / np.array([3.0]))[0]) == 1.0 / 3.0


@settings(max_examples=150, deadline=None)
@given(x=intervals(), y=intervals(), t=st.floats(0, 1), u=st.floats(0, 1),
       op=st.sampled_from(["+", "-", "*", "/"]))
def test_every_arithmetic_operation_encloses_the_exact_result(x, y, t, u, op):
    res = _one({"+": Batch.__add__, "-": Batch.__sub__, "*": Batch.__mul__,
                "/": Batch.__truediv__}[op](_b(x), _b(y)))
    assert fpu_mode._LIB.fegetround() == NEAREST
    assert not (math.isnan(res.lo) or math.isnan(res.hi))
    for a in _pts(x, t):
        for b in _pts(y, u):
            if op == "/" and b == 0:
                continue
            exact = {"+": a + b, "-": a - b, "*": a * b, "/": a / b if b else 0}[op]
            assert _encloses(res, exact), (x, y, op, a, b)


@settings(max_examples=150, deadline=None)
@given(x=intervals(), t=st.floats(0, 1), n=st.integers(1, 9))
def test_powers_squares_and_roots_enclose_the_exact_result(x, t, n):
    p, s2, r = _one(_b(x).pow(n)), _one(_b(x).sqr()), _one(_b(x).sqrt())
    for a in _pts(x, t):
        assert _encloses(p, a**n)
        assert _encloses(s2, a * a) and s2.lo >= 0
        if a >= 0:  # sqrt(a) in [lo, hi] iff lo**2 <= a <= hi**2 (lo, hi >= 0)
            assert r.lo >= 0 and Fraction(r.lo) ** 2 <= a
            assert r.hi == math.inf or a <= Fraction(r.hi) ** 2
    assert fpu_mode._LIB.fegetround() == NEAREST


def test_directed_rounding_is_not_round_to_nearest():
    """1/3 and sqrt 2 get two different ends, one ulp apart, around the exact value."""
    third = _one(Batch(1.0, 1.0) / 3)
    assert third.hi == math.nextafter(third.lo, 2.0)
    root = _one(Batch(2.0, 2.0).sqrt())
    assert Fraction(root.lo) ** 2 < 2 < Fraction(root.hi) ** 2


A, B, C = sp.symbols("a b c", real=True)
_EXPRS = [sp.sqrt(A**2 + B**2) * C - sp.Rational(1, 3) * A**3, sp.Max(A, B * C) / (1 + C**2),
          sp.Abs(A - B) + UnitX(A, B) * C, sp.Piecewise((A**2, B > 0), (C, True)),
          (A + B) ** 4 - sp.Float("0.1") * C]


def _exact(e, pt):
    sub = {A: pt[0], B: pt[1], C: pt[2]}
    if isinstance(e, sp.Piecewise):
        return _exact(e.args[0][0] if pt[1] > 0 else e.args[1][0], pt)
    e2 = e.replace(UnitX, lambda x, y: x / sp.sqrt(x**2 + y**2))
    return mpmath.mpf(sp.N(e2.subs(sub), 50))


@settings(max_examples=60, deadline=None)
@given(k=st.integers(0, len(_EXPRS) - 1), c=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
       w=st.lists(st.floats(0, 2), min_size=3, max_size=3),
       t=st.lists(st.floats(0, 1), min_size=3, max_size=3))
def test_generated_code_in_the_fast_arithmetic_encloses_the_value(k, c, w, t):
    lo = [ci - wi for ci, wi in zip(c, w, strict=True)]
    hi = [ci + wi for ci, wi in zip(c, w, strict=True)]
    pt = [Fraction(a) + (Fraction(b) - Fraction(a)) * Fraction(s) for a, b, s in
          zip(lo, hi, t, strict=True)]
    if k == 2 and pt[0] == 0 and pt[1] == 0:
        return
    code = arb_code((A, B, C), [_EXPRS[k]], name="fast_test")
    v = code.directed(*[Batch(np.array([a]), np.array([b])) for a, b in
                        zip(lo, hi, strict=True)])[0]
    v = _one(v)
    with mpmath.workdps(50):
        x = _exact(_EXPRS[k], [sp.Rational(p.numerator, p.denominator) for p in pt])
        assert v.lo <= x <= v.hi


# -- committed certificates: both paths agree ------------------------------------------------
def _cert(name):
    return json.loads((ROOT / name / "certificate.json").read_text())


def _quantity(name, q):
    data = _cert(name)
    prepared = prepare(Workspace.from_dict(data["workspace"]))
    c = data["workspace"]["certification"]
    b = data["quantities"][q]
    region = quantity_region(prepared, b["region"], delta=c["delta"], epsilon=c["epsilon"])
    return data, prepared, region, read_tree(data["proof"][q])


def test_both_paths_accept_a_committed_tree_and_reject_a_stronger_claim():
    """sup J of ref-one-robot-empty: accepted by both paths; 437.5 (between the witness side
    437.497 and the sound side) rejected by both."""
    data, prepared, region, tree = _quantity("ref-one-robot-empty", "sup_J")
    J = prepared.model.J
    claim = float(data["quantities"]["sup_J"]["upper"])
    fast, slow = (replay_tree(tree, [J], region, claim, arith=a) for a in ("auto", "arb"))
    assert fast.ok and slow.ok
    assert fast.n_fast > 0 and slow.n_fast == 0
    for arith in ("auto", "arb"):
        res = replay_tree(tree, [J], region, 437.5, arith=arith)
        assert not res.ok and "does not re-prove" in res.message


def _nav(name):
    data = _cert(name)
    prepared = prepare(Workspace.from_dict(data["workspace"]))
    rec = data["proof"]["navigation"]
    region = navigation_region(prepared, delta=float.fromhex(rec["delta"]))
    tree = NavigationTree.from_dict(rec["tree"])
    return rec, prepared, _Checker(region), tree


def test_every_nf_leaf_the_fast_pass_proves_arb_proves_too():
    """ref-one-robot-certified's NF record: the fast pass proves most leaves, and each of a
    sample of them (every claim kind) re-proves in arb."""
    rec, _, ch, tree = _nav("ref-one-robot-certified")
    lo, hi, _ = tree.boxes()
    kappa = float.fromhex(rec["kappa"])
    fast = prove_leaves(ch, tree, lo, hi, kappa)
    closed = tree.claims != 4
    assert fast[closed].mean() > 0.9
    rng = np.random.default_rng(7)
    iv = im = ir = io = 0
    data = []
    for code in tree.claims:
        code = int(code)
        if code == 0:
            data.append(tree.constraint[io])
            io += 1
        elif code == 1 or code in SADDLES:
            data.append((tree.vectors[iv], tree.masks[im]))
            iv, im = iv + 1, im + 1
        elif code == 2:
            data.append((tree.radial[ir], tree.masks[im]))
            ir, im = ir + 1, im + 1
        else:
            data.append(None)
    picked = []
    for code in set(int(c) for c in tree.claims[fast]):
        idx = np.flatnonzero(fast & (tree.claims == code))
        picked += list(rng.choice(idx, size=min(40, idx.size), replace=False))
    for i in picked:
        assert _leaf_ok(ch, lo[i], hi[i], kappa, int(tree.claims[i]), data[i]), i


def test_both_paths_reject_a_tampered_nf_record():
    """Flipping the recorded vectors of no-critical-point leaves breaks their claims."""
    rec, prepared, _, _ = _nav("ref-one-robot-certified")
    assert recheck_navigation(rec, prepared) == []
    bad = copy.deepcopy(rec)
    v = NavigationTree.from_dict(bad["tree"]).vectors
    bad["tree"] = pack_field(bad["tree"], "vectors", -v)  # in the record's own format
    for arith in ("auto", "arb"):
        problems = recheck_navigation(bad, prepared, max_failures=1, arith=arith)
        assert any("does not re-prove" in p for p in problems)


# -- contraction records -------------------------------------------------------------------
X = sp.Symbol("x", real=True)


def _tree_dict(bound, lo, hi):
    return {"format": "canav-bisection/1", "kind": "sup", "bound": float(bound).hex(),
            "symbols": ["x"], "root": {"lo": [0.0.hex()], "hi": [1.0.hex()]}, "n_splits": 0,
            "split_parent": "", "split_dim": "", "leaf_claims": base64.b64encode(b"\x01").decode(),
            "contractions": {"ids": base64.b64encode(np.array([0], "<i4").tobytes()).decode(),
                             "lo": base64.b64encode(np.array([lo], "<f8").tobytes()).decode(),
                             "hi": base64.b64encode(np.array([hi], "<f8").tobytes()).decode()}}


@pytest.mark.parametrize("arith", ["auto", "arb"])
def test_a_contraction_that_hides_points_is_rejected_and_an_honest_one_accepted(arith):
    """f = x on [0, 1]: contracting the root to [0, 0.5] would let the one leaf prove the false
    claim sup <= 0.5; the removed slab [0.5, 1] has f up to 1, so the replay refuses it. The
    honest record (sup <= 1, root contracted to [0.5, 1]) is accepted."""
    region = CheckRegion("unit", (X,), (0.0,), (1.0,), sp.true)
    bad = read_tree(_tree_dict(0.5, 0.0, 0.5))
    res = replay_tree(bad, [X], region, 0.5, arith=arith)
    assert not res.ok and "contraction" in res.message
    good = read_tree(_tree_dict(1.0, 0.5, 1.0))
    res = replay_tree(good, [X], region, 1.0, arith=arith)
    assert res.ok and res.n_contractions == 1


def test_slabs_and_the_contracted_box_cover_the_created_box():
    rng = np.random.default_rng(3)
    pre_lo, pre_hi = rng.uniform(-1, 0, (50, 3)), rng.uniform(1, 2, (50, 3))
    t = np.sort(rng.uniform(0, 1, (50, 3, 2)), axis=2)
    lo = pre_lo + (pre_hi - pre_lo) * t[..., 0]
    hi = pre_lo + (pre_hi - pre_lo) * t[..., 1]
    lo[7], hi[7] = np.nan, np.nan  # emptied
    rec, s_lo, s_hi = slabs(pre_lo, pre_hi, lo, hi)
    pts = rng.uniform(pre_lo[:, None, :], pre_hi[:, None, :], (50, 200, 3))
    for r in range(50):
        mine = rec == r
        inside_slab = ((pts[r][:, None, :] >= s_lo[mine]) & (pts[r][:, None, :] <= s_hi[mine])
                       ).all(axis=2).any(axis=1)
        inside_box = ((pts[r] >= lo[r]) & (pts[r] <= hi[r])).all(axis=1)
        assert np.all(inside_slab | inside_box)
        assert np.all((s_lo[mine] >= pre_lo[r]) & (s_hi[mine] <= pre_hi[r]))


@pytest.mark.slow
def test_both_paths_accept_the_paper_fig2_nf_record_and_the_fast_one_decides_every_leaf():
    """paper-fig2's NF record (about 124k closed leaves): accepted by both paths, and the
    fast pass alone proves every closed leaf."""
    rec, prepared, ch, tree = _nav("paper-fig2")
    lo, hi, _ = tree.boxes()
    fast = prove_leaves(ch, tree, lo, hi, float.fromhex(rec["kappa"]))
    assert fast[tree.claims != 4].all()
    assert recheck_navigation(rec, prepared) == []
    assert recheck_navigation(rec, prepared, arith="arb") == []


def test_nested_modes_restore_every_level_and_huge_integers_are_enclosed():
    from canav_verify.checker.directed import _D, _U, const

    with _D:
        with _U:
            assert fpu_mode._LIB.fegetround() == fpu_mode.UP
        assert fpu_mode._LIB.fegetround() == fpu_mode.DOWN
    assert fpu_mode._LIB.fegetround() == NEAREST
    huge = const(10**400)
    assert huge.lo == np.finfo(np.float64).max and huge.hi == math.inf
    odd = const(2**60 + 1)  # not a double: two neighbours around it
    assert Fraction(odd.lo) < 2**60 + 1 < Fraction(odd.hi)


def test_a_divisor_touching_zero_gives_the_half_line_of_the_arb_end_point_arithmetic():
    """0 itself is outside the domain: [1, 2] / [0, 4] = [1/4, inf); [-2, -1] / [0, 4] =
    (-inf, -1/4]; [1, 2] / [-4, 0] = (-inf, -1/4]; a numerator of both signs: the whole line."""
    def q(a, b, c, d):
        r = _one(Batch(a, b) / Batch(c, d))
        return r.lo, r.hi

    assert q(1.0, 2.0, 0.0, 4.0) == (0.25, math.inf)
    assert q(-2.0, -1.0, 0.0, 4.0) == (-math.inf, -0.25)
    assert q(1.0, 2.0, -4.0, 0.0) == (-math.inf, -0.25)
    assert q(-2.0, -1.0, -4.0, 0.0) == (0.25, math.inf)
    assert q(-1.0, 1.0, 0.0, 4.0) == (-math.inf, math.inf)
    assert q(1.0, 2.0, -1.0, 4.0) == (-math.inf, math.inf)


def test_data_index_counts_the_vector_of_every_saddle_form():
    """The fast pass reads leaf i's vector at row iv[i]: saddle_centred/saddle_radial leaves carry
    a vector too (record.py), so a leaf after one of them must not read its neighbour's."""
    from canav_verify.checker.navigation_fast import _data_index
    from canav_verify.navigation.record import (
        NO_CRITICAL,
        OUTSIDE,
        RADIAL,
        SADDLE,
        SADDLE_CENTRED,
        SADDLE_RADIAL,
    )

    claims = np.array([NO_CRITICAL, SADDLE_RADIAL, OUTSIDE, SADDLE_CENTRED, SADDLE, RADIAL])
    io, iv, im, ir = _data_index(claims, None)
    assert iv[4] == 3 and iv[0] == 0  # three vectors before the natural saddle leaf
    assert im[5] == 4 and ir[5] == 0 and io[2] == 0


def test_the_fast_pass_proves_per_term_saddle_leaves_and_rejects_a_flipped_direction():
    """paper-fig2's per-term saddle leaves (saddle_radial) are decided in directed rounding,
    each one the arb re-check proves too; a direction turned by 90 degrees is refused."""
    rec, _, ch, tree = _nav("paper-fig2")
    lo, hi, _ = tree.boxes()
    kappa = float.fromhex(rec["kappa"])
    claims = np.asarray(tree.claims)
    idx = np.flatnonzero(claims == SADDLE_RADIAL)
    if not idx.size:
        pytest.skip("this record has no per-term saddle leaf")
    fast = prove_leaves(ch, tree, lo, hi, kappa)
    assert fast[idx].all()
    has_v = (claims == 1) | np.isin(claims, SADDLES)
    rows = np.cumsum(has_v) - 1
    vec = np.asarray(tree.vectors, dtype=np.float64)
    for i in idx[:5]:
        eta = vec[rows[i]]
        assert _leaf_ok(ch, lo[i], hi[i], kappa, SADDLE_RADIAL, (eta, 0))
    turned = tree.vectors.copy()
    for i in idx:
        e = turned[rows[i]].copy()
        turned[rows[i]] = np.array([-e[1], e[0]] + list(e[2:]))  # the orthogonal direction
    bad = dataclasses.replace(tree, vectors=turned)
    assert not prove_leaves(ch, bad, lo, hi, kappa)[idx].any()
