"""Corner seeds (bounds.seeds._corners, issue 16): every robot where two of its circles
beta'_ij = epsilon cross."""

from __future__ import annotations

import math

import numpy as np
import pytest

from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.seeds import SeedGeometry, _corners
from canav_verify.certificates.certify import _seeded
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


def _geometry(**kw):
    base = dict(n_robots=2, robot_radii=(1.0, 1.0), d={(0, 1): 8.0}, r_s=5.0, delta=1.0,
                epsilon=4.0, R=20.0, target=((0.0, 0.0), 1.0))
    return SeedGeometry(**{**base, **kw})


def test_corners_lie_on_both_circles_just_inside():
    g = _geometry(obstacles=((0.0, -18.0, 2.0),))
    rw, ro = math.sqrt(19.0**2 - 4), math.sqrt(3.0**2 + 4)  # (R - r)^2 - eps, (r + r_o)^2 + eps
    layouts = _corners(g)
    pts = {tuple(np.round(p, 9)) for lay in layouts for p in lay}
    assert len(pts) == 2 and len(layouts) == 2  # two corners, the robots at distinct ones
    for p in map(np.array, pts):
        assert rw - 1e-6 < np.hypot(*p) < rw  # inside the boundary circle
        assert ro < np.hypot(p[0], p[1] + 18.0) < ro + 1e-6  # outside the obstacle's
        assert abs(p[0]) == pytest.approx(math.sqrt(rw**2 - ((rw**2 - ro**2 + 18**2) / 36
                                                            )**2), rel=1e-7)


def test_no_corner_without_crossing_circles():
    assert _corners(_geometry(obstacles=((0.0, 0.0, 2.0),))) == []  # obstacle deep inside
    assert _corners(_geometry()) == []


def test_paper_fig5_sup_grad_beta_over_beta_witness_at_the_corners():
    # both robots at the corners of the boundary and the small obstacle near it: 25.548
    # (the other seeds reached 25.341, the branch and bound's witness 25.297 at 20k boxes)
    ws = load_scenario("paper-fig5")
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_grad_beta_over_beta"]
    b = bound_sup(spec.expr, spec.region, max_boxes=1, n_samples=16, n_starts=0)
    w = _seeded(b, spec, spec.expr, SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon))
    assert w.lower >= 25.548
