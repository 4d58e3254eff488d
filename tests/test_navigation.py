"""The navigation-function certificate NF(kappa, delta) (canav_verify.navigation).

Known answers: an empty one-robot world holds (J's only critical points off the ring are its
cone point, which the radial claims handle); paper-fig2 at kappa = 1 has a spurious local
minimum, re-proved here at 50 digits with SymPy's own derivatives of psi; records altered in any
leaf vector, mask, claim, box or witness are rejected by the arb re-check.
"""

from __future__ import annotations

import base64
import copy
import json
import subprocess
import sys

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from nav_worlds import world_toml

from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.navigation import closing, compose
from canav_verify.navigation.conditions import navigation_conditions
from canav_verify.navigation.kappa import find_kappa
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    NO_CRITICAL,
    OUTSIDE,
    SADDLE,
    NavigationTree,
    pack_field,
)
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.psi import check_psi_identities, psi_model
from canav_verify.workspace import loads_workspace


def world(obstacles=(), target=(4.0, 0.0), tr=1.0, start=(-10.0, 0.0), R=20.0):
    text = world_toml(name="nav-test", robots=[start], obstacles=obstacles, target=target,
                      target_radius=tr, radius=R, description="navigation test world")
    return prepare(loads_workspace(text))


@pytest.fixture(scope="module")
def empty():
    return world(target=(2.0, 0.0), tr=0.5, start=(-6.0, 0.0), R=10.0)


@pytest.fixture(scope="module")
def fig2():
    return prepare(load_scenario("paper-fig2"))


@pytest.fixture(scope="module")
def behind():
    return world(obstacles=(((0.0, 0.0), 6.0),), target=(12.0, 0.0), tr=0.5,
                 start=(-12.0, 0.0))


@pytest.fixture(scope="module")
def behind_holds(behind):
    # the angular and HC4 claims off: the tampering tests below alter natural saddle (c) and
    # fixed-vector leaves, which those claims would otherwise take (a box-only HC4 leaf still
    # re-proves on an altered box that holds no critical point; their own tests:
    # test_navigation_orbit.py, test_navigation_hc4.py)
    angular, closing.ANGULAR = closing.ANGULAR, False
    hc4, closing.HC4 = closing.HC4, False
    try:
        r = prove_navigation(behind, kappa=2.0, delta=0.5, budget_s=60, max_boxes=2_000_000)
    finally:
        closing.ANGULAR = angular
        closing.HC4 = hc4
    assert r.verdict == "holds"
    return r


@pytest.fixture(scope="module")
def fig2_fails(fig2):
    return prove_navigation(fig2, kappa=1.0, delta=1.0, budget_s=60)


# ---- the mathematics -----------------------------------------------------------------------
def test_psi_identities_hold(fig2):
    m = fig2.model
    pt = {m.q[0]: sp.Rational(-10), m.q[1]: sp.Rational(7), m.x[0]: sp.Rational(20),
          m.x[1]: sp.Rational(1, 3)}
    checks = check_psi_identities(m, pt)
    assert len(checks) == 3 and all(c.holds for c in checks)


def test_composed_pieces_equal_the_symbolic_scaled_forms(fig2):
    """compose.* (what prover and re-check evaluate) against PsiModel's SymPy forms."""
    m = fig2.model
    pm = psi_model(m)
    L = compose.piece_layout(m)
    syms = [*m.q, *m.x]
    kappa = 3.5
    pieces = sp.lambdify(syms, [expand_units(e) for e in L.exprs], "mpmath")
    pt = [mpmath.mpf(v) for v in (-10.5, 7.25, 20.0, 0.5)]
    V = pieces(*pt)
    subs = dict(zip(syms, [sp.Float(v, 30) for v in pt], strict=True)) | {pm.kappa: kappa}
    for mask in (0, 1, 5, 7):
        def sel(k, b, mask=mask):
            return b if mask >> k & 1 else 1.0

        def inv(k, b, mask=mask):
            return 1.0 if mask >> k & 1 else 1.0 / b

        F = compose.field(L, V, kappa, sel, inv)
        for c, e in enumerate(pm.field(mask)):
            ref = float(expand_units(e).evalf(30, subs=subs))
            assert float(F[c]) == pytest.approx(ref, rel=1e-12, abs=1e-9)
        C = compose.curvature(L, V, kappa, sel, inv)
        for key, e in pm.curvature(mask).items():
            ref = float(expand_units(e).evalf(30, subs=subs))
            assert float(C[key]) == pytest.approx(ref, rel=1e-11, abs=1e-6)
        R = compose.radial(L, V, kappa, sel, inv, 0)
        ref = float(expand_units(pm.radial(0, mask)).evalf(30, subs=subs))
        assert float(R) == pytest.approx(ref, rel=1e-12, abs=1e-9)


