"""The claim no_critical_hc4: HC4 over the critical equations empties boxes with no critical point.

Known answers derived independently of the contractors: critical points of psi refined at 50
digits (mpmath's findroot on SymPy's grad psi, units expanded) are never in a box the prover's
HC4 or either checker HC4 (directed rounding, arb) empties, however small the box around them;
boxes moved away from them are emptied (so the test can fail); a record closing a box by the
claim re-checks in arb and in the fast pass, and the same box with another claim, a claim moved
to a box holding a critical point or a cone point, is rejected.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from nav_worlds import assert_leaves_recheck, record_around, world_toml
from nav_worlds import tampered as _tampered

from canav_verify.checker.navigation_hc4 import CriticalCheck
from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.navigation.critical_hc4 import unit_args_clear, unit_arguments
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.minimum_witness import critical_points
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    OUTSIDE,
    UNDECIDED,
    NavigationTree,
)
from canav_verify.pipeline import prepare
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.psi import psi_model
from canav_verify.workspace import loads_workspace

KAPPA = 3.0
DELTA = 0.5


def _two(seed: int) -> str:
    rng = np.random.default_rng(seed)
    obst = [((round(float(rng.uniform(-8, -3)), 3), round(float(rng.uniform(-5, 5)), 3)),
             round(float(rng.uniform(1.0, 2.0)), 3))]
    return world_toml(name=f"hc4-{seed}", robots=[(-2.0, -2.0), (-2.0, 2.0)], obstacles=obst,
                      target=(3.0, 0.0), radius=15.0, kappa=KAPPA, delta=DELTA)


def _one(seed: int) -> str:
    rng = np.random.default_rng(seed)
    r = round(float(rng.uniform(3.0, 6.0)), 3)
    return world_toml(name=f"hc4-one-{seed}", robots=[(-12.0, 0.0)],
                      obstacles=[((0.0, round(float(rng.uniform(-1, 1)), 3)), r)],
                      target=(12.0, 0.0), radius=20.0, kappa=1.5, delta=DELTA)


def _mp(a):
    r = sp.Rational(float(a))
    return mpmath.mpf(r.p) / r.q


def _refined(prepared, ev, kappa, seed, most):
    """Critical points of psi with J >= delta (numerical search), refined at 50 digits; each
    as the float point (q, x) with the refined q and its 50-digit residual."""
    m = prepared.model
    pm = psi_model(m)
    psi = expand_units(pm.psi).subs(pm.kappa, sp.Rational(kappa))
    grad = sp.lambdify([*m.q, *m.x], [sp.diff(psi, v) for v in m.q], "mpmath")
    out = []
    with mpmath.workdps(50):
        for c in critical_points(ev, kappa, seed=seed, starts=16)[:most]:
            x = [_mp(v) for v in c.x]
            try:
                q = mpmath.findroot(lambda *q, x=x: grad(*q, *x), [_mp(v) for v in c.q])
            except (ValueError, ZeroDivisionError):
                continue
            q = [q] if not isinstance(q, mpmath.matrix) else list(q)
            res = max(abs(g) for g in grad(*q, *x))
            if res < mpmath.mpf(10) ** -40:
                out.append(np.array([float(v) for v in (*q, *x)]))
    return out


def _boxes_around(p, rng, n):
    """``n`` boxes holding the point p (float ends widened by an ulp), sides 1e-7 .. 1."""
    w = 10.0 ** rng.uniform(-7, 0, (n, 1)) * rng.uniform(0.3, 1.0, (n, p.size))
    a = rng.uniform(0.0, 1.0, (n, p.size))
    lo = np.nextafter(p - a * w, -np.inf)
    hi = np.nextafter(p + (1 - a) * w, np.inf)
    return lo, hi


def _soundness(text, seed, n_boxes, most=None):
    prepared = prepare(loads_workspace(text))
    kappa = prepared.workspace.navigation.kappa
    region = navigation_region(prepared, delta=DELTA)
    ev = ClaimEvaluators(region)
    chk = CriticalCheck(region, kappa)
    pts = _refined(prepared, ev, kappa, seed, most)
    assert pts, "the world needs a critical point with J >= delta"
    rng = np.random.default_rng(seed)
    moved_empty = 0
    for p in pts:
        lo, hi = _boxes_around(p, rng, n_boxes)
        clear = unit_args_clear(lo, hi, region)
        assert clear.any()
        assert not ev.critical_empty(lo, hi, kappa).any()
        assert not chk.prove_batch(lo, hi).any()
        for k in np.flatnonzero(clear)[:2]:
            assert not chk.prove_one(lo[k], hi[k])
        # the same boxes moved off the point by 3 of their widths: some are emptied
        shift = 3.0 * (hi - lo) * rng.choice([-1.0, 1.0], lo.shape)
        moved_empty += int(ev.critical_empty(lo + shift, hi + shift, kappa).sum())
    return moved_empty


@pytest.mark.parametrize("maker, seed", [(_two, 0), (_one, 0)])
def test_no_box_holding_a_critical_point_is_emptied(maker, seed):
    assert _soundness(maker(seed), seed, 24, most=3) > 0


@pytest.mark.slow
@pytest.mark.parametrize("maker, seed", [(_two, 1), (_two, 2), (_two, 3), (_one, 1), (_one, 2)])
def test_no_box_holding_a_critical_point_is_emptied_more_worlds(maker, seed):
    assert _soundness(maker(seed), seed, 64) > 0


def test_unit_arguments_are_the_cone_and_pair_vectors():
    prepared = prepare(loads_workspace(_two(0)))
    region = navigation_region(prepared, delta=DELTA)
    # (q0 - x), (q0 - q1), (q1 - x): dimensions q0x q0y q1x q1y xx xy
    assert set(unit_arguments(region)) == {((0, 4), (1, 5)), ((0, 2), (1, 3)), ((2, 4), (3, 5))}
    lo = np.array([[0.0, 0.0, 5.0, 5.0, 2.0, 2.0], [0.0, 0.0, 5.0, 5.0, 0.5, 0.5]])
    hi = lo + 1.0
    # box 0: every difference excludes 0; box 1: q0 - x may vanish
    assert unit_args_clear(lo, hi, region).tolist() == [True, False]


@pytest.fixture(scope="module")
def two():
    return prepare(loads_workspace(_two(0)))


@pytest.fixture(scope="module")
def two_ev(two):
    return ClaimEvaluators(navigation_region(two, delta=DELTA))


@pytest.fixture(scope="module")
def hc4_record(two_ev):
    """A box J >= delta with robot 1 on its sensing ring, where the claim's HC4 empties it."""
    ev = two_ev
    rng = np.random.default_rng(5)
    x = np.array(ev.region.disc_center)
    for _ in range(400):
        z = np.concatenate([x + rng.uniform(-6, 6, 2), x + rng.uniform(-6, 6, 2), x])
        rec, lo, hi = _hc4_around(ev, z, 0.25)
        if not unit_args_clear(lo[None], hi[None], ev.region)[0]:
            continue
        G, _ = ev.constraints(lo[None], hi[None])
        if G[0, ev.region.n_pairs] <= 0:
            continue  # J >= delta certainly false there: claim (a) would take it
        if ev.critical_empty(lo[None], hi[None], KAPPA)[0]:
            return rec, lo, hi
    raise AssertionError("no box the claim closes")


