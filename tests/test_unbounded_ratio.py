"""sup R0 = +inf along a ray from J's exact critical point (conditions.unbounded_ratio) and its
re-proof in the checker (checker.unbounded_replay): the claim against the SymPy model at 50
digits, and tampered records refused."""

from __future__ import annotations

import copy
import math
from fractions import Fraction

import mpmath
import pytest

from canav_verify.bounds.bracket import Bracket
from canav_verify.certificates.collinear_family import find_collinear_critical_point
from canav_verify.certificates.conditions.moving_target import RATIO, SPEED, _numerator
from canav_verify.certificates.conditions.unbounded_ratio import (
    explain_speed,
    prove_ray,
    ray_bound,
    settle,
)
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.certificates.schema import BracketModel
from canav_verify.checker.check import _check_witness
from canav_verify.checker.rebuilt_regions import quantity_region
from canav_verify.checker.unbounded_replay import verify_ray
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


@pytest.fixture(scope="module")
def ray():
    p = prepare(load_scenario("ref-two-robots-one-obstacle"))
    c = p.workspace.certification
    specs = {s.name: s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                                  epsilon=exact(c.epsilon, "epsilon"))}
    spec = specs[RATIO]
    crit = find_collinear_critical_point(p, specs["inf_grad_J"].region)
    rec = prove_ray(p, spec.region, crit, _numerator(p))
    region = quantity_region(p, spec.region.name, delta=c.delta, epsilon=c.epsilon,
                             eps_s_upper=1.0, goal=None)
    return p, spec, region, rec


def _q(v: str) -> mpmath.mpf:
    f = Fraction(v)
    return mpmath.mpf(f.numerator) / f.denominator


def test_t_R0_stays_above_c_on_the_ray(ray):
    # Independent of the mean-value argument: solve f(s) = 0 at 50 digits, build p*, and
    # evaluate the quantity's own SymPy expression R0 at p* + t v.
    p, spec, _, rec = ray
    assert rec is not None
    m = p.model
    mpmath.mp.dps = 50
    nu, d, r_s = mpmath.mpf(10), mpmath.mpf(5), mpmath.mpf(4)  # the scenario's nu, d, r_s
    s = mpmath.findroot(lambda s: s - 3 * nu * (d - s) ** 2, sum(rec["s"]) / 2)
    t = _q(rec["t_pair"])
    e = ((1 - t * t) / (1 + t * t), 2 * t / (1 + t * t))
    x = [_q(v) for v in rec["x"]]
    pstar = [x[k] + (r_s - s / 2) * e[k] for k in range(2)] + \
            [x[k] + (r_s + s / 2) * e[k] for k in range(2)]
    v = [mpmath.mpf(float.fromhex(a)) for a in rec["ray"]["v"]]
    t0, c = float.fromhex(rec["ray"]["t0"]), rec["ray"]["c_lower"]
    R0 = spec.expression(None)
    seen = []
    for tt in (t0, t0 / 10, t0 / 1000):
        pt = [a + mpmath.mpf(tt) * b for a, b in zip(pstar, v, strict=True)]
        subs = dict(zip(m.q, [mpmath.nstr(a, 45) for a in pt], strict=True))
        subs.update({m.x[0]: rec["x"][0], m.x[1]: rec["x"][1]})
        val = mpmath.mpf(str(R0.subs(subs).evalf(40)))
        assert tt * val >= c
        seen.append(tt * val)
    assert max(seen) / min(seen) < 1.1  # R0 grows like 1/t


def test_the_checker_re_proves_the_ray(ray):
    p, _, region, rec = ray
    ok, msg = verify_ray(p, region, rec, _numerator(p), floor=None)
    assert ok, msg


