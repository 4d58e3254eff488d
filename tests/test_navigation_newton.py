"""NF's search split in two trees: FAR over (q, x) with ``covered`` leaves, NEAR over (a, x).

Round 8 measured interval Newton (Krawczyk) on paper-fig3's open boxes and found it closed none
of them (its operator 100-700 times wider than the box); what blocked every claim there was the
x side, which J sees through ``a_j = q_j - x``. :mod:`canav_verify.navigation.relative` searches
the boxes near the target over ``(a, x)``. Known answers derived independently of the prover:
the shifted evaluators equal the plain ones at ``q = a + x`` (floats and enclosures at sampled
points); ``covered`` is decided against exact rationals; critical points of psi found by Newton
on SymPy's own gradient are never in a NEAR leaf closed by a no-critical-point claim; a split
record re-checks, and a record whose NEAR tree, half-width, coordinates or covered leaves were
altered is refused.
"""

from __future__ import annotations

import copy
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from nav_worlds import world_toml

from canav_verify.checker.navigation_replay import _Checker, _leaf_ok, recheck_navigation
from canav_verify.errors import ArgumentError
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.minimum_witness import critical_points
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    COVERED,
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    OUTSIDE,
    RADIAL,
    UNDECIDED,
    NavigationTree,
)
from canav_verify.navigation.relative import (
    covered,
    near_half_width,
    near_root,
    relative_args_clear,
    shift_all,
)
from canav_verify.navigation.relative_evaluators import RelativeEvaluators
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.psi import psi_model
from canav_verify.workspace import loads_workspace

TEAM = "ref-two-robots-certified"  # holds in about 100,000 boxes in all


@pytest.fixture(scope="module")
def prepared():
    return prepare(load_scenario(TEAM))


@pytest.fixture(scope="module")
def gains(prepared):
    ws = prepared.workspace
    return ws.navigation.kappa, ws.certification.delta


@pytest.fixture(scope="module")
def region(prepared, gains):
    return navigation_region(prepared, delta=gains[1])


@pytest.fixture(scope="module")
def split(prepared, gains):
    """An inconclusive split record: FAR closed, NEAR grown for some thousands of boxes (at
    D = 8 m FAR closes in about 5,000 boxes; at the default 6 m in more)."""
    kappa, delta = gains
    return prove_navigation(prepared, kappa=kappa, delta=delta, budget_s=120, max_boxes=12_000,
                            near=8.0)


def _points(region, rng, n):
    lo, hi = near_root(region, 4.0)
    return lo + rng.random((n, lo.size)) * (hi - lo)


def test_shifted_pieces_are_the_model_at_q_equal_a_plus_x(region):
    """Pieces and constraints over (a, x) at a point equal the plain ones at (a + x, x), and the
    shifted enclosure of a small box holds the plain values at points (a + x, x) of it."""
    plain, rel = ClaimEvaluators(region), RelativeEvaluators(region)
    rng = np.random.default_rng(3)
    Z = _points(region, rng, 40)
    Q = Z.copy()
    q = region.model.dim
    for c in range(q):
        Q[:, c] += Z[:, q + c % 2]
    with np.errstate(all="ignore"):
        a, b = np.array(rel.pieces_at(Z)), np.array(plain.pieces_at(Q))
    fin = np.isfinite(a) & np.isfinite(b)
    assert fin.mean() > 0.9
    assert np.allclose(a[fin], b[fin], rtol=1e-9, atol=1e-9)
    lo, hi = Z - 0.01, Z + 0.01
    V = rel.pieces(lo, hi)
    GLO, GHI = rel.constraints(lo, hi)
    for t in rng.random((5, lo.shape[1])):
        z = lo + t * (hi - lo)
        qz = z.copy()
        for c in range(q):
            qz[:, c] += z[:, q + c % 2]
        with np.errstate(all="ignore"):
            pv = np.array(plain.pieces_at(qz))
        gl, gh = plain.constraints(qz, qz)
        for k, v in enumerate(V):
            ok = ~np.isfinite(pv[k]) | ((np.asarray(v.lo) <= pv[k] + 1e-9 * (1 + abs(pv[k])))
                                         & (pv[k] - 1e-9 * (1 + abs(pv[k])) <= np.asarray(v.hi)))
            assert ok.all(), k
        assert np.all(GLO <= gl + 1e-9) and np.all(gh - 1e-9 <= GHI)