# ---- verdicts --------------------------------------------------------------------------------
def test_empty_world_holds_and_rechecks(empty):
    r = prove_navigation(empty, kappa=4.0, delta=0.5, budget_s=60)
    assert r.verdict == "holds" and r.status == "converged"
    assert r.counts["undecided"] == 0 and r.counts["no_critical_point"] > 0
    assert r.undecided_volume == 0.0
    assert all(c["index"] > 0 for c in r.critical_points)
    assert recheck_navigation(r.record, empty) == []


def test_spurious_minimum_fails_with_a_witness(fig2, fig2_fails):
    r = fig2_fails
    assert r.verdict == "fails" and r.status == "witness"
    assert r.witness["J"] >= 1.0
    assert recheck_navigation(r.record, fig2) == []
    # the same deployment at the scenario's kappa holds (issue 14: no minimum at kappa = 10)
    assert any(c["index"] == 0 for c in r.critical_points)


def test_witness_is_a_local_minimum_at_50_digits(fig2, fig2_fails):
    """SymPy's own derivatives of psi (not the composed forms), mpmath at 50 digits."""
    w = fig2_fails.record["witness"]
    m = fig2.model
    pm = psi_model(m)
    kappa = 1
    psi = expand_units(pm.psi).subs(pm.kappa, kappa)
    x = [float.fromhex(v) for v in w["x"]]
    psi = psi.subs({m.x[0]: sp.Rational(x[0]), m.x[1]: sp.Rational(x[1])})
    grad = [sp.diff(psi, v) for v in m.q]
    hess = [[sp.diff(g, v) for v in m.q] for g in grad]
    G = sp.lambdify(m.q, grad, "mpmath")
    H = sp.lambdify(m.q, hess, "mpmath")
    with mpmath.workdps(50):
        y = [mpmath.mpf(float.fromhex(v)) for v in w["y"]]
        root = mpmath.findroot(lambda *q: G(*q), y)
        root = [root[i] for i in range(len(y))]
        lo = [float.fromhex(v) for v in w["q_lo"]]
        hi = [float.fromhex(v) for v in w["q_hi"]]
        assert all(a <= r <= b for a, r, b in zip(lo, root, hi, strict=True))
        assert max(abs(g) for g in G(*root)) < mpmath.mpf(10) ** -40
        ev = mpmath.eigsy(mpmath.matrix(H(*root)))[0]
        assert min(ev) > 0


def test_tiny_budget_is_inconclusive_never_an_error(empty):
    r = prove_navigation(empty, kappa=4.0, delta=0.5, max_boxes=1, budget_s=10)
    assert r.verdict == "inconclusive" and r.status == "budget"
    assert r.undecided_volume > 0 and r.undecided_boxes
    assert recheck_navigation(r.record, empty) == []


def test_bad_arguments_name_the_parameter(empty):
    for kappa in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ArgumentError, match="kappa"):
            prove_navigation(empty, kappa=kappa, delta=0.5)
    with pytest.raises(ArgumentError, match="delta"):
        prove_navigation(empty, kappa=1.0, delta=0.0)
    with pytest.raises(ArgumentError, match="max_boxes"):
        prove_navigation(empty, kappa=1.0, delta=0.5, max_boxes=0)
    with pytest.raises(ArgumentError, match="kappa_hi"):
        find_kappa(empty, delta=0.5, kappa_lo=4.0, kappa_hi=4.0)
    with pytest.raises(ArgumentError, match="kappa_lo"):
        find_kappa(empty, delta=0.5, kappa_lo=0.0, kappa_hi=4.0)


