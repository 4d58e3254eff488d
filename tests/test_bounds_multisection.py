"""Multisection (``split_levels``): several tree levels per vectorized step (issue 21)."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.proof import OUTSIDE
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.errors import ArgumentError

X, Y, Z = sp.symbols("x y z", real=True)


def _ball():
    return Region((X, Y, Z), ([-2.0] * 3, [2.0] * 3), X**2 + Y**2 + Z**2 <= 1, name="ball")


@pytest.mark.parametrize(("levels", "contract"), [(2, False), (4, True)])
def test_multisection_brackets_hold_the_exact_extremes_and_replay(levels, contract):
    """sup / inf of x + 2 y - z over the unit ball are +-sqrt(6): with split_levels > 1 the
    brackets hold them, meet the gap, and their trees (inner nodes that were never enclosed)
    re-prove in arb; the tree has as many leaves as splits + 1."""
    reg, f, gap = _ball(), X + 2 * Y - Z, 1e-2
    exact = mpmath.sqrt(6)
    for kind, fn, want in (("sup", bound_sup, exact), ("inf", bound_inf, -exact)):
        b = fn(f, reg, gap=gap, contract=contract, split_levels=levels, batch=64,
               budget_s=30)
        assert b.status == "converged" and b.lower <= want <= b.upper, kind
        assert b.relative_gap <= gap
        assert b.proof.n_leaves == b.proof.n_splits + 1
        assert replay(b.proof, f, reg, b.upper if kind == "sup" else b.lower).ok


def test_multisection_cuts_the_steps_and_keeps_outside_leaves():
    """With few open boxes a step covers several levels: more boxes, but the same sound
    answer; outside leaves are still claimed where the ball excludes a box."""
    reg, f = _ball(), X * Y + Z
    one = bound_sup(f, reg, gap=1e-3, batch=256, budget_s=30)
    many = bound_sup(f, reg, gap=1e-3, batch=256, split_levels=4, budget_s=30)
    assert one.status == many.status == "converged"
    assert max(one.lower, many.lower) <= min(one.upper, many.upper)
    assert many.boxes > one.boxes
    assert np.any(many.proof.leaf_codes == OUTSIDE)


def test_split_levels_is_validated_and_travels_in_the_options():
    reg = _ball()
    for bad in (0, 9, True, 2.0):
        with pytest.raises(ArgumentError, match="split_levels"):
            bound_sup(X, reg, split_levels=bad)
    b = bound_sup(X, reg, options=SearchOptions(gap=1e-3, split_levels=3))
    assert b.lower <= 1.0 <= b.upper


def test_the_fast_configuration_is_sound_and_replays():
    """bench_contractors' recommended configuration (contraction in one round, raised cut,
    absolute split, pattern witness search, multisection) on sup x + 2 y - z over the ball:
    the bracket holds sqrt(6), its witness side is within the gap, and the tree replays."""
    reg, f = _ball(), X + 2 * Y - Z
    b = bound_sup(f, reg, gap=1e-3, contract=True, contract_rounds=1, cut_gap=0.5,
                  split="absolute", n_starts=0, pattern=True, batch=1024, split_levels=6,
                  budget_s=30)
    exact = mpmath.sqrt(6)
    assert b.status == "converged" and b.lower <= exact <= b.upper
    assert b.relative_gap <= 1e-3
    assert replay(b.proof, f, reg, b.upper).ok


def test_contract_rounds_is_validated():
    for bad in (0, 17, True, 1.5):
        with pytest.raises(ArgumentError, match="contract_rounds"):
            bound_sup(X, _ball(), contract=True, contract_rounds=bad)