def test_covered_is_decided_soundly_against_exact_rationals(region):
    """The prover's float test never says covered where the exact difference leaves [-D, D], and
    agrees with the checker's exact one away from the edge; a box reaching past D is refused."""
    q = region.model.dim
    D = 3.0
    rng = np.random.default_rng(5)
    lo = rng.uniform(-5, 5, (400, q + 2))
    hi = lo + rng.uniform(0, 2, lo.shape)
    got = covered(lo, hi, q, D)
    ch = _Checker(region, near=D)
    for i in range(lo.shape[0]):
        exact = all(Fraction(lo[i, c]) - Fraction(hi[i, q + c % 2]) >= -D
                    and Fraction(hi[i, c]) - Fraction(lo[i, q + c % 2]) <= D for c in range(q))
        assert ch.covered(lo[i], hi[i]) == exact
        assert not got[i] or exact
    assert got.any() and not got.all()
    # the edge: q - x exactly -D is covered (checker), one ulp past it is not
    box_lo, box_hi = np.zeros(q + 2), np.zeros(q + 2)
    box_lo[0] = -D
    assert ch.covered(box_lo, box_hi)
    box_lo[0] = np.nextafter(-D, -np.inf)
    assert not ch.covered(box_lo, box_hi) and not covered(box_lo[None], box_hi[None], q, D)[0]
    # no NEAR box, or a NEAR tree's own leaf: never covered
    assert not _Checker(region).covered(np.zeros(q + 2), np.zeros(q + 2))
    assert not _Checker(region, relative=True, near=D).covered(np.zeros(q + 2), np.zeros(q + 2))


def test_relative_cone_points_are_the_a_boxes_holding_zero(region):
    """Over (a, x) a box holds J's cone point of robot j iff its box of a_j holds 0 (and a pair's
    when a_i - a_k may vanish): the unit arguments are read from the shifted expressions."""
    q = region.model.dim
    lo, hi = np.full((1, q + 2), 1.0), np.full((1, q + 2), 2.0)
    lo[0, 2:4], hi[0, 2:4] = 3.0, 4.0  # a_1 apart from a_0
    assert relative_args_clear(lo, hi, region)[0]
    lo2 = lo.copy()
    lo2[0, 0] = -0.1  # a_0's x box holds 0, its y box does not: still clear
    assert relative_args_clear(lo2, hi, region)[0]
    lo2[0, 1] = -0.1  # both: the cone point q_0 = x may be in the box
    assert not relative_args_clear(lo2, hi, region)[0]
    lo3 = lo.copy()
    lo3[0, 2:4], hi[0, 2:4] = 1.5, 2.5  # a_0 - a_1 may vanish
    assert not relative_args_clear(lo3, hi, region)[0]


def test_the_split_record_rechecks(split, prepared):
    """FAR is closed with covered leaves, NEAR is grown and has none, and the (inconclusive)
    record re-checks: directed rounding first, and arb alone."""
    rec = split.record
    assert "near" in rec and split.counts["covered"] > 0
    far = NavigationTree.from_dict(rec["tree"])
    near = NavigationTree.from_dict(rec["near"]["tree"])
    assert not np.any(far.claims == UNDECIDED)
    assert np.count_nonzero(near.claims == NO_CRITICAL_HC4) > 0
    assert not np.any(near.claims == COVERED)
    assert np.count_nonzero(far.claims == COVERED) == split.counts["covered"]
    assert recheck_navigation(rec, prepared) == []
    # arb alone on some NEAR leaves of each claim (the whole record in arb takes ~30 s)
    kappa = float.fromhex(rec["kappa"])
    ch = _Checker(near_region := navigation_region(prepared, delta=float.fromhex(rec["delta"])),
                  relative=True)
    batch = next(near.leaf_batches())
    rows = np.cumsum(batch.claims == OUTSIDE) - 1
    done = set()
    for i, code in enumerate(batch.claims):
        if code in done or code not in (OUTSIDE, NO_CRITICAL_HC4):
            continue
        data = batch.constraint[rows[i]] if code == OUTSIDE else None
        assert _leaf_ok(ch, batch.lo[i], batch.hi[i], kappa, int(code), data)
        done.add(code)
    assert done == {OUTSIDE, NO_CRITICAL_HC4} and near_region.n_robots == 2