# ---- the record and its re-check -------------------------------------------------------------
def _leaf_positions(tree, code):
    return np.flatnonzero(tree.claims == code)


def _vec_index(tree, leaf):
    c = tree.claims[:leaf]
    return int(np.count_nonzero((c == NO_CRITICAL) | (c == SADDLE)))


def _edited(record, **fields):
    """The record with some tree arrays edited in its JSON (no validation on the way)."""
    rec = copy.deepcopy(record)
    t = NavigationTree.from_dict(rec["tree"])
    for k, fn in fields.items():
        if k == "root_lo":
            rec["tree"]["root"]["lo"] = [float(v).hex() for v in fn(np.array(t.root_lo))]
            continue
        a = fn(np.array(getattr(t, k)))
        rec["tree"] = pack_field(rec["tree"], k, a)  # in the record's own format
    return rec


def recheck_navigation1(record, prepared):
    return recheck_navigation(record, prepared, max_failures=1)


def test_record_is_deterministic_json(behind_holds):
    a = json.dumps(behind_holds.record, sort_keys=True)
    t = NavigationTree.from_dict(json.loads(a)["tree"])
    assert json.dumps(t.to_dict(), sort_keys=True) == json.dumps(behind_holds.record["tree"],
                                                                 sort_keys=True)
    assert behind_holds.counts["saddle"] > 0 and behind_holds.counts["radial"] > 0


def test_recheck_rejects_an_altered_vector(behind, behind_holds):
    t = NavigationTree.from_dict(behind_holds.record["tree"])
    leaf = _leaf_positions(t, NO_CRITICAL)[0]
    k = _vec_index(t, leaf)

    def flip(v):
        v[k] = -v[k]
        return v
    assert recheck_navigation1(_edited(behind_holds.record, vectors=flip), behind)


def test_recheck_rejects_an_altered_saddle_direction(behind, behind_holds):
    t = NavigationTree.from_dict(behind_holds.record["tree"])
    k = _vec_index(t, _leaf_positions(t, SADDLE)[0])

    def rot(v):
        v[k] = v[k][::-1] * np.array([1.0, -1.0])  # the orthogonal direction
        return v
    assert recheck_navigation1(_edited(behind_holds.record, vectors=rot), behind)


