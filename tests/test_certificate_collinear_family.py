"""The exact critical point of J in F3 (certificates.collinear_family): checked against the SymPy model at
50 digits, for random gains, and its verification rejects altered records."""

from __future__ import annotations

import copy
from fractions import Fraction

import mpmath
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.certificates.collinear_family import (
    _f_sign_ok,
    _root_bracket,
    find_collinear_critical_point,
    verify_collinear,
)
from canav_verify.certificates.quantities import f3_region
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.spec import exact


@settings(max_examples=40, deadline=None)
@given(nu=st.fractions(Fraction(1, 10), Fraction(1000)), d=st.fractions(Fraction(1, 2), 20))
def test_root_exists_for_every_gain(nu, d):
    s_lo, s_hi = _root_bracket(nu, d)
    assert 0 < s_lo < s_hi < d
    assert _f_sign_ok(nu, d, s_lo, s_hi)


@pytest.fixture(scope="module")
def two():
    p = prepare(load_scenario("ref-two-robots-one-obstacle"))
    ws = p.workspace
    region = f3_region(p, exact(ws.certification.delta, "delta"),
                       exact(ws.certification.epsilon, "epsilon"))
    return p, region, find_collinear_critical_point(p, region)


def test_gradient_of_the_model_vanishes_at_the_root(two):
    # Independent of the derivation in the module: solve f(s) = 0 at 50 digits, build the
    # configuration, and evaluate the SymPy model's own grad_q J there.
    p, region, rec = two
    assert rec is not None
    m = p.model
    mpmath.mp.dps = 50
    nu, d = mpmath.mpf(10), mpmath.mpf(5)  # the scenario's nu and d
    s = mpmath.findroot(lambda s: s - 3 * nu * (d - s) ** 2, (rec["s"][0] + rec["s"][1]) / 2)
    t = mpmath.mpf(Fraction(rec["t_pair"]).numerator) / Fraction(rec["t_pair"]).denominator
    e = ((1 - t * t) / (1 + t * t), 2 * t / (1 + t * t))
    x = [mpmath.mpf(Fraction(v).numerator) / Fraction(v).denominator for v in rec["x"]]
    r_s = mpmath.mpf(4)
    q0 = [x[k] + (r_s - s / 2) * e[k] for k in range(2)]
    q1 = [x[k] + (r_s + s / 2) * e[k] for k in range(2)]
    subs = dict(zip(m.q, [*q0, *q1], strict=True))
    subs.update(dict(zip(m.x, x, strict=True)))
    grads = [expand_units(g) for g in m.grad_q_J_engine]
    vals = [abs(sp.sympify(g).evalf(50, subs={k: sp.Float(str(v), 50) for k, v in subs.items()}))
            for g in grads]
    assert max(vals) < 1e-40
    J = sp.sympify(m.J).evalf(50, subs={k: sp.Float(str(v), 50) for k, v in subs.items()})
    assert J > 0.5  # outside F_d(delta): J >= delta (and the pair is closer than d)


def test_verification_accepts_and_rejects(two):
    p, region, rec = two
    ok, msg = verify_collinear(p, region, rec)
    assert ok, msg
    for key, value in [("s", [1.0, 1.1]), ("pair", [0, 5]), ("pair", [0, 0]),
                       ("x", ["100", "0"])]:
        bad = copy.deepcopy(rec)
        bad[key] = value
        assert not verify_collinear(p, region, bad)[0], key


def test_one_robot_has_no_such_family():
    p = prepare(load_scenario("ref-one-robot-empty"))
    region = f3_region(p, exact(0.5, "delta"), exact(2.0, "epsilon"))
    assert find_collinear_critical_point(p, region) is None