def _hc4_around(ev, z, width):
    """record_around's record with its closed leaf's claim no_critical_hc4 (no vector, mask)."""
    rec, lo, hi = record_around(ev, z, width, NO_CRITICAL, [1.0], kappa=KAPPA, delta=DELTA)
    t = NavigationTree.from_dict(rec["tree"])
    claims = np.where(t.claims == NO_CRITICAL, NO_CRITICAL_HC4, t.claims)
    return _tampered(rec, claims=claims, vectors=np.zeros((0, t.vectors.shape[1])),
                     masks=[]), lo, hi


def test_hc4_leaf_rechecks_in_arb_and_in_the_fast_pass(two, hc4_record):
    rec, _, _ = hc4_record
    assert_leaves_recheck(rec, two, NO_CRITICAL_HC4, kappa=KAPPA, delta=DELTA)


def test_altered_hc4_leaves_are_rejected(two, two_ev, hc4_record):
    rec, lo, hi = hc4_record
    tree = NavigationTree.from_dict(rec["tree"])
    k = int(np.flatnonzero(tree.claims == NO_CRITICAL_HC4)[0])
    # the same box claimed outside (constraint J >= delta): refused
    claims = np.array(tree.claims)
    claims[k] = OUTSIDE
    bad = _tampered(rec, claims=claims, constraint=[two_ev.region.n_pairs])
    assert recheck_navigation(bad, two) != []
    # the claim moved to the first split's other half (half the root box, which holds
    # critical points; the leaf of smallest id): refused
    claims = np.array(tree.claims)
    claims[k], claims[0] = claims[0], NO_CRITICAL_HC4
    moved = _tampered(rec, claims=claims)
    t1 = NavigationTree.from_dict(moved["tree"])
    lo1, hi1, _ = t1.boxes(t1.claims == NO_CRITICAL_HC4)
    assert not two_ev.critical_empty(lo1, hi1, KAPPA)[0]
    assert recheck_navigation(moved, two) != []
    # the box's last split along another side: another box, accepted only if the checker's own
    # contraction empties that box
    dims = np.array(tree.split_dim)
    dims[-1] = (dims[-1] + 2) % tree.dim
    other = _tampered(rec, split_dim=dims)
    t2 = NavigationTree.from_dict(other["tree"])
    lo2, hi2, _ = t2.boxes(t2.claims == NO_CRITICAL_HC4)
    assert not np.array_equal(lo2[0], lo) or not np.array_equal(hi2[0], hi)
    chk = CriticalCheck(two_ev.region, KAPPA)
    assert (recheck_navigation(other, two) == []) == chk.prove_one(lo2[0], hi2[0])


