"""Issue 14/18: the moving-target bound off NF's saddles over a split NF record (a FAR tree over
(q, x) and a NEAR tree over (a, x), a_j = q_j - x), its re-proof, and tampering."""

from __future__ import annotations

import base64

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates.conditions import moving_off_saddle as OS
from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions.moving_witness import saddle_summary
from canav_verify.checker import moving_off_saddle_replay as RP
from canav_verify.intervals.arith import Interval
from canav_verify.navigation import compose
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    COVERED,
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    RADIAL,
    SADDLES,
    UNDECIDED,
    NavigationTree,
    split_point,
)
from canav_verify.navigation.relative_evaluators import RelativeEvaluators
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.simulate.movingcheck import _in_boxes, excluded_boxes
from canav_verify.workspace import Workspace

FREE = (NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)


@pytest.fixture(scope="module")
def split():
    """ref-two-robots-certified with a rotating target (Phi != 0: R is not 0), a split NF
    record (D = 8 m: FAR closes, NEAR grows for some thousands of boxes) and a short
    refinement."""
    d = load_scenario("ref-two-robots-certified").model_dump(mode="json")
    d["target"]["Phi"] = [[0.0, -0.01], [0.01, 0.0]]
    p = prepare(Workspace.from_dict(d))
    ws, c = p.workspace, p.workspace.certification
    r = prove_navigation(p, kappa=ws.navigation.kappa, delta=c.delta, budget_s=60.0,
                         max_boxes=8000, near=8.0)
    kw = dict(j_floor=MT.J_floor(p, c.delta), delta=c.delta, epsilon=c.epsilon, grad_floor=0.0)
    rec, summ, w = OS.off_saddle(p, r.record, budget_s=60.0, max_boxes=4000,
                                 keep_unbounded=True, **kw)
    return p, r.record, kw, rec, summ, w


def _recheck(p, nav, kw, rec):
    return RP.recheck_off_saddle(rec, nav, p, kappa=p.workspace.navigation.kappa, **kw)


def _unb64(s, dtype):
    return np.frombuffer(base64.b64decode(s), dtype)


def _trees(nav):
    return NavigationTree.from_dict(nav["tree"]), NavigationTree.from_dict(nav["near"]["tree"])


def test_split_record_reproves_and_lists_both_trees(split):
    p, nav, kw, rec, summ, w = split
    far, near = _trees(nav)
    assert np.any(far.claims == COVERED) and "near" in rec
    assert _recheck(p, nav, kw, rec) == ""
    for part, tree in ((rec, far), (rec["near"], near)):
        want = np.flatnonzero(np.isin(tree.claims, FREE))  # FAR's covered leaves not listed
        assert want.size > 0 and np.array_equal(_unb64(part["leaves"], "<i4"), want)
    assert summ["leaves"] == rec["n_leaves"] + rec["near"]["n_leaves"]
    assert summ["near_leaves"] == rec["near"]["n_leaves"] and summ["refined_leaves"] > 0
    assert summ["sup_R_lower"] > 0 and w is not None and w.size == far.dim


def _R_function(p):
    """R = J N / ||grad J - (J/kappa) grad log beta'||^2 by SymPy (mpmath), independent of the
    interval code; J and each beta'_k."""
    m, ws = p.model, p.workspace
    k = sp.Rational(repr(ws.navigation.kappa))
    off = [sp.Rational(repr(float(v))) for v in p.dynamics_offset]
    Phi = [[sp.Rational(repr(float(v))) for v in row] for row in ws.target.Phi]
    xt = [m.x[0] + off[0], m.x[1] + off[1]]
    N = sum(sp.diff(m.J, m.x[r]) * (Phi[r][0] * xt[0] + Phi[r][1] * xt[1]) for r in range(2))
    D = [sp.diff(m.J, s) - m.J / k * sp.diff(m.beta, s) / m.beta for s in m.q]
    args = [*m.q, *m.x]
    return (sp.lambdify(args, m.J * N / sum(d**2 for d in D), modules="mpmath"),
            sp.lambdify(args, m.J, modules="mpmath"),
            [sp.lambdify(args, b, modules="mpmath") for b in m.beta_terms.values()])