@pytest.mark.slow
def test_the_team_holds_in_two_trees_and_rechecks(prepared, gains):
    """ref-two-robots-certified holds with the split (101,308 boxes against 186,931 in one
    tree over (q, x), round 8) and its record re-checks."""
    kappa, delta = gains
    r = prove_navigation(prepared, kappa=kappa, delta=delta, budget_s=600, max_boxes=2_000_000)
    assert r.verdict == "holds", r.message
    far = NavigationTree.from_dict(r.record["tree"])
    near = NavigationTree.from_dict(r.record["near"]["tree"])
    assert r.boxes == sum(t.n_leaves + t.split_parent.size for t in (far, near))
    assert recheck_navigation(r.record, prepared) == []


def test_one_tree_when_near_is_zero_and_for_one_robot_by_default(prepared, gains):
    kappa, delta = gains
    r = prove_navigation(prepared, kappa=kappa, delta=delta, budget_s=30, max_boxes=2_000,
                         near=0)
    assert "near" not in r.record and r.counts["covered"] == 0
    s = prepared.model.spec
    assert near_half_width(prepared.model) == float(s.r_s) + 0.75 * 4.0  # its d is 4
    one = prepare(loads_workspace(world_toml(name="one", robots=[(-1.0, 0.0)], radius=7.0)))
    assert near_half_width(one.model) == 0.0
    with pytest.raises(ArgumentError, match="near"):
        prove_navigation(prepared, kappa=kappa, delta=delta, near=-1.0)


def _newton_critical(prepared, region, kappa):
    """Critical points (q, x) with J >= delta: the numerical search's, refined by Newton on
    SymPy's own gradient of psi (units expanded; central-difference Jacobian) to a residual
    below 1e-9."""
    m = prepared.model
    pm = psi_model(m)
    psi = expand_units(pm.psi).subs(pm.kappa, sp.Rational(kappa))
    grad = sp.lambdify([*m.q, *m.x], [sp.diff(psi, v) for v in m.q], "numpy")

    def g(q, x):
        return np.array(grad(*q, *x), dtype=float)

    out = []
    for c in critical_points(ClaimEvaluators(region), kappa, seed=1, starts=24):
        q, x = np.array(c.q, dtype=float), np.array(c.x, dtype=float)
        for _ in range(6):
            h = 1e-6
            jac = np.column_stack([(g(q + h * e, x) - g(q - h * e, x)) / (2 * h)
                                   for e in np.eye(q.size)])
            q = q - np.linalg.solve(jac, g(q, x))
        if np.abs(g(q, x)).max() < 1e-9:
            out.append((q, x))
    return out


def test_no_leaf_free_of_critical_points_holds_one(split, prepared, region, gains):
    """Every refined critical point lies, at (q - x, x), in a NEAR leaf that is not closed by a
    no-critical-point claim (outside, claim (b), radial, HC4), or in a FAR leaf that is not
    (a covered one, or a saddle)."""
    crit = _newton_critical(prepared, region, gains[0])
    assert crit, "the test needs a critical point with J >= delta"
    free = (OUTSIDE, NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)
    far = NavigationTree.from_dict(split.record["tree"])
    near = NavigationTree.from_dict(split.record["near"]["tree"])
    flo, fhi, _ = far.boxes()
    nlo, nhi, _ = near.boxes()
    q = region.model.dim
    for qs, x in crit:
        z = np.concatenate([qs, x])
        a = z.copy()
        for c in range(q):
            a[c] -= x[c % 2]
        inf_ = np.all((flo <= z) & (z <= fhi), axis=1)
        inn = np.all((nlo <= a) & (a <= nhi), axis=1)
        assert inf_.any()
        assert not np.isin(far.claims[inf_], free).any()
        if np.any(far.claims[inf_] == COVERED):
            assert inn.any() and not np.isin(near.claims[inn], free).any()


