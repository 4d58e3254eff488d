"""Claim (c) in centred form (canav_verify.navigation.centred) and its arb re-check.

Known answers: the composed gradient of ``eta^T (kappa J^2 hess psi) eta`` equals the derivative
of the composed curvature (40-digit central differences; the curvature itself is checked against
SymPy's forms in test_navigation), which tests the third-derivative closed forms; a box
near J's collinear critical point of paper-fig3 (two robots) is closed by the per-term form of
claim (c) and not by the natural one; the arb re-check accepts that leaf under both new forms
(per-term and centred) and rejects it with its direction, box or claim altered.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.navigation import centred, closing, compose
from canav_verify.navigation.closing import close_batch
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    NO_CRITICAL_HC4,
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_CENTRED,
    SADDLE_CONE,
    SADDLE_RADIAL,
    UNDECIDED,
    NavigationTree,
    split_point,
)
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units

# a point of paper-fig3 (model frame) near J's collinear critical family: robot 1 beyond robot 2
# on the ray from the target, the pair term active (||q1 - q2|| < d)
NEAR_SADDLE = (27.49, 2.75, 20.47, 0.12, 18.34, -0.97)


@pytest.fixture(scope="module")
def fig3():
    p = prepare(load_scenario("paper-fig3"))
    region = navigation_region(p, delta=p.workspace.certification.delta)
    return p, region, ClaimEvaluators(region)


def test_third_layout_closed_forms(fig3):
    """c1, c2 of the sensing term (n - r_s)^2: -6 r_s / n^2 and 2 r_s / n^2 (r_s = 5)."""
    _, region, ev = fig3
    T = ev.third
    assert T is not None and len(T.terms) == 3
    m = region.model
    n = sp.sqrt((m.q[0] - m.x[0]) ** 2 + (m.q[1] - m.x[1]) ** 2)
    assert sp.simplify(T.exprs[0] - (-30 / n**2)) == 0
    assert sp.simplify(T.exprs[1] - 10 / n**2) == 0


def test_quad_gradient_equals_derivative_of_the_curvature(fig3):
    """quad_gradient at a point against 40-digit central differences of eta^T C eta, C the
    composed curvature (checked against PsiModel's SymPy forms in test_navigation)."""
    _, region, ev = fig3
    m = region.model
    L, T = ev.layout, ev.third
    kappa = 10.0
    syms = [*m.q, *m.x]
    eta = (0.3, -0.5, 0.7, 0.4)
    f = sp.lambdify(syms, [expand_units(e) for e in L.exprs], "mpmath")
    f3 = sp.lambdify(syms, [expand_units(e) for e in T.exprs], "mpmath")

    def one(k, b):
        return mpmath.mpf(1)

    def inv(k, b):
        return 1 / b

    def Q(*z):
        C = compose.curvature(L, f(*z), kappa, one, inv)
        return sum(C[(a, b)] * eta[a] * eta[b] * (2 if a != b else 1) for a, b in C)

    with mpmath.workdps(40):
        args = [mpmath.mpf(v) for v in NEAR_SADDLE]
        got = centred.quad_gradient(L, T, f(*args), f3(*args), kappa, eta, mpmath.mpf)
        h = mpmath.mpf("1e-12")
        for k in range(6):
            zp, zm = list(args), list(args)
            zp[k] += h
            zm[k] -= h
            ref = (Q(*zp) - Q(*zm)) / (2 * h)
            assert abs(got[k] - ref) <= mpmath.mpf("1e-12") * (1 + abs(ref))


def _box(region, z, width):
    """Bisect the root box (widest side first) down to ``width`` around ``z``: the splits."""
    lo, hi = (a.copy() for a in region.root)
    parents, dims, box_id = [], [], 0
    while (hi - lo).max() > width:
        j = int(np.argmax(hi - lo))
        mid = float(split_point(lo[j], hi[j]))
        k = len(parents)
        parents.append(box_id)
        dims.append(j)
        if z[j] >= mid:
            lo[j], box_id = mid, 2 * k + 2
        else:
            hi[j], box_id = mid, 2 * k + 1
    return lo, hi, parents, dims, box_id


def _record(region, kappa, parents, dims, leaf_id, code, eta):
    """An inconclusive record whose one closed leaf is ``leaf_id`` (the rest undecided)."""
    n = len(parents)
    split = set(parents)
    ids = [i for i in range(2 * n + 1) if i not in split]
    claims = np.full(len(ids), UNDECIDED, dtype=np.uint8)
    claims[ids.index(leaf_id)] = code
    rlo, rhi = region.root
    tree = NavigationTree(dim=region.dim, root_lo=rlo, root_hi=rhi, split_parent=parents,
                          split_dim=dims, claims=claims, constraint=np.zeros(0),
                          vectors=np.asarray(eta, dtype=float)[None, :], masks=[0],
                          radial=np.zeros(0))
    return {"format": "canav-navigation-record/1", "kappa": float(kappa).hex(),
            "delta": float(region.delta).hex(),
            "disc": {"center": [float(v).hex() for v in region.disc_center],
                     "radius": float(region.disc_radius).hex()},
            "n_robots": region.n_robots, "pair_keys": [list(k) for k in region.model.pair_keys],
            "verdict": "inconclusive", "tree": tree.to_dict(), "witness": None}


@pytest.fixture(scope="module")
def centred_leaf(fig3):
    """A box of about 0.08 m near the collinear saddle, closed by the centred claim (c)."""
    p, region, ev = fig3
    kappa = p.workspace.navigation.kappa
    lo, hi, parents, dims, leaf = _box(region, np.array(NEAR_SADDLE), 0.09)
    angular, closing.ANGULAR = closing.ANGULAR, False  # the angular claim comes first
    cone, closing.CONE = closing.CONE, False  # and the cone claim before it
    hc4, closing.HC4 = closing.HC4, False  # and the HC4 claim (the box holds no critical point)
    try:
        cl = close_batch(ev, lo[None], hi[None], kappa, saddle_width=4.0)
    finally:
        closing.ANGULAR = angular
        closing.CONE = cone
        closing.HC4 = hc4
    return p, region, kappa, lo, hi, parents, dims, leaf, cl


def test_radial_saddle_closes_a_box_the_natural_form_does_not(centred_leaf):
    *_, cl = centred_leaf
    assert int(cl.code[0]) == SADDLE_RADIAL and int(cl.mask[0]) == 0


def test_angular_saddle_closes_the_same_box_first(fig3, centred_leaf, monkeypatch):
    """With the angular claim on (off by default where every robot has a cone plan) the same box
    is closed by it, before (c); with the cone claim on too (the default), by that one (robot 1
    is 2.4 m from x, inside r_s); with the HC4 claim on too (the default), by that one (Newton
    from the box leaves it)."""
    monkeypatch.setattr(closing, "ANGULAR", True)
    p, region, ev = fig3
    lo, hi = centred_leaf[3], centred_leaf[4]
    cl = close_batch(ev, lo[None], hi[None], p.workspace.navigation.kappa, saddle_width=4.0)
    assert int(cl.code[0]) == NO_CRITICAL_HC4
    monkeypatch.setattr(closing, "HC4", False)
    cl = close_batch(ev, lo[None], hi[None], p.workspace.navigation.kappa, saddle_width=4.0)
    assert int(cl.code[0]) == SADDLE_CONE and list(cl.vector[0]) == [0.0, 1.0, 0.0, 0.0]
    monkeypatch.setattr(closing, "CONE", False)
    cl = close_batch(ev, lo[None], hi[None], p.workspace.navigation.kappa, saddle_width=4.0)
    assert int(cl.code[0]) == SADDLE_ANGULAR
    w = cl.vector[0]
    assert w[0] * w[1] < 0 and np.all(w[2:] == 0)  # the counter-rotation, weights then zeros


def test_centred_claim_closes_the_box_when_tried(fig3, monkeypatch):
    """The prover's centred claim (off by default) closes the same box when the per-term form
    is skipped."""
    p, region, ev = fig3
    lo, hi, *_ = _box(region, np.array(NEAR_SADDLE), 0.09)
    monkeypatch.setattr(closing, "CENTRED_WIDTH", 1.0)
    monkeypatch.setattr(closing, "ANGULAR", False)
    monkeypatch.setattr(closing, "HC4", False)
    monkeypatch.setattr(closing, "CONE", False)
    monkeypatch.setattr(closing, "_radial_saddle", lambda ev, idx, r, *a: np.ones(r.size, bool))
    cl = close_batch(ev, lo[None], hi[None], p.workspace.navigation.kappa, saddle_width=4.0)
    assert int(cl.code[0]) == SADDLE_CENTRED


@pytest.mark.parametrize("code", [SADDLE_CENTRED, SADDLE_RADIAL])
def test_recheck_reproves_the_leaf_and_rejects_tampering(centred_leaf, code):
    p, region, kappa, lo, hi, parents, dims, leaf, cl = centred_leaf
    eta = cl.vector[0]
    rec = _record(region, kappa, parents, dims, leaf, code, eta)
    assert recheck_navigation(rec, p) == []
    # the orthogonal direction in robot 1's block, the natural form,
    # another box (half the root) and a direction of positive curvature: each must be rejected
    rot = eta.copy()
    rot[0], rot[1] = -eta[1], eta[0]
    assert recheck_navigation(_record(region, kappa, parents, dims, leaf, code, rot), p)
    natural = _record(region, kappa, parents, dims, leaf, SADDLE, eta)
    assert recheck_navigation(natural, p)
    other = 1 if parents[1] == 2 else 2  # half of the root box, off the path to the leaf
    assert recheck_navigation(_record(region, kappa, parents, dims, other, code, eta), p)
    # the eigenvector of the largest eigenvalue of the curvature at the centre
    ev = ClaimEvaluators(region)
    c = split_point(lo, hi)[None, :]
    one = np.zeros(1, dtype=np.int64)
    C = compose.curvature(ev.layout, ev.pieces_at(c), kappa, *ev.point_selectors(one))
    M = np.array([[C[(min(a, b), max(a, b))][0] for b in range(4)] for a in range(4)])
    pos = np.linalg.eigh(M)[1][:, -1]
    assert recheck_navigation(_record(region, kappa, parents, dims, leaf, code, pos), p)


def test_new_saddle_claims_hold_at_sampled_points(fig3, monkeypatch):
    """Wherever the per-term or centred claim (c) closes a box, eta^T C eta < 0 at 100 random
    points of the box (floats: a claim that passed on a box where the form is positive
    somewhere would be an unsound enclosure); the HC4 claim and the cone claim's joint bound,
    which would take most, are off."""
    monkeypatch.setattr(closing, "HC4", False)
    monkeypatch.setattr(closing, "CONE_TIGHT", False)
    p, region, ev = fig3
    kappa = p.workspace.navigation.kappa
    rng = np.random.default_rng(7)
    z0 = np.array(NEAR_SADDLE)
    w = rng.uniform(0.05, 0.3, size=(96, 1))
    c = z0 + rng.uniform(-1.0, 1.0, size=(96, 6)) * np.array([1, 1, 1, 1, 0.5, 0.5])
    lo, hi = c - w / 2, c + w / 2
    cl = close_batch(ev, lo, hi, kappa, saddle_width=4.0)
    closed = np.flatnonzero(np.isin(cl.code, (SADDLE_CENTRED, SADDLE_RADIAL)))
    assert closed.size >= 5
    one = np.zeros(100, dtype=np.int64)
    for i in closed:
        Z = rng.uniform(lo[i], hi[i], size=(100, 6))
        C = compose.curvature(ev.layout, ev.pieces_at(Z), kappa, *ev.point_selectors(one))
        eta = cl.vector[i]
        Q = sum(C[(a, b)] * eta[a] * eta[b] * (2 if a != b else 1) for a, b in C)
        assert np.all(Q < 0)