@pytest.mark.parametrize("tamper", ["c_lower", "t0", "v", "no_ray", "pair", "floor", "s"])
def test_tampered_rays_are_refused(ray, tamper):
    p, _, region, rec = ray
    bad, floor = copy.deepcopy(rec), None
    if tamper == "c_lower":
        bad["ray"]["c_lower"] *= 1.05
    elif tamper == "t0":
        bad["ray"]["t0"] = (10.0).hex()
    elif tamper == "v":
        bad["ray"]["v"] = [a if k else (0.0).hex() for k, a in enumerate(bad["ray"]["v"])][:3]
    elif tamper == "no_ray":
        del bad["ray"]
    elif tamper == "pair":
        bad["pair"] = [1, 0]
    elif tamper == "floor":
        floor = 0.25
    else:
        bad["s"] = [bad["s"][1], bad["s"][1] * 1.01]
    ok, _ = verify_ray(p, region, bad, _numerator(p), floor=floor)
    assert not ok


def test_ray_bound_needs_positive_parts():
    assert ray_bound(1.0, 2.0, [(1.0, 2.0), (-1.0, 1.0)]) == pytest.approx(2.0 / 5.0)
    assert ray_bound(1.0, 2.0, [(1.0, 2.0)]) <= 0.5
    assert ray_bound(0.0, 2.0, [(1.0, 2.0)]) is None
    assert ray_bound(1.0, -1e-9, [(1.0, 2.0)]) is None
    assert ray_bound(1.0, 2.0, [(-1.0, 1.0)]) is None  # grad_q J might vanish on the ray


def _brackets():
    w = {"q0x": 1.0, "q0y": 2.0, "q1x": 3.0, "q1y": 4.0, "xx": 0.0, "xy": 0.0}
    return {n: Bracket("sup", "F3(delta, epsilon)", 0.06, math.inf, w, "interval-bnb", 10, 0.0,
                       "budget", "box budget 10") for n in (RATIO, SPEED)}


def test_settle_proves_R0_and_keeps_its_witness_point(ray):
    p, spec, _, rec = ray
    specs = paper_quantities(p, delta=exact(p.workspace.certification.delta, "delta"),
                             epsilon=exact(p.workspace.certification.epsilon, "epsilon"))
    crit = {k: v for k, v in rec.items() if k != "ray"}
    br = _brackets()
    got = settle(p, specs, br, crit, None)
    assert got is not None and got["ray"] == rec["ray"]
    b = br[RATIO]
    assert (b.lower, b.upper, b.status) == (math.inf, math.inf, "converged")
    assert dict(b.witness) == dict(_brackets()[RATIO].witness)  # the laws' R is evaluated there
    explain_speed(p, specs, br, got)
    assert "0/0" in br[SPEED].message and br[SPEED].upper == math.inf
    floored = _brackets()
    assert settle(p, specs, floored, crit, 0.5) is None  # a positive floor bounds R0
    assert floored[RATIO].lower == 0.06


def _checked(ray, **change):
    """The checker's witness item of sup R0 for a bracket [inf, inf] with the ray record."""
    p, spec, region, rec = ray
    c, pt = p.center, rec["point"]  # the family's midpoint, in F3, in the file's frame
    inside = {"q": [[pt[f"q{k}x"] + c[0], pt[f"q{k}y"] + c[1]] for k in range(2)],
              "x": [pt["xx"] + c[0], pt["xy"] + c[1]]}
    d = {"kind": "sup", "region": spec.region.name, "lower": "inf", "upper": "inf",
         "witness": inside,
         "method": "interval-bnb", "boxes": 1, "seconds": 0.0, "status": "converged",
         "exact_witness": rec, **change}
    items = []
    _check_witness(RATIO, "sup", spec.expression(None), BracketModel.model_validate(d), region,
                   p, lambda name, ok, msg="", s=0.0: items.append((name, ok, msg)))
    (name, ok, msg), = items
    assert name == f"{RATIO}:witness"
    return ok, msg


def test_the_check_item_accepts_the_ray_and_refuses_tampering(ray):
    assert _checked(ray)[0]
    rec = ray[3]
    assert not _checked(ray, exact_witness={k: v for k, v in rec.items() if k != "ray"})[0]
    assert not _checked(ray, exact_witness=None)[0]  # +inf from the witness point alone
    assert not _checked(ray, grad_floor=0.5)[0]
    outside = {"q": [[0.0, 0.0], [0.5, 0.0]], "x": [0.0, 0.0]}  # the robots overlap
    assert not _checked(ray, witness=outside)[0]