def _without(rec, key):
    out = copy.deepcopy(rec)
    out.pop(key)
    return out


def test_altered_split_records_are_refused(split, prepared, region):
    """No NEAR tree (covered leaves then prove nothing), a smaller half-width (NEAR's root no
    longer contains its box, covered leaves leave it), other coordinates, a NEAR leaf's claim
    changed, a covered leaf in NEAR: each refused."""
    rec = split.record
    assert recheck_navigation(_without(rec, "near"), prepared) != []
    small = copy.deepcopy(rec)
    small["near"]["half_width"] = (float.fromhex(rec["near"]["half_width"]) * 0.5).hex()
    assert recheck_navigation(small, prepared) != []
    coords = copy.deepcopy(rec)
    coords["near"]["coordinates"] = "absolute"
    assert recheck_navigation(coords, prepared) != []
    near = NavigationTree.from_dict(rec["near"]["tree"])
    for code in (COVERED, OUTSIDE):
        claims = np.array(near.claims)
        k = np.flatnonzero(claims == NO_CRITICAL_HC4)[0]
        claims[k] = code
        con = np.array(near.constraint)
        if code == OUTSIDE:  # the leaf's constraint: the first pair's shell (certainly false?)
            n_out = np.count_nonzero(claims[:k] == OUTSIDE)
            con = np.insert(con, n_out, 0)
        fields = {f: getattr(near, f) for f in ("dim", "root_lo", "root_hi", "split_parent",
                                                "split_dim", "vectors", "masks", "radial")}
        bad = copy.deepcopy(rec)
        bad["near"]["tree"] = NavigationTree(claims=claims, constraint=con, **fields).to_dict()
        assert recheck_navigation(bad, prepared) != []
    # the shifted expressions really differ from the plain ones (the test can fail)
    assert shift_all(prepared.model, [prepared.model.J])[0] != prepared.model.J


def test_fast_pass_on_near_leaves_agrees_with_arb_and_needs_the_shift(split, prepared, region,
                                                                      gains):
    """On NEAR's leaves the directed-rounding pass (with the shift) proves only what arb proves,
    and the same leaves read as boxes over (q, x) (no shift) mostly do not re-prove: the
    coordinates matter, so a checker that dropped the shift would be caught."""
    from canav_verify.checker import navigation_fast

    kappa = gains[0]
    near = NavigationTree.from_dict(split.record["near"]["tree"])
    batch = next(near.leaf_batches())
    rel = _Checker(region, relative=True)
    closed = batch.claims != UNDECIDED
    fast = navigation_fast.prove_leaves(rel, batch, batch.lo, batch.hi, kappa)
    assert fast[closed].mean() > 0.5 and not fast[~closed].any()
    plain = _Checker(region)
    fast_plain = navigation_fast.prove_leaves(plain, batch, batch.lo, batch.hi, kappa)
    assert fast_plain.sum() < 0.8 * fast.sum()
    rows = np.cumsum(batch.claims == OUTSIDE) - 1
    rng = np.random.default_rng(0)
    for i in rng.choice(np.flatnonzero(fast & np.isin(batch.claims, (OUTSIDE, NO_CRITICAL_HC4))),
                        12, replace=False):
        code = int(batch.claims[i])
        data = batch.constraint[rows[i]] if code == OUTSIDE else None
        assert _leaf_ok(rel, batch.lo[i], batch.hi[i], kappa, code, data)