def test_each_leaf_bound_above_R_at_50_digit_points_of_both_trees(split):
    """At random points of the listed FAR and NEAR leaves lying in F3 (J >= delta, every
    beta'_k >= epsilon, the target in its disc), R at 50 digits (NEAR's points mapped to q = a +
    x) never exceeds the leaf's recorded bound, finite for some of them in both trees."""
    p, nav, kw, rec, summ, w = split
    c = p.workspace.certification
    f, J, betas = _R_function(p)
    reg = navigation_region(p, delta=c.delta)
    r2 = (p.workspace.target.region.radius * 0.999) ** 2
    rng = np.random.default_rng(5)
    for part, tree, relative in ((rec, _trees(nav)[0], False), (rec["near"], _trees(nav)[1],
                                                                  True)):
        lo, hi, _ = tree.boxes()
        leaves = _unb64(part["leaves"], "<i4")
        lb = _unb64(part["leaf_bounds"], "<f8")
        fin = np.flatnonzero(np.isfinite(lb) & (lb > 0))
        seen = 0
        with mpmath.workdps(50):
            for i in rng.choice(fin, min(60, fin.size), replace=False):
                z = lo[leaves[i]] + rng.random(lo.shape[1]) * (hi[leaves[i]] - lo[leaves[i]])
                n = z.size - 2
                zm = [mpmath.mpf(float(v)) for v in z]
                if relative:
                    zm[:n] = [zm[j] + zm[n + j % 2] for j in range(n)]
                dx = z[-2:] - np.asarray(reg.disc_center)
                if (J(*zm) < c.delta or min(b(*zm) for b in betas) < c.epsilon
                        or dx @ dx > r2):
                    continue
                seen += 1
                assert f(*zm) <= lb[i]
        assert seen >= 10


def test_a_leaf_listed_in_the_wrong_tree_is_refused(split):
    p, nav, kw, rec, summ, w = split
    fields = ("leaves", "n_leaves", "refined", "kinds", "vectors", "radial", "leaf_bounds")
    swapped = dict(rec, **{k: rec["near"][k] for k in fields},
                   near={k: rec[k] for k in fields})
    assert "not no-critical-point leaves" in _recheck(p, nav, kw, swapped) or \
        "listed leaves are not" in _recheck(p, nav, kw, swapped)
    # one of NEAR's leaves moved to FAR's list
    near_leaves = _unb64(rec["near"]["leaves"], "<i4")
    far_leaves = np.sort(np.append(_unb64(rec["leaves"], "<i4"), near_leaves[-1]))
    moved = dict(rec, leaves=base64.b64encode(far_leaves.astype("<i4").tobytes()).decode())
    assert _recheck(p, nav, kw, moved).startswith("tree:")
    # FAR's covered leaves are not no-critical-point leaves
    far = _trees(nav)[0]
    cov = int(np.flatnonzero(far.claims == COVERED)[0])
    with_cov = np.sort(np.append(_unb64(rec["leaves"], "<i4"), cov))
    bad = dict(rec, leaves=base64.b64encode(with_cov.astype("<i4").tobytes()).decode())
    why = _recheck(p, nav, kw, bad)
    assert "not no-critical-point leaves" in why and str(cov) in why
    # NEAR's part missing, or one where the navigation record has no NEAR tree
    assert "NEAR tree" in _recheck(p, nav, kw, {k: v for k, v in rec.items() if k != "near"})
    one = {k: v for k, v in nav.items() if k != "near"}
    assert "NEAR tree" in _recheck(p, one, kw, rec)


def test_near_boxes_re_proved_unshifted_are_refused(split, monkeypatch):
    """NEAR's boxes read as if over (q, x) (the checker's expressions not shifted) fail."""
    p, nav, kw, rec, summ, w = split
    plain = RP._Checker
    monkeypatch.setattr(RP, "_Checker", lambda region, relative=False: plain(region))
    assert _recheck(p, nav, kw, rec).startswith("near.tree:")


def test_tampered_near_bounds_are_refused(split):
    p, nav, kw, rec, summ, w = split
    lb = _unb64(rec["near"]["leaf_bounds"], "<f8").copy()
    top = int(np.argmax(np.where(np.isfinite(lb), lb, -np.inf)))
    assert lb[top] > 0
    lb[top] /= 2
    near = dict(rec["near"], leaf_bounds=base64.b64encode(lb.astype("<f8").tobytes()).decode())
    assert "not re-proved" in _recheck(p, nav, kw, dict(rec, near=near))
    assert "below a leaf" in _recheck(p, nav, kw, dict(rec, sup_R_upper=0.0)) or \
        rec["sup_R_upper"] == 0.0


