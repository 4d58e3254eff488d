"""The cone-point saddle claim ``saddle_cone`` (canav_verify.navigation.cone).

Known answers derived independently of the composition: at critical points refined at 50 digits
(mpmath's findroot on SymPy's grad psi) the substituted closed form ``E_j`` equals
``t^T (kappa J^2 hess psi) t`` (psi's second derivative along the straight line through the point
in the direction t, mpmath, times ``kappa J^2``), while away from critical points it does not
(the substitution is real); J's cone point ``q_j = x`` is never a local minimum (psi falls along a
sampled direction at the proved rate); on the leaves a prover run closes by the claim, every
critical point Newton finds in the box has a negative tangential curvature; a record closing a box
by the claim re-checks in arb and in the fast pass, and altering its box, code, robot or mask is
rejected.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from nav_worlds import assert_leaves_recheck, record_around
from nav_worlds import tampered as _tampered
from test_navigation_orbit import DELTA, KAPPA, TWO

from canav_verify.checker.navigation_replay import _Checker, recheck_navigation
from canav_verify.intervals.arith import Interval
from canav_verify.navigation import compose
from canav_verify.navigation.closing import close_batch
from canav_verify.navigation.cone import cone_layout, cone_quad
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.minimum_witness import _newton
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_CONE,
    SADDLE_RADIAL,
    SADDLES,
    NavigationTree,
)
from canav_verify.pipeline import prepare
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.psi import psi_model
from canav_verify.workspace import loads_workspace


@pytest.fixture(scope="module")
def two():
    return prepare(loads_workspace(TWO))


@pytest.fixture(scope="module")
def two_ev(two):
    return ClaimEvaluators(navigation_region(two, delta=DELTA))


def _mp(a):
    return mpmath.mpf(sp.Rational(float(a)).p) / sp.Rational(float(a)).q


@pytest.fixture(scope="module")
def psi_fns(two):
    """psi and grad_q psi of SymPy's psi model (units expanded), mpmath functions of (q, x)."""
    m = two.model
    pm = psi_model(m)
    psi = expand_units(pm.psi).subs(pm.kappa, sp.Rational(KAPPA))
    args = [*m.q, *m.x]
    grad = [sp.diff(psi, v) for v in m.q]
    return sp.lambdify(args, psi, "mpmath"), sp.lambdify(args, grad, "mpmath")


