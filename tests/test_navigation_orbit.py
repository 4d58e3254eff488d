"""The angular saddle claim ``saddle_angular`` (canav_verify.navigation.angular).

Known answers derived independently of the composition: the second derivative of psi along the
turn of the robots about x (SymPy's psi composed with the rotation, differentiated by mpmath at
50 digits) equals the closed form ``Q_w``; at a critical point it equals ``eta^T hess psi eta``
(SymPy's own Hessian); a rigid rotation keeps every robot-robot distance (the identities the
closed form uses). A record closing a box around J's collinear saddle by the claim re-checks in
arb and in the fast pass, and altering its box, claim code or weights is rejected.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from nav_worlds import assert_leaves_recheck, record_around, world_toml
from nav_worlds import tampered as _tampered

from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.intervals.arith import Interval
from canav_verify.navigation.angular import (
    angular_layout,
    angular_quad,
    in_target_frame,
    turn_field,
)
from canav_verify.navigation.closing import angular_weights
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.minimum_witness import critical_points
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_RADIAL,
    SADDLES,
    NavigationTree,
)
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.psi import psi_model
from canav_verify.workspace import loads_workspace

TWO_OBSTACLE = (-6.0, 5.0)
TWO = world_toml(name="orbit-two", robots=[(-2.0, -2.0), (-2.0, 2.0)],
                 obstacles=[(TWO_OBSTACLE, 1.5)], target=(3.0, 0.0), radius=15.0, kappa=6.0,
                 description="two robots, one obstacle")
KAPPA = 6.0
DELTA = 0.5


@pytest.fixture(scope="module")
def two():
    return prepare(loads_workspace(TWO))


@pytest.fixture(scope="module")
def two_ev(two):
    return ClaimEvaluators(navigation_region(two, delta=DELTA))


@pytest.fixture(scope="module")
def collinear(two_ev):
    """A numerical saddle of J's collinear family: the robots nearly in line with x (the
    obstacle and R' break the symmetry slightly), J's pair term active (``r_12 < d = 4``)."""
    for c in critical_points(two_ev, KAPPA, starts=16, seed=0):
        q, x = np.array(c.q).reshape(2, 2), np.array(c.x)
        a, b = q[0] - x, q[1] - x
        cross = abs(a[0] * b[1] - a[1] * b[0]) / (np.linalg.norm(a) * np.linalg.norm(b))
        if c.index == 1 and cross < 0.05 and np.linalg.norm(a - b) < 4.0:
            return c
    pytest.fail("no collinear saddle found")


def _turned_psi(model, kappa, point, w):
    """psi(c(s)) with c turning robot j by s w_j about x, as a function of s (mpmath)."""
    pm = psi_model(model)
    psi = expand_units(pm.psi).subs(pm.kappa, sp.Rational(kappa))
    s = sp.Symbol("s")
    sub = {model.x[0]: point[-2], model.x[1]: point[-1]}
    for j in range(model.N):
        qx, qy = model.robot(j)
        ax, ay = point[2 * j] - point[-2], point[2 * j + 1] - point[-1]
        c, sn = sp.cos(s * w[j]), sp.sin(s * w[j])
        sub[qx] = point[-2] + c * ax - sn * ay
        sub[qy] = point[-1] + sn * ax + c * ay
    return sp.lambdify(s, psi.subs(sub), "mpmath")


def _closed_form(model, kappa, point, w):
    T = angular_layout(model)
    f = sp.lambdify([*model.q, *model.x], list(T.exprs), "mpmath")
    v = f(*[mpmath.mpf(sp.Rational(a).p) / sp.Rational(a).q if isinstance(a, sp.Rational)
            else mpmath.mpf(a) for a in point])
    P, S = angular_quad(T, v, mpmath.mpf(kappa), [mpmath.mpf(a) for a in w], mpmath.mpf)
    return P - S * S


@pytest.mark.parametrize("w", [(1.0, 1.0), (-0.7, 0.75), (0.0, 1.0)])
def test_closed_form_is_psi_s_second_derivative_along_the_turn(two, w):
    m = two.model
    point = [sp.Rational(v) for v in ("4.5", "-1.25", "7.75", "-2.5", "3.25", "0.125")]
    with mpmath.workdps(50):
        ref = mpmath.diff(_turned_psi(m, KAPPA, point, w), 0, 2)
        got = _closed_form(m, KAPPA, point, w)
        assert abs(got - ref) < mpmath.mpf(10) ** -35 * (1 + abs(ref))


def test_one_robot_orbit_is_log_beta_convexity():
    """For one robot the claim is ``d^2/dt^2 log beta'(R_t q) > 0`` (no pair term)."""
    m = prepare(load_scenario("paper-fig2")).model
    T = angular_layout(m)
    assert T.pairs == () and len(T.factors) == len(m.pair_keys)
    point = [sp.Rational(v) for v in ("-12.5", "26", "20", "0.5")]
    with mpmath.workdps(50):
        ref = mpmath.diff(_turned_psi(m, 10, point, (1.0,)), 0, 2)
        assert abs(_closed_form(m, 10, point, (1.0,)) - ref) < mpmath.mpf(10) ** -35