def test_relative_mean_value_form_encloses_u_dot_F(split):
    """The mean-value form over (a, x) (d/dx at fixed a = d/dx + sum_j d/dq_j) encloses u . F
    at points (a + x, x) of small NEAR boxes; the form with d/dx at fixed q does not always."""
    p, nav, kw, rec, summ, w = split
    ev = RelativeEvaluators(navigation_region(p, delta=kw["delta"]))
    kappa = p.workspace.navigation.kappa
    near = _trees(nav)[1]
    lo, hi, _ = near.boxes()
    sel = np.flatnonzero(np.isin(near.claims, FREE))
    c = split_point(lo[sel], hi[sel])
    h = (hi[sel] - lo[sel]) / 20  # sub-boxes a tenth of the leaf's sides (the form is finite)
    n = lo.shape[1] - 2
    h[:, :n] *= 1e-4  # thin in a: moving x at fixed a moves every q_j = a_j + x with it
    lo, hi = c - h, c + h
    V, Vc = ev.pieces(lo, hi), ev.pieces(c, c)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(lo.shape[1] - 2, sel.size))
    dz = [Interval(lo[:, k], hi[:, k]) - c[:, k] for k in range(lo.shape[1])]
    with np.errstate(all="ignore"):
        mv = compose.mean_value_dot(ev.layout, V, Vc, kappa, u, dz, relative=True)
        wrong = compose.mean_value_dot(ev.layout, V, Vc, kappa, u, dz, relative=False)
        psel, pinv = ev.point_selectors(np.zeros(sel.size, dtype=np.int64))
        outside = 0
        tested = 0
        for _ in range(8):
            Z = lo + rng.random(lo.shape) * (hi - lo)
            Z[:, n:] = np.where(rng.random((Z.shape[0], 2)) < 0.5, lo[:, n:], hi[:, n:])
            F = np.stack(compose.field(ev.layout, ev.pieces_at(Z), kappa, psel, pinv))
            d = np.sum(F * u, axis=0)
            ok = np.isfinite(d) & np.isfinite(np.asarray(mv.lo)) & np.isfinite(np.asarray(mv.hi))
            tested += int(ok.sum())
            tol = 1e-9 * (1 + np.abs(d))
            assert np.all(d[ok] >= np.asarray(mv.lo)[ok] - tol[ok])
            assert np.all(d[ok] <= np.asarray(mv.hi)[ok] + tol[ok])
            outside += int(np.sum(ok & ((d < np.asarray(wrong.lo) - tol)
                                        | (d > np.asarray(wrong.hi) + tol))))
    assert tested > 100 and outside > 0


def test_saddle_summary_and_excluded_boxes_read_both_trees(split):
    p, nav, kw, rec, summ, w = split
    far, near = _trees(nav)
    s = saddle_summary(p, nav)
    n_und = int(np.sum(far.claims == UNDECIDED) + np.sum(near.claims == UNDECIDED))
    assert s["undecided_boxes"] == n_und > 0
    assert s["boxes"] == int(np.isin(far.claims, SADDLES).sum() + np.isin(near.claims,
                                                                            SADDLES).sum())
    cert = {"proof": {"navigation": nav}}
    ex_near = excluded_boxes(cert, near=True)
    assert ex_near[0].shape[0] == int(np.isin(near.claims, (*SADDLES, UNDECIDED)).sum())
    assert excluded_boxes({"proof": {"navigation": {"tree": nav["tree"]}}},
                          near=True)[0].shape[0] == 0
    # a NEAR undecided box's centre (a, x) is excluded as the point (a + x, x) of the sampler
    lo, hi, _ = near.boxes()
    k = int(np.flatnonzero(near.claims == UNDECIDED)[0])
    a = (lo[k] + hi[k]) / 2
    assert _in_boxes(a[None], ex_near).tolist() == [True]
    n = a.size - 2
    q = a[:n] + np.tile(a[n:], n // 2)
    assert np.allclose(q - np.tile(a[n:], n // 2), a[:n])


def test_a_near_tree_with_no_free_leaf_re_checks(split):
    """A short NF run leaves NEAR without a no-critical-point leaf: its part of the record is
    empty, and the replay accepts it (regression: paper-fig3 at 300,000 NF boxes)."""
    p, nav, kw, rec, summ, w = split
    c = p.workspace.certification
    r = prove_navigation(p, kappa=p.workspace.navigation.kappa, delta=c.delta, budget_s=60.0,
                         max_boxes=1500, near=8.0)
    near = NavigationTree.from_dict(r.record["near"]["tree"])
    assert not np.any(np.isin(near.claims, FREE))
    out = OS.off_saddle(p, r.record, budget_s=60.0, max_boxes=500, keep_unbounded=True, **kw)
    assert out is not None and out[0]["near"]["n_leaves"] == 0
    assert _recheck(p, r.record, kw, out[0]) == ""