@pytest.fixture(scope="module")
def cone_criticals(two_ev):
    """Numerical critical points of psi with robot 0 near x and robot 1 in pair range (floats)."""
    ev = two_ev
    rng = np.random.default_rng(0)
    n = 64
    x = np.array(ev.region.disc_center) + rng.uniform(-0.3, 0.3, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    u = np.stack([np.cos(ang), np.sin(ang)], 1)
    q0 = x + rng.uniform(0.2, 1.5, n)[:, None] * u
    q1 = q0 + rng.uniform(2.5, 3.8, n)[:, None] * u
    Z = np.hstack([_newton(ev, np.hstack([q0, q1]), x, KAPPA), x])
    V = ev.pieces_at(Z)
    sel, inv = ev.point_selectors(np.zeros(n, dtype=np.int64))
    F = np.stack(compose.field(ev.layout, V, KAPPA, sel, inv), 1)
    G, _ = ev.constraints(Z, Z)
    P = ev.region.n_pairs
    ok = (np.linalg.norm(F, axis=1) < 1e-8) & np.all(G[:, :P] > 0, 1) & (G[:, P] >= 0)
    rho = np.linalg.norm(Z[:, :2] - Z[:, 4:], axis=1)
    pts = Z[ok & (rho < 2.0)]
    assert len(pts) >= 3
    return pts[:3]


def _cone_at(model, point, j, kappa=KAPPA):
    T = cone_layout(model)
    f = sp.lambdify([*model.q, *model.x], [expand_units(e) for e in T.exprs], "mpmath")
    v = [mpmath.mpf(e) for e in f(*point)]
    return cone_quad(T, j, v, mpmath.mpf(kappa), mpmath.mpf, lambda a: a), v[0]


def _tangential_curvature(psi, point, j):
    """``t^T hess psi t`` (psi's second derivative along p + s t), ``t = A e_j``."""
    n = len(point) - 2
    a = (point[2 * j] - point[n], point[2 * j + 1] - point[n + 1])
    r = mpmath.sqrt(a[0] ** 2 + a[1] ** 2)
    t = [mpmath.mpf(0)] * n
    t[2 * j], t[2 * j + 1] = -a[1] / r, a[0] / r
    return mpmath.diff(lambda s: psi(*[point[i] + s * t[i] for i in range(n)], *point[n:]), 0, 2)


def test_substituted_form_is_the_tangential_curvature_at_critical_points(two, psi_fns,
                                                                         cone_criticals):
    psi, grad = psi_fns
    m = two.model
    with mpmath.workdps(50):
        for z in cone_criticals:
            x = [_mp(v) for v in z[4:]]
            q = mpmath.findroot(lambda *q, x=x: grad(*q, *x), [_mp(v) for v in z[:4]])
            p = [*q, *x]
            assert max(abs(g) for g in grad(*p)) < mpmath.mpf(10) ** -40
            E, J = _cone_at(m, p, 0)
            ref = _tangential_curvature(psi, p, 0) * KAPPA * J * J
            assert ref < 0
            assert abs(E - ref) < mpmath.mpf(10) ** -30 * (1 + abs(ref))
        # away from critical points the substituted form is not the curvature
        p = [_mp(v) for v in (3.9, -0.6, 6.5, -3.2, 3.0, 0.1)]
        E, J = _cone_at(m, p, 0)
        ref = _tangential_curvature(psi, p, 0) * KAPPA * J * J
        assert abs(E - ref) > mpmath.mpf(10) ** -3 * abs(ref)


def test_one_robot_form_is_the_tangential_curvature_everywhere():
    """Without a pair term nothing is substituted: E = t^T (kappa J^2 hess psi) t at any point."""
    from canav_verify.scenarios import load_scenario

    m = prepare(load_scenario("paper-fig2")).model
    pm = psi_model(m)
    psi = sp.lambdify([*m.q, *m.x], expand_units(pm.psi).subs(pm.kappa, 10), "mpmath")
    with mpmath.workdps(50):
        p = [_mp(v) for v in (-12.5, 26.0, -12.0, 25.5)]
        E, J = _cone_at(m, p, 0, kappa=10.0)
        ref = _tangential_curvature(psi, p, 0) * 10 * J * J
        assert abs(E - ref) < mpmath.mpf(10) ** -30 * (1 + abs(ref))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_cone_point_is_never_a_local_minimum(two, psi_fns, seed):
    """At q_0 = x psi's one-sided rate along d is ``-2 w r_s / J + grad_0 (psi - f_0/J) . d``
    (w = 1, r_s = 3 here), so along the steepest of 32 sampled directions (within 0.1 rad of
    the smooth part's descent) psi falls at nearly ``2 w r_s / J`` or faster."""
    psi, _ = psi_fns
    m = two.model
    rng = np.random.default_rng(seed)
    x = np.array([3.0, 0.0]) + rng.uniform(-0.4, 0.4, 2)
    q1 = x + rng.uniform(2.3, 6.0) * np.array([np.cos(a := rng.uniform(0, 6.3)), np.sin(a)])
    with mpmath.workdps(50):
        p = [_mp(v) for v in (*x, *q1, *x)]
        h = mpmath.mpf(10) ** -25
        base = psi(*p)
        Jv = sp.lambdify([*m.q, *m.x], m.J, "mpmath")(*p)
        rates = []
        for ang in np.linspace(0.0, 2 * np.pi, 33)[:-1]:
            d = (mpmath.cos(ang), mpmath.sin(ang))
            moved = [p[0] + h * d[0], p[1] + h * d[1], *p[2:]]
            rates.append((psi(*moved) - base) / h)
        assert min(rates) <= -2 * 3 / Jv * (1 - mpmath.mpf(10) ** -3)


def _record_around(ev, point, width, code=SADDLE_CONE, robot=0):
    """An inconclusive record whose only closed leaf is a box of side <= width holding point."""
    w = np.zeros(robot + 1)
    w[robot] = 1.0
    return record_around(ev, point, width, code, w, kappa=KAPPA, delta=DELTA)


@pytest.fixture(scope="module")
def cone_record(two_ev):
    """A box holding J's cone point q_0 = x (robot 1 beyond r_s, where robot 1's tangent curves
    up), closed by the claim's float enclosure; no fixed-direction or angular form closes it."""
    x = np.array([3.0, 0.0]) + 1e-3
    z = np.array([*x, *(x + [4.5, 0.5]), *x])
    record, lo, hi = _record_around(two_ev, z, 0.05)
    assert np.all(lo[:2] - hi[4:] < 0) and np.all(hi[:2] - lo[4:] > 0)
    v = two_ev.cone_pieces(lo[None], hi[None])
    E = cone_quad(two_ev.cone, 0, v, KAPPA, lambda a: Interval(np.asarray(a), np.asarray(a)),
                  lambda y: Interval(np.asarray(y.hi), np.asarray(y.hi)))
    assert E.hi[0] < 0
    return record


def test_cone_leaf_rechecks_in_arb_and_in_the_fast_pass(two, cone_record):
    assert_leaves_recheck(cone_record, two, SADDLE_CONE, kappa=KAPPA, delta=DELTA)



def test_altered_cone_leaves_are_rejected(two, cone_record):
    tree = NavigationTree.from_dict(cone_record["tree"])
    claims = np.array(tree.claims)
    k = int(np.flatnonzero(claims == SADDLE_CONE)[0])
    for other in (SADDLE, SADDLE_RADIAL, SADDLE_ANGULAR):
        c = claims.copy()
        c[k] = other
        assert recheck_navigation(_tampered(cone_record, claims=c), two)
    for bad in ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 1e-3, 0.0], [1.0, 1.0, 0.0, 0.0]):
        assert recheck_navigation(_tampered(cone_record, vectors=np.array([bad])), two)
    # robot 0's side of the root 1.5 times as long, downwards: the leaf moves robot 0's box to
    # about (-2.5, -4.5), 8 m from x (past r_s, inside the workspace, off the other robot)
    root_lo = np.array(tree.root_lo)
    root_lo[:2] -= 0.5 * (np.array(tree.root_hi)[:2] - root_lo[:2])
    assert recheck_navigation(_tampered(cone_record, root_lo=root_lo), two)
    assert recheck_navigation(_tampered(cone_record, masks=np.array([1])), two)