def test_recheck_rejects_an_altered_claim_or_box(behind, behind_holds):
    rec = behind_holds.record
    t = NavigationTree.from_dict(rec["tree"])
    leaf = _leaf_positions(t, NO_CRITICAL)[0]

    def to_outside(c):
        c[leaf] = OUTSIDE
        return c
    # an outside claim needs a constraint index: the counts no longer match
    assert recheck_navigation1(_edited(rec, claims=to_outside), behind)

    def shift(d):
        d[len(d) // 2] = (d[len(d) // 2] + 1) % t.dim
        return d
    assert recheck_navigation1(_edited(rec, split_dim=shift), behind)
    def lo(r):  # a root box that misses part of the region
        return r + 1.0
    assert recheck_navigation1(_edited(rec, root_lo=lo), behind)
    bad = copy.deepcopy(rec)
    bad["kappa"] = (behind_holds.kappa * 0.5).hex()
    assert recheck_navigation1(bad, behind)


def test_recheck_rejects_an_altered_witness(fig2, fig2_fails):
    rec = copy.deepcopy(fig2_fails.record)
    w = rec["witness"]
    y = [float.fromhex(v) for v in w["q_lo"]]
    w["q_lo"] = [(v + 1.0).hex() for v in y]  # a box that misses the critical point
    assert recheck_navigation(rec, fig2)
    rec = copy.deepcopy(fig2_fails.record)
    rec["verdict"] = "holds"
    assert recheck_navigation(rec, fig2)
    rec = copy.deepcopy(fig2_fails.record)
    n = 2
    rec["witness"]["P"] = base64.b64encode(np.zeros((n, n), "<f8").tobytes()).decode()
    assert recheck_navigation(rec, fig2)


def test_conditions_entry(behind, behind_holds):
    reg = navigation_region(behind, delta=0.5).describe()
    c = navigation_conditions(behind_holds, reg, paper_T={"T_eq32": 777.0})
    assert c["verdict"] == "holds" and c["kappa"] == 2.0 and c["delta"] == 0.5
    assert c["leaf_counts"]["undecided"] == 0 and c["failure_witness"] is None
    assert "Koditschek" in c["statement"] and "Lee" in c["statement"]
    assert c["region"]["target_disc"]["radius"] == 0.5


# ---- property: a certified NF leaves no local minimum for a descent to find ------------------
def _descent_minima(prepared, kappa, delta, seed):
    """An independent multi-start descent on psi (SymPy's derivatives, numpy floats)."""
    m = prepared.model
    pm = psi_model(m)
    reg = navigation_region(prepared, delta=delta)
    psi = expand_units(pm.psi).subs(pm.kappa, kappa)
    syms = [*m.q, *m.x]
    f = sp.lambdify(syms, [psi, *[sp.diff(psi, v) for v in m.q], m.J], "numpy")
    rng = np.random.default_rng(seed)
    c = np.array(reg.disc_center)
    xs = [c, c + 0.8 * reg.disc_radius * np.array([0.6, -0.8])]
    R = float(m.spec.R - m.spec.robot_radii[0])
    found = []
    for x in xs:
        q = rng.uniform(-R, R, size=(200, 2))

        def ev(q, x=x):
            with np.errstate(all="ignore"):
                out = f(q[:, 0], q[:, 1], x[0], x[1])
            p = np.asarray(out[0], float)
            bad = ~np.isfinite(p) | np.any([np.asarray(b) <= 0 for b in
                                            (sp.lambdify(m.q, bb, "numpy")(q[:, 0], q[:, 1])
                                             for bb in m.beta_terms.values())], axis=0)
            return (np.where(bad, np.inf, p), np.stack(out[1:3], 1), np.asarray(out[3]))

        p, g, J = ev(q)
        q, p, g = q[np.isfinite(p)], p[np.isfinite(p)], g[np.isfinite(p)]
        step = np.full(len(q), 0.5)
        for _ in range(1500):
            n = np.linalg.norm(g, axis=1, keepdims=True)
            trial = q - step[:, None] * g / np.where(n > 0, n, 1.0)
            p2, g2, _ = ev(trial)
            ok = p2 < p
            q[ok], p[ok], g[ok] = trial[ok], p2[ok], g2[ok]
            step = np.where(ok, step * 1.3, step * 0.5)
        _, g, J = ev(q)
        stuck = (J >= delta) & (np.linalg.norm(g, axis=1) < 1e-6) & (step < 1e-6)
        found += [tuple(v) for v in q[stuck]]
    return found


@pytest.mark.slow
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ox=st.floats(-8, 4), oy=st.floats(-8, 8), r=st.floats(1.0, 4.0),
       kappa=st.sampled_from([1.0, 2.0, 4.0, 10.0]))
def test_holds_means_no_local_minimum_found(ox, oy, r, kappa):
    try:
        p = world(obstacles=(((round(ox, 2), round(oy, 2)), round(r, 2)),), target=(10.0, 0.0),
                  tr=0.5, start=(-15.0, 0.0))
    except CanavError:
        assume(False)
    res = prove_navigation(p, kappa=kappa, delta=0.5, budget_s=30, max_boxes=1_000_000)
    assert res.verdict != "fails" or res.witness is not None
    if res.verdict == "holds":
        assert _descent_minima(p, kappa, 0.5, seed=1) == []


@pytest.mark.slow
def test_find_kappa_brackets_fig2(fig2):
    b = find_kappa(fig2, delta=1.0, kappa_lo=1.0, kappa_hi=10.0, rel_tol=0.3, budget_s=60)
    assert b.status == "bracketed" and b.upper is not None and b.lower is not None
    assert b.lower < b.upper and b.trials[0] == (10.0, "holds")
    assert dict(b.trials)[1.0] == "fails"


def test_recheck_does_not_load_the_bound_engine():
    code = ("import sys, canav_verify.checker.navigation_replay; "
            "print(','.join(m for m in sys.modules if m.startswith('canav_verify.bounds')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == ""
