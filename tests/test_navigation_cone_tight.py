"""The joint bound of the cone claim's E (canav_verify.navigation.cone_tight).

Known answers derived independently of the bound: E evaluated at 50 digits (mpmath, the
closed form of :func:`.cone.cone_quad` at points, SymPy's pieces) at sampled points of each box never exceeds the
bound; at critical points refined at 50 digits (where E is kappa J^2 times psi's second
derivative along t) the bound on a small box is above that curvature; the bound's ``sup G`` over
an r piece is above a dense sampling of ``G = c2 / D^2`` there and close to it; on boxes where
only the joint bound proves the claim the arb checker (balls and end points) and the
directed-rounding pass prove it too, and a record closing such a box re-checks while altering
its box or robot is rejected.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from nav_worlds import assert_leaves_recheck, record_around
from nav_worlds import tampered as _tampered
from test_navigation_cone import (  # noqa: F401 (cone_criticals, psi_fns, two_ev: fixtures)
    _mp,
    _tangential_curvature,
    cone_criticals,
    psi_fns,
    two_ev,
)
from test_navigation_orbit import DELTA, KAPPA, TWO

from canav_verify.checker import navigation_fast
from canav_verify.checker.navigation_replay import _Checker, _Ends, recheck_navigation
from canav_verify.intervals.arith import Interval
from canav_verify.navigation.cone import cone_quad
from canav_verify.navigation.cone_tight import _piece, cone_tight
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import SADDLE, SADDLE_CONE, NavigationTree
from canav_verify.pipeline import prepare
from canav_verify.symbolic.functions import expand_units
from canav_verify.workspace import loads_workspace


@pytest.fixture(scope="module")
def two():
    return prepare(loads_workspace(TWO))


@pytest.fixture(scope="module")
def ev(two):
    return ClaimEvaluators(navigation_region(two, delta=DELTA))


def _old(ev, v, j=0):
    E = cone_quad(ev.cone, j, v, KAPPA, lambda a: Interval(np.asarray(a), np.asarray(a)),
                  lambda y: Interval(np.asarray(y.hi), np.asarray(y.hi)))
    return np.asarray(E.hi)


def _cone_family(ev, n, seed, width):
    """Boxes of side ``width`` around robot 0 near x and robot 1 in pair range (in the region)."""
    rng = np.random.default_rng(seed)
    x = np.array(ev.region.disc_center) + rng.uniform(-0.3, 0.3, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    q0 = x + rng.uniform(0.2, 2.5, n)[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
    b = ang + rng.normal(0, 0.3, n)
    q1 = q0 + rng.uniform(2.0, 4.0, n)[:, None] * np.stack([np.cos(b), np.sin(b)], 1)
    Z = np.hstack([q0, q1, x])
    lo, hi = Z - width / 2, Z + width / 2
    G, _ = ev.constraints(lo, hi)
    P = ev.region.n_pairs
    keep = np.all(G[:, :P] > 0, axis=1)
    return Z[keep], lo[keep], hi[keep]


@pytest.fixture(scope="module")
def only_tight(ev):
    """Boxes of side 0.3 m the joint bound closes and cone_quad does not."""
    Z, lo, hi = _cone_family(ev, 400, 0, 0.3)
    v = ev.cone_pieces(lo, hi)
    with np.errstate(all="ignore"):
        t = cone_tight(ev.cone, 0, v, KAPPA, DELTA, ev.cone_arith)
        old = _old(ev, v)
    pick = np.flatnonzero((t < 0) & ~(old < 0))
    assert pick.size >= 20  # the joint bound closes boxes the term-by-term one cannot
    return Z[pick], lo[pick], hi[pick]


def test_bound_is_above_E_at_sampled_points(two, ev):
    """E at 50 digits at 6 points of each of 12 boxes (side 0.2-0.6 m) with J >= delta."""
    m = two.model
    Jf = sp.lambdify([*m.q, *m.x], m.J, "numpy")
    T = ev.cone
    f = sp.lambdify([*m.q, *m.x], [expand_units(e) for e in T.exprs], "mpmath")
    rng = np.random.default_rng(1)
    checked = 0
    for width in (0.2, 0.6):
        Z, lo, hi = _cone_family(ev, 6, 2, width)
        v = ev.cone_pieces(lo, hi)
        with np.errstate(all="ignore"):
            t = cone_tight(ev.cone, 0, v, KAPPA, DELTA, ev.cone_arith)
        for i in range(Z.shape[0]):
            for p in rng.uniform(lo[i], hi[i], (6, 6)):
                if Jf(*p) < DELTA:
                    continue
                with mpmath.workdps(50):
                    vals = [mpmath.mpf(e) for e in f(*[_mp(a) for a in p])]
                    E = cone_quad(T, 0, vals, mpmath.mpf(KAPPA), mpmath.mpf, lambda a: a)
                assert E <= t[i]
                checked += 1
    assert checked >= 30


def test_bound_is_above_the_tangential_curvature_at_critical_points(  # noqa: F811
        two, ev, psi_fns, cone_criticals):  # noqa: F811
    """At critical points of the cone family refined at 50 digits E = kappa J^2 t^T hess psi t:
    the bound on boxes of side 0.02-0.2 m around each is above it, and below 0 on the small ones."""
    psi, grad = psi_fns
    for z in cone_criticals:
        with mpmath.workdps(50):
            x = [_mp(a) for a in z[4:]]
            q = mpmath.findroot(lambda *q, x=x: grad(*q, *x), [_mp(a) for a in z[:4]])
            p = [*q, *x]
            J = sp.lambdify([*two.model.q, *two.model.x], two.model.J, "mpmath")(*p)
            ref = _tangential_curvature(psi, p, 0) * KAPPA * J * J
        c = np.array([float(a) for a in p])
        for width in (0.02, 0.2):
            v = ev.cone_pieces((c - width / 2)[None], (c + width / 2)[None])
            with np.errstate(all="ignore"):
                t = cone_tight(ev.cone, 0, v, KAPPA, DELTA, ev.cone_arith)
            assert t[0] >= ref
            if width == 0.02:
                assert t[0] < 0


@pytest.mark.parametrize(("seed", "width", "j_pieces"),
                         [(0, 0.4, 1), (1, 0.4, 4), (2, 0.01, 1), (3, 0.01, 4)])
def test_piece_bound_is_above_sampled_J2_G(ev, seed, width, j_pieces):
    """``_piece`` against ``J^2 G``, ``G = (v^2 + alpha v - u^2/kappa) / (u + v)^2``, on a grid of
    (r, J): above it (with one J piece, above ``sup J^2 sup G``), and on narrow r pieces with one
    J piece (u and alpha nearly fixed) close to ``sup J^2 sup G``."""
    plan = ev.cone.plans[0]
    rng = np.random.default_rng(seed)
    n = 16
    rl = rng.uniform(2.2, 3.6, n)
    rh = rl + rng.uniform(0.2, 1.0, n) * width
    Jl = rng.uniform(DELTA, 20.0, n)
    Jh = Jl + rng.uniform(0.0, 20.0, n)
    r = Interval(rl, rh)
    with np.errstate(all="ignore"):
        g = _piece(ev.cone_arith, plan, r, Jl, Jh, KAPPA, j_pieces)
    A_f = sp.lambdify(ev.cone.r_exprs[0].free_symbols.pop(), list(ev.cone.r_exprs[:2]),
                      "numpy")
    sup_g, sup_jg = np.zeros(n), np.zeros(n)
    for s in np.linspace(0.0, 1.0, 41):
        rr = rl + s * (rh - rl)
        A, f1 = (np.asarray(a, dtype=float) * np.ones(n) for a in A_f(rr))
        b = rr * rr + plan.b_offset
        u, alpha = -KAPPA * f1 * b, KAPPA * A * b * b / (2 * rr)
        for c in np.linspace(0.0, 1.0, 41):
            J = Jl + c * (Jh - Jl)
            vv = 2 * J * rr
            G = (vv * vv + alpha * vv - u * u / KAPPA) / (u + vv) ** 2
            sup_g = np.maximum(sup_g, G)
            sup_jg = np.maximum(sup_jg, J * J * G)
    assert np.all(g >= sup_jg)
    if j_pieces == 1:
        assert np.all(g >= Jh * Jh * sup_g)
        if width < 0.1:  # an exact one-dimensional maximum per piece
            assert np.all(g <= Jh * Jh * (1.1 * sup_g + 0.05))


def test_only_tight_boxes_recheck_in_arb_and_directed_rounding(ev, only_tight):
    _, lo, hi = only_tight
    ch = _Checker(ev.region)
    w = np.zeros((lo.shape[0], 4))
    w[:, 0] = 1.0
    for i in range(min(8, lo.shape[0])):
        # the end-point arithmetic proves it (the ball one, which the re-check tries first,
        # loses the sign of squares: y * y of a ball around 0 reaches below 0)
        assert ch.saddle_cone(_Ends, lo[i], hi[i], KAPPA, list(w[i]), 0)
    fast = navigation_fast._Fast(ch)
    assert fast.saddle_cone(lo, hi, KAPPA, w).all()
    # a third of the gain: kappa J (c0 + c1/rho_j + B), the only negative term, shrinks, and the
    # same boxes are not all proved
    assert not fast.saddle_cone(lo, hi, KAPPA / 3, w).all()


def test_a_record_closed_by_the_joint_bound_rechecks_and_tampering_is_rejected(two, ev):
    """A record around a cone-family point whose leaf box (side <= 0.4 m, from bisecting the
    root) only the joint bound closes."""
    Z, lo, hi = _cone_family(ev, 400, 4, 0.3)
    for z in Z:
        record, blo, bhi = record_around(ev, z, 0.4, SADDLE_CONE, [1.0], kappa=KAPPA,
                                         delta=DELTA)
        v = ev.cone_pieces(blo[None], bhi[None])
        with np.errstate(all="ignore"):
            t = cone_tight(ev.cone, 0, v, KAPPA, DELTA, ev.cone_arith)
            old = _old(ev, v)
        if t[0] < 0 and not old[0] < 0:
            break
    else:
        pytest.fail("no leaf box that only the joint bound closes")
    assert_leaves_recheck(record, two, SADDLE_CONE, kappa=KAPPA, delta=DELTA)
    assert recheck_navigation(_tampered(record, vectors=np.array([[1.0, 1.0, 0.0, 0.0]])), two)
    claims = np.array(NavigationTree.from_dict(record["tree"]).claims)
    claims[claims == SADDLE_CONE] = SADDLE
    assert recheck_navigation(_tampered(record, claims=claims), two)
    tree = NavigationTree.from_dict(record["tree"])
    root_hi = np.array(tree.root_hi)
    root_hi[:2] += 0.5 * (root_hi[:2] - np.array(tree.root_lo)[:2])  # robot 0's box moves
    assert recheck_navigation(_tampered(record, root_hi=root_hi), two)
