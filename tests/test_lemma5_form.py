"""One robot's proved form of Lemma 5's -Gamma / |Xi| (conditions.lemma5.one_robot_form):
equal to the original at random points of the region at 30 digits, absent for a team."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates.conditions.lemma5 import one_robot_form
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


def _specs(name):
    p = prepare(load_scenario(name))
    c = p.workspace.certification
    return p, [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name.startswith("inf_eps_ij:")]


@pytest.fixture(scope="module")
def fig2():
    return _specs("paper-fig2")


def test_every_pair_gets_the_form(fig2):
    _, specs = fig2
    assert len(specs) == 2
    assert all(isinstance(s.expr, tuple) and len(s.expr) == 2 for s in specs)


def test_the_form_equals_the_original_on_the_region(fig2):
    _, specs = fig2
    rng = np.random.default_rng(5)
    for spec in specs:
        orig, form = spec.expr
        region = spec.region
        P = region.lo + (region.hi - region.lo) * rng.random((4000, region.dim))
        P = P[region.feasible(P)][:3]
        assert len(P) == 3
        for pt in P:
            subs = dict(zip(region.symbols, (sp.Float(v, 30) for v in pt), strict=True))
            a, b = float(orig.subs(subs).evalf(20)), float(form.subs(subs).evalf(20))
            assert b == pytest.approx(a, rel=1e-12)


def test_no_form_for_a_team():
    p, specs = _specs("ref-two-robots-one-obstacle")
    assert specs and all(not isinstance(s.expr, tuple) for s in specs)
    m = p.model
    assert one_robot_form(m, 0, m.N, m.Xi(0, m.N, as_printed=False), sp.Integer(5)) is None
