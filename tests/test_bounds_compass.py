"""Compass search for witnesses and the raised objective cut (issue 21)."""

from __future__ import annotations

import itertools

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.compass import compass_search, directions
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.errors import ArgumentError

X, Y = sp.symbols("x y", real=True)


def test_directions_are_the_axes_and_the_pairwise_diagonals():
    D = directions(3)
    assert D.shape == (2 * 3 + 2 * 3 * 2, 3)
    assert len({tuple(r) for r in D}) == D.shape[0]  # no repeat
    want = {tuple(s * e) for e in np.eye(3) for s in (1, -1)}
    want |= {tuple(a * np.eye(3)[i] + b * np.eye(3)[j])
             for i, j in itertools.combinations(range(3), 2) for a in (1, -1) for b in (1, -1)}
    assert {tuple(r) for r in D} == want


def test_compass_search_follows_a_ridge_to_an_active_constraint():
    """max -10 |x - y| - (x - 2)^2 - (y - 2)^2 on x^2 + y^2 <= 2: on the ridge x = y the
    value is -2 (t - 2)^2, so the maximum is at (1, 1) on the circle, where no single-axis
    move improves; every returned point keeps a positive margin."""
    def value(P):
        return -10 * np.abs(P[:, 0] - P[:, 1]) - (P[:, 0] - 2) ** 2 - (P[:, 1] - 2) ** 2

    def margin(P):
        return 2.0 - (P ** 2).sum(axis=1)

    starts = np.array([[0.0, -0.5], [-1.0, 0.3], [0.2, 0.2]])
    out = compass_search(value, margin, np.array([-2.0, -2.0]), np.array([2.0, 2.0]), starts,
                         np.full(starts.shape, 0.5), iters=200)
    assert np.all(margin(out) > 0)
    assert np.all(value(out) >= value(starts))
    assert np.allclose(out, 1.0, atol=1e-4)


def _disc():
    return Region((X, Y), ([-2.0, -2.0], [2.0, 2.0]), X**2 + Y**2 <= 1, name="disc")


@pytest.mark.parametrize("cut_gap", [0.25, 0.5])
def test_a_raised_cut_keeps_the_bracket_sound_within_the_gap_and_replays(cut_gap):
    """sup / inf of x + y on the unit disc are +-sqrt(2): with the cut raised above the
    witness by a share of the gap, the bracket still holds the exact value, meets the gap,
    keeps the sound side at least the raised level, and its tree re-proves in arb."""
    reg, f, gap = _disc(), X + Y, 1e-3
    exact = mpmath.sqrt(2)
    b = bound_sup(f, reg, gap=gap, contract=True, cut_gap=cut_gap, budget_s=30)
    assert b.status == "converged" and b.lower <= exact <= b.upper
    assert b.upper - b.lower <= gap * abs(b.upper)
    assert b.upper >= b.lower + cut_gap * gap * abs(b.lower) * 0.99
    assert replay(b.proof, f, reg, b.upper).ok
    i = bound_inf(f, reg, gap=gap, contract=True, cut_gap=cut_gap, budget_s=30)
    assert i.status == "converged" and i.lower <= -exact <= i.upper
    assert i.upper - i.lower <= gap * abs(i.lower)
    assert replay(i.proof, f, reg, i.lower).ok


def test_cut_gap_is_validated_and_travels_in_the_options():
    reg = _disc()
    for bad in (0.7, -0.1, True, "0.5"):
        with pytest.raises(ArgumentError, match="cut_gap"):
            bound_sup(X, reg, contract=True, cut_gap=bad)
    b = bound_sup(X, reg, options=SearchOptions(gap=1e-3, contract=True, cut_gap=0.5))
    assert b.lower <= 1.0 <= b.upper