def test_a_box_holding_a_cone_point_is_refused(two, two_ev):
    """The claim is not offered where a unit vector of grad J may be 0/0 (q_0 = x in the box),
    and the re-check refuses it there."""
    x = np.array(two_ev.region.disc_center) + 1e-3
    z = np.array([*x, *(x + [4.5, 0.5]), *x])
    rec, lo, hi = _hc4_around(two_ev, z, 0.05)
    assert not unit_args_clear(lo[None], hi[None], two_ev.region)[0]
    assert recheck_navigation(rec, two) != []


def test_prover_runs_record_the_claim_and_recheck(two):
    """A short run on the two-robot world: some leaves close by the claim, none by claim (b)'s
    code with HC4's data, and the (inconclusive or holding) record re-checks."""
    from canav_verify.navigation.prover import prove_navigation

    r = prove_navigation(two, kappa=KAPPA, delta=DELTA, budget_s=20, max_boxes=20_000)
    assert r.counts["no_critical_hc4"] > 0
    assert r.counts["no_critical_point"] > 0
    tree = NavigationTree.from_dict(r.record["tree"])
    assert tree.vectors.shape[0] == r.counts["no_critical_point"] + sum(
        v for k, v in r.counts.items() if "saddle" in k)
    assert recheck_navigation(r.record, two) == []
    assert NO_CRITICAL != NO_CRITICAL_HC4


def test_the_moving_target_condition_off_the_saddles_covers_the_hc4_leaves():
    """The moving-target condition on F3 minus the saddle boxes lists every leaf free of
    critical points, the HC4 claim's too, and its record re-checks (a fresh NF record of
    ref-one-robot-certified-moving, which has HC4 leaves); listing them is required."""
    import json
    from pathlib import Path

    from canav_verify.certificates.conditions import moving_off_saddle as OS
    from canav_verify.certificates.conditions import moving_target as MT
    from canav_verify.checker import moving_off_saddle_replay as RP
    from canav_verify.navigation.prover import prove_navigation
    from canav_verify.scenarios import load_scenario

    name = "ref-one-robot-certified-moving"
    p = prepare(load_scenario(name))
    c = p.workspace.certification
    cert = json.loads((Path(__file__).resolve().parents[1] / "certificates" / name /
                       "certificate.json").read_text())
    kw = dict(j_floor=MT.J_floor(p, c.delta), delta=c.delta, epsilon=c.epsilon,
              grad_floor=float(cert["quantities"]["inf_grad_J"]["lower"]))
    nav = prove_navigation(p, kappa=p.workspace.navigation.kappa, delta=c.delta,
                           max_boxes=3_000).record
    tree = NavigationTree.from_dict(nav["tree"])
    assert np.any(tree.claims == NO_CRITICAL_HC4)
    rec, _, _ = OS.off_saddle(p, nav, budget_s=30.0, max_boxes=4_000, **kw)
    kappa = p.workspace.navigation.kappa
    assert RP.recheck_off_saddle(rec, nav, p, kappa=kappa, **kw) == ""
    # the same record against the NF record with one HC4 leaf relabelled undecided: refused
    claims = np.array(tree.claims)
    claims[np.flatnonzero(claims == NO_CRITICAL_HC4)[0]] = UNDECIDED
    bad = _tampered(nav, claims=claims)
    assert RP.recheck_off_saddle(rec, bad, p, kappa=kappa, **kw) != ""
