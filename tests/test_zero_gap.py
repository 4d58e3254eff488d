"""Brackets at 0 (certificates.zero_gap) and one robot's exact form of V0 (exact_forms):
the absolute convergence test, and |V0| <= ||Phi x|| against the SymPy model at random points."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.bracket import Bracket
from canav_verify.certificates.conditions.moving_target import SPEED, _phi_x
from canav_verify.certificates.exact_forms import speed_cap_one_robot
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.certificates.zero_gap import at_zero, natural_scale
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


def _b(lo, hi, status="budget", kind="inf"):
    return Bracket(kind, "F3", lo, hi, None, "interval-bnb", 10, 0.1, status,
                   "box budget 20000")


def test_natural_scales():
    assert natural_scale("inf_J", delta=0.5, epsilon=2.0, n_factors=3) == 0.5
    assert natural_scale("inf_grad_J", delta=4.0, epsilon=2.0, n_factors=3) == 4.0
    assert natural_scale("inf_beta_grad_J", delta=4.0, epsilon=2.0, n_factors=3) == 32.0
    assert natural_scale("sup_J", delta=4.0, epsilon=2.0, n_factors=3) is None


def test_a_tiny_bracket_at_zero_converges():
    out = at_zero(_b(-1.1e-298, 0.0), 2.0, 1e-3)
    assert out.status == "converged" and "converged at 0" in out.message
    assert (out.lower, out.upper) == (-1.1e-298, 0.0)  # the sides are never touched


@pytest.mark.parametrize("lo, hi, scale", [
    (-1e-2, 0.0, 2.0),      # wider than gap x scale
    (1e-9, 2e-9, 2.0),      # does not contain 0: the relative test applies
    (-1e-300, 0.0, None),   # no natural scale
    (-math.inf, 0.0, 2.0),  # no sound side
])
def test_other_brackets_keep_their_status(lo, hi, scale):
    assert at_zero(_b(lo, hi), scale, 1e-3).status == "budget"


def test_width_zero_converges_without_a_scale():
    out = at_zero(_b(0.0, 0.0), None, 1e-3)
    assert out.status == "converged"
    assert at_zero(_b(0.0, 0.0, status="skipped"), None, 1e-3).status == "skipped"


@pytest.fixture(scope="module")
def one():
    p = prepare(load_scenario("paper-fig2"))
    c = p.workspace.certification
    specs = {s.name: s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                                  epsilon=exact(c.epsilon, "epsilon"))}
    return p, specs[SPEED]


def test_V0_is_at_most_the_target_speed(one):
    # |V0| <= ||Phi x||, checked on the SymPy model's own V0 at random points (floats at 30
    # digits), which is what makes Min(||Phi x||, V0) equal to V0
    p, spec = one
    forms = spec.expression(None)
    assert isinstance(forms, tuple) and len(forms) == 2
    V0, form = forms
    cap = speed_cap_one_robot(p.model, _phi_x(p))
    syms = spec.region.symbols
    rng = np.random.default_rng(3)
    for _ in range(25):
        pt = dict(zip(syms, (sp.Float(v, 30) for v in rng.uniform(-30, 30, len(syms))),
                      strict=True))
        v, c = float(V0.subs(pt).evalf(30)), float(cap.subs(pt).evalf(30))
        assert abs(v) <= c * (1 + 1e-12)
        assert float(form.subs(pt).evalf(30)) == pytest.approx(v, rel=1e-12, abs=1e-300)


def test_no_speed_form_for_a_team():
    p = prepare(load_scenario("ref-two-robots-one-obstacle"))
    assert speed_cap_one_robot(p.model, _phi_x(p)) is None
