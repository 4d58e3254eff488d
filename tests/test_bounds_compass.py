"""Compass search for witnesses and the raised objective cut (issue 21)."""

from __future__ import annotations

import itertools

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.compass import _gradients, _restore, compass_search, directions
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


def _circle_ridge():
    """max x + y - 10 |x - y| on x^2 + y^2 <= 2: the maximum 2 is at (1, 1), on the circle
    and on the ridge x = y (a kink: no axis move improves on the ridge)."""
    def value(P):
        return P[:, 0] + P[:, 1] - 10 * np.abs(P[:, 0] - P[:, 1])

    def rel(P):
        return (2.0 - (P ** 2).sum(axis=1))[:, None]

    return value, rel


def test_restoration_and_pattern_moves_slide_along_the_circle_on_the_ridge():
    """From the far side of the circle, with restoration onto the conjunct and pattern moves,
    every start reaches (1, 1) (value 2 within 1e-5), keeps a positive margin and never loses
    value."""
    value, rel = _circle_ridge()
    lo, hi = np.array([-2.0, -2.0]), np.array([2.0, 2.0])
    starts = np.array([[-1.0, -0.9], [-1.2, 0.5], [0.3, -1.3]])
    step = np.full(starts.shape, 0.5)
    out = compass_search(value, lambda P: rel(P)[:, 0], lo, hi, starts, step, iters=80,
                         relations=rel, pattern=(1.0, 2.0, 4.0))
    assert np.all(rel(out)[:, 0] > 0)
    assert np.all(value(out) >= value(starts))
    assert np.all(value(out) > 2.0 - 1e-5)
    assert np.allclose(out, 1.0, atol=1e-5)


def test_restoration_puts_violating_points_just_inside_the_boundary():
    """Points outside the circle x^2 + y^2 <= 2, moved along the conjunct's gradient at
    nearby points, end inside with a margin below 5 % of their violation (Newton along a
    nearby gradient overshoots by the square of the correction)."""
    _, rel = _circle_ridge()
    lo, hi = np.array([-2.0, -2.0]), np.array([2.0, 2.0])
    base = np.array([[1.0, 1.0], [-1.4, 0.1], [0.0, -1.41]])
    N = _gradients(rel, base, np.arange(2))
    assert np.allclose(N[:, 0, :], -2 * base, atol=1e-5)
    P = base + np.array([[0.05, -0.02], [-0.03, 0.02], [0.01, -0.04]])
    assert np.all(rel(P)[:, 0] < 0)
    R, E = _restore(rel, P, N, 1, lo, hi)
    assert np.allclose(E, rel(R))
    assert np.all(rel(R)[:, 0] >= 0)
    assert np.all(rel(R)[:, 0] <= 0.05 * np.abs(rel(P)[:, 0]))


def test_bound_sup_with_pattern_finds_the_witness_on_a_circle_and_a_ridge():
    """The engine with pattern=True: sup of x + y - 10 |x - y| over the disc x^2 + y^2 <= 2 is
    2, at (1, 1); the bracket holds it, its witness side is within the gap, and the tree
    replays."""
    reg = Region((X, Y), ([-2.0, -2.0], [2.0, 2.0]), X**2 + Y**2 <= 2, name="disc2")
    f = X + Y - 10 * sp.Abs(X - Y)
    b = bound_sup(f, reg, gap=1e-3, contract=True, cut_gap=0.5, pattern=True, n_starts=0,
                  budget_s=30)
    assert b.status == "converged" and b.lower <= 2.0 <= b.upper
    assert b.lower >= 2.0 * (1 - 1e-3)
    assert replay(b.proof, f, reg, b.upper).ok


def test_pattern_is_validated():
    with pytest.raises(ArgumentError, match="pattern"):
        bound_sup(X, _disc(), contract=True, pattern=1)