def test_a_rigid_turn_keeps_robot_distances_and_sensing_terms(two):
    m = two.model
    qi, qj = m.robot(0), m.robot(1)
    D = (qi[0] - qj[0]) ** 2 + (qi[1] - qj[1]) ** 2
    s = turn_field(m, 0, D)
    assert sp.expand(s + turn_field(m, 1, D)) == 0
    assert sp.expand(turn_field(m, 0, s) + turn_field(m, 1, s)) == 0
    assert sp.expand(turn_field(m, 1, turn_field(m, 1, D)) - turn_field(m, 0, s)) == 0
    r2 = (qi[0] - m.x[0]) ** 2 + (qi[1] - m.x[1]) ** 2
    assert turn_field(m, 0, r2) == 0 and turn_field(m, 1, r2) == 0


def test_target_frame_pieces_are_equal_to_the_expanded_ones(two):
    m = two.model
    T = angular_layout(m)
    for e in T.exprs:
        if e.is_polynomial(*m.q, *m.x):
            assert sp.expand(in_target_frame(m, e) - e) == 0


def test_collinear_saddle_is_negative_along_the_counter_rotation(two, two_ev, collinear):
    """eta^T hess psi eta (SymPy's Hessian, 50 digits) < 0 with eta the recorded-weight turn,
    and equal to Q_w; the rigid orbit is a positive direction there (measured, README)."""
    m, c = two.model, collinear
    z = np.array([*c.q, *c.x])
    w = angular_weights(two_ev, z[None], KAPPA)[0]
    assert w[0] * w[1] < 0  # the robots turn in opposite senses
    pm = psi_model(m)
    psi = sp.lambdify([*m.q, *m.x], expand_units(pm.psi).subs(pm.kappa, sp.Rational(KAPPA)),
                      "mpmath")
    with mpmath.workdps(50):
        p = [mpmath.mpf(float(v)) for v in z]
        eta = []
        for j in range(2):
            a = (p[2 * j] - p[4], p[2 * j + 1] - p[5])
            eta += [-mpmath.mpf(w[j]) * a[1], mpmath.mpf(w[j]) * a[0]]
        # eta^T hess psi eta: psi's second derivative along the straight line p + s eta
        quad = mpmath.diff(lambda s: psi(*[p[i] + s * eta[i] for i in range(4)], p[4], p[5]),
                           0, 2)
        assert quad < 0
        # at a (numerical) critical point it is the closed form's W W psi
        assert float(quad) == pytest.approx(float(_closed_form(m, KAPPA, p, w)), rel=1e-6)
        assert _closed_form(m, KAPPA, p, (1.0, 1.0)) > 0


def _record_around(ev, point, width, w, code=SADDLE_ANGULAR):
    """An inconclusive record whose only closed leaf is a box of side <= width holding point."""
    return record_around(ev, point, width, code, w, kappa=KAPPA, delta=DELTA)


@pytest.fixture(scope="module")
def saddle_record(two_ev, collinear):
    z = np.array([*collinear.q, *collinear.x])
    w = angular_weights(two_ev, z[None], KAPPA)[0]
    record, lo, hi = _record_around(two_ev, z, 0.02, w)
    # the prover's float-interval enclosure closes the box
    T = two_ev.angular
    v = two_ev.angular_pieces(lo[None], hi[None])
    P, S = angular_quad(T, v, KAPPA, [np.array([a]) for a in w],
                        lambda a: Interval(np.asarray(a), np.asarray(a)))
    lb = 0.0 if S.lo[0] <= 0 <= S.hi[0] else min(S.lo[0] ** 2, S.hi[0] ** 2)
    assert P.hi[0] - lb < 0
    return record, w, z


def test_angular_leaf_rechecks_in_arb_and_in_the_fast_pass(two, saddle_record):
    record, _, _ = saddle_record
    assert_leaves_recheck(record, two, SADDLE_ANGULAR, kappa=KAPPA, delta=DELTA)



def test_altered_angular_leaves_are_rejected(two, saddle_record):
    record, w, _ = saddle_record
    tree = NavigationTree.from_dict(record["tree"])
    claims = np.array(tree.claims)
    k = int(np.flatnonzero(claims == SADDLE_ANGULAR)[0])
    for other in (SADDLE, SADDLE_RADIAL):
        c = claims.copy()
        c[k] = other
        assert recheck_navigation(_tampered(record, claims=c), two)
    vec = np.array(tree.vectors)
    for bad in (np.zeros_like(vec), vec * np.array([1.0, -1.0, 0.0, 0.0]),
                vec + np.array([0.0, 0.0, 1e-3, 0.0])):
        assert recheck_navigation(_tampered(record, vectors=bad), two)
    # the box: a root twice as large doubles the leaf and moves it away from the saddle
    root_hi = np.array(tree.root_hi) + (np.array(tree.root_hi) - np.array(tree.root_lo))
    assert recheck_navigation(_tampered(record, root_hi=root_hi), two)
    assert recheck_navigation(_tampered(record, masks=np.array([1])), two)


