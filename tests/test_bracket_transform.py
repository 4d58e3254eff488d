"""Issues 16 and 21: brackets bounded through the monotone transform ``g = log f``.

``sup_beta`` (eq 13's ``beta'`` clamped on F3, a product of ``Max(beta'_k, epsilon)``) of a
two-robot world with an obstacle (five factors). The engine bounds ``g = sum_k log a_k``
(:mod:`canav_verify.bounds.transform`); the checker builds its own ``g``
(:mod:`canav_verify.checker.transformed`) and its directed-rounding ``log``
(:mod:`canav_verify.checker.directed_log`). Known answers come from mpmath at 50 digits.
"""

from __future__ import annotations

import json
import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from flint import arb, ctx

from canav_verify.bounds import _compile
from canav_verify.bounds.bracket import Bracket
from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.seeds import SeedGeometry, _along_wall, seed_points
from canav_verify.bounds.transform import from_transformed, log_claim, log_of_factors
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.certify import _seeded, certify
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker import check_certificate
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.directed import from_floats
from canav_verify.checker.directed_log import log as directed_log
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.transformed import TransformError, transformed
from canav_verify.checker.tree_reader import read_tree
from canav_verify.errors import ArgumentError
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact

SCENARIO = "ref-two-robots-one-obstacle"


@pytest.fixture(scope="module")
def specs():
    ws = load_scenario(SCENARIO)
    c = ws.certification
    p = prepare(ws)
    out = {s.name: s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                               epsilon=exact(c.epsilon, "epsilon"))}
    return out, c


def _mp(expr, symbols):
    return sp.lambdify(symbols, expr, modules="mpmath")


def _random_boxes(region, n, rng):
    lo, hi = np.array(region.lo), np.array(region.hi)
    a = rng.uniform(lo, hi, size=(n, len(lo)))
    w = (hi - lo) * rng.uniform(0.001, 0.05, size=(n, len(lo)))
    return a, np.minimum(a + w, hi)


def test_directed_log_encloses_log_at_50_digits():
    rng = np.random.default_rng(3)
    v = np.concatenate([np.exp(rng.uniform(-700, 700, 2000)), rng.uniform(0.5, 2.0, 2000),
                        [5e-324, 1.0, math.nextafter(1.0, 2.0), math.nextafter(1.0, 0.0),
                         1.7976931348623157e308]])
    r = directed_log(from_floats(v, v))
    mpmath.mp.dps = 50
    for x, a, b in zip(v.tolist(), r.lo.tolist(), r.hi.tolist(), strict=True):
        t = mpmath.log(mpmath.mpf(x))
        assert mpmath.mpf(a) <= t <= mpmath.mpf(b), x
        assert b - a <= 1e-14 * max(abs(a), 1e-300) + 1e-300
    edge = directed_log(from_floats(np.array([0.0, -2.0, 3.0]), np.array([1.0, -1.0, np.inf])))
    assert edge.lo[0] == -np.inf and edge.hi[0] >= 0.0  # log [0, 1] = [-inf, 0]
    assert edge.lo[1] == -np.inf and edge.hi[1] == np.inf  # no positive point: nothing
    assert edge.hi[2] == np.inf and edge.lo[2] <= math.log(3.0) <= edge.lo[2] + 1e-15


def test_g_is_the_log_of_f_at_sample_points(specs):
    """Symbolic vs numeric: the engine's and the checker's g agree with log f (50 digits)."""
    s = specs[0]["sup_beta"]
    f = s.expr
    g_engine = log_of_factors(f)
    (g_checker,), _ = transformed("log", "sup", [f], 1.0)
    assert len(sp.Add.make_args(g_engine)) == len(sp.Mul.make_args(f)) == 5
    F, GE, GC = (_mp(e, s.region.symbols) for e in (f, g_engine, g_checker))
    rng = np.random.default_rng(0)
    mpmath.mp.dps = 50
    for p in rng.uniform(s.region.lo, s.region.hi, size=(40, len(s.region.lo))):
        pt = [mpmath.mpf(float(v)) for v in p]
        want = mpmath.log(F(*pt))
        assert abs(GE(*pt) - want) < mpmath.mpf(10) ** -40
        assert abs(GC(*pt) - want) < mpmath.mpf(10) ** -40


