"""Three robots' per-robot form of eq 18's h (exact_forms.h_form_three_robots): equal to h at
random points, and its sound side is never below 0 where the expanded h's reaches -2.4e4."""

from __future__ import annotations

import numpy as np
import pytest

from canav_verify.bounds import _compile
from canav_verify.bounds.engine import bound_inf
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


@pytest.fixture(scope="module")
def three():
    p = prepare(load_scenario("ref-three-robots"))
    c = p.workspace.certification
    return {s.name: s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                                 epsilon=exact(c.epsilon, "epsilon"))}


@pytest.mark.parametrize("name", ["inf_h_printed", "inf_h_active"])
def test_the_form_equals_h_and_is_never_below_zero(three, name):
    spec = three[name]
    assert isinstance(spec.expr, tuple) and len(spec.expr) == 2
    region = spec.region
    F = _compile.point_function(region.symbols, list(spec.expr))
    rng = np.random.default_rng(7)
    P = rng.uniform(region.lo, region.hi, size=(20000, region.dim))
    P = P[region.feasible(P)]
    assert P.shape[0] > 100
    v = F(P)
    assert np.allclose(v[:, 1], v[:, 0], rtol=1e-12, atol=1e-12)
    b = bound_inf(spec.expr, region, max_boxes=2000, budget_s=3000, gap=1e-3, split="absolute",
                  seed=0)
    assert -1e-300 <= b.lower <= b.upper  # the expanded h alone: about -2.4e4 here
    assert b.upper <= 0.126  # the chain's 0.09375 (active) and 0.125 (printed) are below