def test_cone_claim_closes_boxes_holding_the_cone_point(two, two_ev):
    """Boxes of side 0.05 m holding q_0 = x (robot 1 in pair range): the float enclosure and the
    arb re-check prove the claim, the angular form turning robot 0 alone does not."""
    ev = two_ev
    x = np.array([3.0, 0.0])
    pts = np.array([[*x, *(x + [3.0, 0.5]), *x], [*x, *(x + [-1.0, -3.1]), *x]])
    lo, hi = pts - 0.025, pts + 0.025
    v = ev.cone_pieces(lo, hi)
    E = cone_quad(ev.cone, 0, v, KAPPA, lambda a: Interval(np.asarray(a), np.asarray(a)),
                  lambda y: Interval(np.asarray(y.hi), np.asarray(y.hi)))
    assert np.all(E.hi < 0)
    ch = _Checker(ev.region)
    from canav_verify.checker.navigation_replay import _Ball
    for i in range(2):
        assert ch.saddle_cone(_Ball, lo[i], hi[i], KAPPA, [1.0, 0.0, 0.0, 0.0], 0)
        assert not ch.saddle_angular(_Ball, lo[i], hi[i], KAPPA, [1.0, 0.0, 0.0, 0.0], 0)


def test_every_critical_point_in_a_cone_leaf_is_a_saddle(two_ev, psi_fns, cone_criticals):
    """Boxes of side 0.1 m placed at random around numerical critical points of the cone family:
    those the prover's batch closes by the claim hold critical points whose tangential curvature
    (psi along the line, 50 digits) is negative, as the claim says."""
    psi, _ = psi_fns
    ev = two_ev
    rng = np.random.default_rng(3)
    Z = np.repeat(cone_criticals, 8, axis=0)
    lo = Z - rng.uniform(0.0, 0.1, Z.shape)
    hi = lo + 0.1
    cl = close_batch(ev, lo, hi, KAPPA, saddle_width=1.0)
    leaves = np.flatnonzero(cl.code == SADDLE_CONE)
    assert leaves.size >= 4
    for i in leaves:
        j = int(np.argmax(cl.vector[i]))
        with mpmath.workdps(50):
            assert _tangential_curvature(psi, [_mp(v) for v in Z[i]], j) < 0