def test_the_enclosures_of_g_contain_g_on_random_boxes(specs):
    """The engine's interval enclosure and the checker's directed and arb enclosures of g
    contain g at sampled points of random boxes (evaluated at 50 digits)."""
    s = specs[0]["sup_beta"]
    g = log_of_factors(s.expr)
    syms = s.region.symbols
    rng = np.random.default_rng(1)
    lo, hi = _random_boxes(s.region, 300, rng)
    L, H = _compile.interval_evaluator(syms, [g])(lo, hi)
    code = arb_code(list(syms), [g])
    D = code.directed(*[from_floats(lo[:, k], hi[:, k]) for k in range(lo.shape[1])])[0]
    G = _mp(g, syms)
    mpmath.mp.dps = 50
    for k in range(len(lo)):
        ball = code.ball(*[arb(float(a)).union(arb(float(b)))
                           for a, b in zip(lo[k], hi[k], strict=True)])
        for t in rng.uniform(0, 1, size=(5, lo.shape[1])):
            p = [mpmath.mpf(float(v)) for v in lo[k] + t * (hi[k] - lo[k])]
            v = G(*p)
            assert mpmath.mpf(float(L[k, 0])) <= v <= mpmath.mpf(float(H[k, 0]))
            assert mpmath.mpf(float(D.lo[k])) <= v <= mpmath.mpf(float(D.hi[k]))
            assert ball[0].contains(arb(mpmath.nstr(v, 40)))


@pytest.fixture(scope="module")
def logrun(specs):
    """sup_beta by certify's log run, widened and coarsened as certify writes it."""
    sd, c = specs
    s = sd["sup_beta"]
    assert "log" in s.runs[0].split("+")
    opts = SearchOptions(budget_s=3000, max_boxes=3000, gap=1e-3, seed=c.seed, split="absolute")
    (b,), kinds = certify_module._runs(bound_sup, s.expr, s, opts)
    b = certify_module._widen_sound_side(certify_module._best_of([b], kinds))
    tree = coarsen(b.proof, s.region, log_of_factors(s.expr), log_claim(b.sound))
    return s, b, json.loads(json.dumps(tree.to_dict()))


def test_a_log_bracket_is_exp_of_the_bracket_of_g_and_replays(logrun):
    s, b, d = logrun
    assert b.transform == "log" and b.to_dict()["transform"] == "log"
    assert "log f" in certify_module._source(s, s.expr, b)
    # the witness side is f at the witness (>= exp of g's witness side, here recomputed)
    w = [b.witness[n] for n in s.region.names]
    assert float(sp.N(s.expr.subs(dict(zip(s.region.symbols, w, strict=True))), 30)) \
        >= b.lower * (1 - 1e-12)
    forms, G = transformed("log", "sup", [s.expr], b.upper)
    ctx.prec = 128
    assert arb(G) <= arb(b.upper).log() and G > math.log(b.upper) - 1e-12
    ctx.prec = 53
    res = replay_tree(read_tree(d), forms, s.region, G)
    assert res.ok, res.message
    assert res.n_fast > 0  # the directed log decides leaves on the fast path


def test_a_tampered_log_bracket_is_refused(logrun, specs):
    s, b, d = logrun
    tree = read_tree(d)
    # the upper side lowered below the witness: log of it is below g's proved sup
    forms, G = transformed("log", "sup", [s.expr], b.lower * (1 - 1e-6))
    assert not replay_tree(tree, forms, s.region, G).ok
    # the transform on a quantity that is not a product of factors >= 0 by their form
    with pytest.raises(TransformError, match="factors >= 0"):
        transformed("log", "sup", [specs[0]["sup_J"].expr], b.upper)
    with pytest.raises(TransformError, match="unknown transform"):
        transformed("exp", "sup", [s.expr], b.upper)
    with pytest.raises(TransformError, match="sup only"):
        transformed("log", "inf", [s.expr], b.upper)
    with pytest.raises(TransformError, match="> 0"):
        transformed("log", "sup", [s.expr], 0.0)


def test_a_transformed_bracket_without_a_product_of_nonnegative_factors_is_refused():
    x, y = sp.symbols("x y", real=True)
    with pytest.raises(ArgumentError, match="non-negative factors"):
        log_of_factors((x - 1) * sp.Max(y, 2))
    got = log_of_factors(sp.Max(x, 1) * sp.sqrt(y**2 + 1) * 3)
    assert set(sp.Add.make_args(got)) == {sp.log(sp.Max(x, 1), evaluate=False),
                                          sp.log(sp.sqrt(y**2 + 1), evaluate=False),
                                          sp.log(3, evaluate=False)}


