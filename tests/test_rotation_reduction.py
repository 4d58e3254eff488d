"""sup_beta over the rotation-reduced region (issue 16): the checker's own reduction
(checker.rotation) holds a rotated copy of every point with the same value, a reduced tree
replays over it, and tampered records are refused."""

from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.transform import log_claim, log_forms
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.rebuilt_regions import quantity_region
from canav_verify.checker.rotation import RotationError, invariant, rotation_reduced
from canav_verify.checker.transformed import transformed
from canav_verify.checker.tree_reader import read_tree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


def _sup_beta(name):
    ws = load_scenario(name)
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_beta"]
    region = quantity_region(p, spec.region.name, delta=c.delta, epsilon=c.epsilon)
    return spec, region, p, c


@pytest.fixture(scope="module")
def team():
    return _sup_beta("ref-two-robots-certified")


def _pairs(region):
    s = list(region.symbols)
    return [(s[0], s[1]), (s[2], s[3])]


def test_invariance_is_proved_for_beta_and_not_with_an_obstacle_or_for_J(team):
    spec, region, p, _ = team
    assert invariant(spec.expr, _pairs(region))
    assert not invariant(p.model.J, _pairs(region))  # J depends on q - x
    fig3, r3, _, _ = _sup_beta("paper-fig3")
    assert not invariant(fig3.expr, _pairs(r3))  # obstacles break the symmetry
    with pytest.raises(RotationError, match="not proved invariant"):
        rotation_reduced(r3, [fig3.expr])


def test_every_point_has_a_rotated_copy_in_the_reduced_region_with_the_same_value(team):
    spec, region, _, _ = team
    red = rotation_reduced(region, [spec.expr])
    syms = list(region.symbols)
    inside = sp.lambdify(syms, region.constraint, "mpmath")
    inside_red = sp.lambdify(syms, red.constraint, "mpmath")
    f = sp.lambdify(syms, spec.expr, "mpmath")
    rng = np.random.default_rng(5)
    found = 0
    with mpmath.workdps(50):
        for P in rng.uniform(region.lo, region.hi, (400, len(syms))):
            z = [mpmath.mpf(float(v)) for v in P]
            if not inside(*z):
                continue
            found += 1
            a = -mpmath.atan2(z[1], z[0])  # q0 onto the non-negative first axis
            c, s = mpmath.cos(a), mpmath.sin(a)
            w = [c * z[0] - s * z[1], mpmath.mpf(0), c * z[2] - s * z[3], s * z[2] + c * z[3],
                 *z[4:]]
            assert all(lo <= float(v) <= hi for v, lo, hi in zip(w, red.lo, red.hi, strict=True)
                       if v != 0) and red.lo[1] == red.hi[1] == 0.0
            assert inside_red(*w)
            assert abs(f(*w) - f(*z)) <= mpmath.mpf(10) ** -30 * abs(f(*z))
    assert found >= 20


@pytest.fixture(scope="module")
def reduced_run(team):
    spec, region, p, c = team
    red_engine = certify_module._rotation_region(spec, spec.expr)
    opts = SearchOptions(budget_s=300, max_boxes=20_000, gap=1e-3, seed=c.seed, split="smear",
                         centered=True)
    b = certify_module._transformed(bound_sup, True)(spec.expr, red_engine, options=opts)
    b = certify_module._widen_sound_side(b)
    tree = read_tree(json.loads(json.dumps(coarsen(
        b.proof, red_engine, log_forms(spec.expr), log_claim(b.sound)).to_dict())))
    return b, tree


def test_a_reduced_tree_replays_over_the_checkers_reduction_only(team, reduced_run):
    spec, region, _, _ = team
    b, tree = reduced_run
    assert b.status == "converged"
    forms, G = transformed("log", "sup", [spec.expr], b.upper)
    red = rotation_reduced(region, forms)
    assert replay_tree(tree, forms, red, G).ok
    # without the reduction the tree does not cover the region (q0 is fixed on a half axis)
    res = replay_tree(tree, forms, region, G)
    assert not res.ok and "root box" in res.message
    # a claim below the witness value is refused
    low, G_low = transformed("log", "sup", [spec.expr], b.lower * (1 - 1e-6))
    assert not replay_tree(tree, low, red, G_low).ok