def test_saddle_codes_include_the_cone_claim():
    assert SADDLE_CONE in SADDLES


def test_a_cone_leaf_at_the_pair_shell_is_recorded_with_mask_0(two, two_ev):
    """Robot 1 just off the robot-robot shell (beta'_01 small on the box: the shell mask has its
    bit): the claim closes the box without scaling, so its leaf records mask 0 and re-checks."""
    from canav_verify.navigation import closing

    ev = two_ev
    x = np.array([3.0, 0.0]) + 1e-3
    z = np.array([*x, *(x + [2.04, 0.0]), *x])
    record, lo, hi = _record_around(ev, z, 0.1)
    GLO, GHI = ev.constraints(lo[None], hi[None])
    mask = closing._masks(GLO, GHI, ev.region.n_pairs)
    assert mask[0] & 1 and GLO[0, 0] > 0  # pair (0, 1) is small here, the box in the region
    code = np.full(1, closing.OPEN, dtype=np.uint8)
    vector = np.zeros((1, 4))
    one = np.zeros(1, dtype=np.int64)
    closing._cone_saddle(ev, one, one, lo[None], hi[None], KAPPA, code, vector, mask)
    assert int(code[0]) == SADDLE_CONE and int(mask[0]) == 0 and list(vector[0]) == [1, 0, 0, 0]
    assert recheck_navigation(record, two) == []


@pytest.mark.slow
def test_a_prover_run_on_a_small_world_rechecks_and_uses_the_claim(two, psi_fns):
    """A prover run on the two-robot world: the record re-checks, the claim closes leaves, and at
    critical points Newton finds in those leaves the tangential curvature is negative."""
    from canav_verify.navigation.prover import prove_navigation

    psi, _ = psi_fns
    r = prove_navigation(two, kappa=KAPPA, delta=DELTA, budget_s=60, max_boxes=2_000_000)
    assert recheck_navigation(r.record, two) == []
    tree = NavigationTree.from_dict(r.record["tree"])
    lo, hi, _ = tree.boxes()
    claims = np.asarray(tree.claims)
    rows = np.cumsum((claims == 1) | np.isin(claims, SADDLES)) - 1
    leaves = np.flatnonzero(claims == SADDLE_CONE)
    assert leaves.size > 0
    ev = ClaimEvaluators(navigation_region(two, delta=DELTA))
    rng = np.random.default_rng(5)
    pick = rng.choice(leaves, size=min(200, leaves.size), replace=False)
    s = rng.uniform(lo[pick], hi[pick])
    Q = _newton(ev, s[:, :4], s[:, 4:], KAPPA)
    Z = np.hstack([Q, s[:, 4:]])
    V = ev.pieces_at(Z)
    sel, inv = ev.point_selectors(np.zeros(len(Z), dtype=np.int64))
    F = np.stack(compose.field(ev.layout, V, KAPPA, sel, inv), 1)
    inside = np.all((Z >= lo[pick]) & (Z <= hi[pick]), 1) & (np.linalg.norm(F, axis=1) < 1e-8)
    for i in np.flatnonzero(inside):
        j = int(np.argmax(tree.vectors[rows[pick[i]]]))
        with mpmath.workdps(50):
            assert _tangential_curvature(psi, [_mp(v) for v in Z[i]], j) < 0