def _world_with_obstacle(seed):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-8.0, 8.0, size=2)
    while min(np.hypot(*(c - p)) for p in ([3.0, 0.0], [-2.0, -2.0], [-2.0, 2.0])) < 5.0:
        c = rng.uniform(-8.0, 8.0, size=2)
    text = world_toml(name="orbit-two", robots=[(-2.0, -2.0), (-2.0, 2.0)],
                      obstacles=[((round(c[0], 3), round(c[1], 3)), 1.5)], target=(3.0, 0.0),
                      radius=15.0, kappa=6.0)
    return prepare(loads_workspace(text))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_every_angular_leaf_is_negative_at_sampled_points_at_50_digits(seed, monkeypatch):
    """Prover runs on random two-robot worlds: at points of the leaves closed by the claim,
    psi's second derivative along the recorded turn (SymPy + mpmath, not the composition) < 0.
    The cone claim is off, so that the boxes it would close first exercise this claim too; the
    box budget, not the clock, stops the run (breadth first reaches the claim's box widths after
    about a million boxes on seed 2)."""
    from canav_verify.navigation import closing
    from canav_verify.navigation.prover import prove_navigation

    monkeypatch.setattr(closing, "CONE", False)
    monkeypatch.setattr(closing, "ANGULAR", True)  # (off by default where cone plans exist)
    prep = _world_with_obstacle(seed)
    r = prove_navigation(prep, kappa=KAPPA, delta=DELTA, budget_s=3600, max_boxes=1_500_000)
    assert recheck_navigation(r.record, prep) == []
    tree = NavigationTree.from_dict(r.record["tree"])
    lo, hi, _ = tree.boxes()
    claims = np.asarray(tree.claims)
    rows = np.cumsum((claims == 1) | np.isin(claims, SADDLES)) - 1
    leaves = np.flatnonzero(claims == SADDLE_ANGULAR)
    assert leaves.size > 0
    rng = np.random.default_rng(seed)
    m = prep.model
    for i in rng.choice(leaves, size=min(8, leaves.size), replace=False):
        w = tuple(float(v) for v in tree.vectors[rows[i], :2])
        z = rng.uniform(lo[i], hi[i])
        point = [sp.Rational(float(v)) for v in z]
        with mpmath.workdps(50):
            assert mpmath.diff(_turned_psi(m, KAPPA, point, w), 0, 2) < 0


def test_along_piece_is_e_j_dot_grad_j_j_and_tighter_than_expanded(two):
    """compose's ``e_j . grad_j J`` (term by term) equals the expanded form at points, and its
    enclosure at J's cone point with the other robot in pair range is the tighter one."""
    from canav_verify.navigation import compose
    from canav_verify.symbolic.functions import UnitX, UnitY

    m = two.model
    L = compose.piece_layout(m)
    syms = [*m.q, *m.x]
    rng = np.random.default_rng(3)
    for j in range(2):
        qj = m.robot(j)
        ux, uy = UnitX(qj[0] - m.x[0], qj[1] - m.x[1]), UnitY(qj[0] - m.x[0], qj[1] - m.x[1])
        g = m.grad_q_J_engine
        ref = sp.lambdify(syms, expand_units(ux * g[2 * j] + uy * g[2 * j + 1]), "mpmath")
        got = sp.lambdify(syms, expand_units(L.exprs[L.along[j]]), "mpmath")
        for _ in range(5):
            with mpmath.workdps(30):
                z = [mpmath.mpf(float(v)) for v in rng.uniform(-6, 6, size=6)]
                assert abs(got(*z) - ref(*z)) < mpmath.mpf(10) ** -20
    # the enclosure on a box at J's cone point of robot 0, robot 1 in pair range (r_12 ~ 3.6)
    from canav_verify.intervals.printer import interval_lambdify

    z = np.array([3.01, 0.02, 6.8, 0.0, 3.0, 0.0])
    box = [Interval(np.array([v - 0.04]), np.array([v + 0.04])) for v in z]
    qj = m.robot(0)
    ux, uy = UnitX(qj[0] - m.x[0], qj[1] - m.x[1]), UnitY(qj[0] - m.x[0], qj[1] - m.x[1])
    g = m.grad_q_J_engine
    expanded = sp.expand(sp.expand(ux * g[0] + uy * g[1]).subs(ux**2, 1 - uy**2))
    new, old = interval_lambdify(syms, [L.exprs[L.along[0]], expanded], name="along_t")(*box)
    assert float(new.hi[0]) < 0 <= float(old.hi[0])  # only the new one gives the radial sign
    assert float(new.lo[0]) >= float(old.lo[0])