def test_from_transformed_maps_both_sides_outward():
    b = Bracket("sup", "R", 1.0, 2.0, None, "m", 1, 0.0, "budget")
    f = from_transformed(b, "log")
    assert f.transform == "log" and f.lower <= math.e <= f.upper and f.upper >= math.exp(2.0)
    assert math.exp(2.0) <= f.upper <= math.exp(2.0) * (1 + 1e-14)
    assert f.lower <= math.exp(1.0)
    back = Bracket.from_dict(json.loads(json.dumps(f.to_dict())))  # transform round trip
    assert (back.transform, back.lower, back.upper) == ("log", f.lower, f.upper)
    with pytest.raises(ArgumentError, match="transform"):
        from_transformed(b, "sqrt")
    with pytest.raises(ArgumentError, match="transform"):
        Bracket("sup", "R", 1.0, 2.0, None, "m", 1, 0.0, "budget", transform="exp")


@pytest.mark.slow
def test_a_certificate_with_a_log_bracket_checks_and_refuses_tampering():
    """certify records sup_beta through the log transform; check re-proves it and refuses the
    transform moved to a quantity that is not a product of factors >= 0, an unknown transform,
    an upper side below the witness and another quantity's tree."""
    d = json.loads(certify(load_scenario(SCENARIO), max_boxes=300, navigation_max_boxes=300,
                           budget_s=3000).to_json())
    q = d["quantities"]["sup_beta"]
    assert q["transform"] == "log" and "log f" in q["source"]
    assert all(v["transform"] is None for k, v in d["quantities"].items() if k != "sup_beta")

    def item(data, name):
        return {i.name: i for i in check_certificate(data).items}[name]

    assert item(d, "sup_beta:sound-side").ok
    bad = json.loads(json.dumps(d))
    bad["quantities"]["sup_J"]["transform"] = "log"
    got = item(bad, "sup_J:sound-side")
    assert not got.ok and "transform refused" in got.message
    bad = json.loads(json.dumps(d))
    bad["quantities"]["sup_beta"]["transform"] = "exp"
    assert not check_certificate(bad).ok
    bad = json.loads(json.dumps(d))
    bad["quantities"]["sup_beta"]["upper"] = q["lower"] * (1 - 1e-9)
    bad["quantities"]["sup_beta"]["lower"] = q["lower"] * (1 - 2e-9)
    assert not item(bad, "sup_beta:sound-side").ok
    bad = json.loads(json.dumps(d))
    bad["proof"]["sup_beta"] = d["proof"]["sup_J"]
    assert not item(bad, "sup_beta:sound-side").ok


def test_the_along_the_wall_seeds_touch_both_walls_and_each_other():
    """Every robot at ``beta'_iB = epsilon`` and the pair at ``beta'_01 = epsilon`` (each a
    nudge inside), certainly feasible: the corner where paper-fig3's sup ||grad beta'||/beta'
    sits; the structured seeds then beat the engine's own witness there."""
    ws = load_scenario("paper-fig3")
    c, p = ws.certification, prepare(ws)
    m = p.model
    g = SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon)
    B = m.spec.boundary_index
    terms = {k: sp.lambdify(m.q, b) for k, b in m.beta_terms.items()}
    for phase in np.linspace(0, 2 * np.pi, 7):
        (pos,) = _along_wall(g, phase)
        q = pos.ravel()
        for k in ((0, B), (1, B), (0, 1)):
            v = terms[k](*q)
            assert c.epsilon < v <= c.epsilon * (1 + 1e-6), (k, v)
    s = {q.name: q for q in paper_quantities(p, delta=exact(c.delta, "delta"),
                                             epsilon=exact(c.epsilon, "epsilon"))}[
        "sup_grad_beta_over_beta"]
    P = seed_points(g, s.region.names)
    assert s.region.feasible(P).sum() > 0
    b = bound_sup(s.expr, s.region, max_boxes=50, budget_s=600, gap=1e-3)
    w = _seeded(b, s, s.expr, g, 1e-3)
    assert w.lower > b.lower and "structured seed" in w.message
