"""Chord lengths and their sound enclosures over boxes (canav_verify.channel.geometry/model)."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.channel.geometry import (
    chord_box_bounds,
    chord_length,
    chord_polar,
    point_box_distance,
    point_box_farthest,
)
from canav_verify.channel.snr_model import DeterministicChannel, _abs_angle_range
from canav_verify.scenarios import load_scenario

coord = st.floats(-20, 20, allow_nan=False)


def _chord_numeric(b, q, c, r, n=200_001):
    """Length of the segment b -> q inside the disc by the midpoint rule (error <= L / n)."""
    t = (np.arange(n) + 0.5) / n
    px = b[0] + t * (q[0] - b[0])
    py = b[1] + t * (q[1] - b[1])
    inside = np.hypot(px - c[0], py - c[1]) <= r
    return inside.mean() * math.hypot(q[0] - b[0], q[1] - b[1])


@settings(max_examples=60, deadline=None)
@given(coord, coord, coord, coord, coord, coord, st.floats(0.2, 8))
def test_chord_matches_numeric_integration(bx, by, qx, qy, cx, cy, r):
    exact = float(chord_length(bx, by, qx, qy, cx, cy, r))
    num = _chord_numeric((bx, by), (qx, qy), (cx, cy), r)
    L = math.hypot(qx - bx, qy - by)
    assert 0.0 <= exact <= min(L, 2 * r) + 1e-12
    assert abs(exact - num) <= 4 * L / 200_001 + 1e-9


def test_chord_known_answers():
    # Through the centre: the diameter; base inside: distance to the rim; tangent and miss: 0.
    assert chord_length(0, 0, 10, 0, 5, 0, 2) == pytest.approx(4.0)
    assert chord_length(5, 0, 10, 0, 5, 0, 2) == pytest.approx(2.0)
    assert chord_length(0, 0, 4, 0, 5, 0, 2) == pytest.approx(1.0)  # ends inside the disc
    h = 1.0 / math.sqrt(1.04)  # distance from (5, 2) to the line y = x / 5
    assert chord_length(0, 0, 10, 2, 5, 2, 2) == pytest.approx(2 * math.sqrt(4 - h * h),
                                                               rel=1e-12)
    assert chord_length(0, -2, 10, -2, 5, 0, 2) == 0.0  # tangent
    assert chord_length(0, 3, 10, 3, 5, 0, 2) == 0.0  # misses
    assert chord_length(0, 0, 0, 0, 0, 0, 2) == 0.0  # empty segment


def _chord_mp(rho, phi, D, r):
    """The chord at (rho, phi) in 60-digit arithmetic."""
    with mpmath.workdps(60):
        rho, phi, D, r = (mpmath.mpf(v) for v in (rho, phi, D, r))
        m, h = D * mpmath.cos(phi), D * mpmath.sin(phi)
        if h >= r:
            return 0.0
        s = mpmath.sqrt(r * r - h * h)
        return float(max(mpmath.mpf(0), min(rho, m + s) - max(mpmath.mpf(0), m - s)))


@pytest.mark.parametrize("D, r", [(30.0, 7.0), (3.0, 7.0), (7.0, 7.0), (0.0, 2.0), (1e3, 0.5)])
def test_chord_bounds_contain_high_precision_values_near_tangency(D, r):
    # Degenerate polar boxes (one point) at angles within 1e-15..1e-3 rad of tangency, where the
    # floating-point chord is least accurate: the widened bounds must still contain it.
    tangent = math.asin(min(r / D, 1.0)) if D > 0 else 1.0
    rng = np.random.default_rng(7)
    for dphi in [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, -1e-15, -1e-12, -1e-9, -1e-6]:
        phi = min(max(tangent + dphi, 0.0), math.pi)
        for rho in rng.uniform(0, D + 2 * r + 1, 5):
            lo, hi = chord_box_bounds(rho, rho, phi, phi, D, r)
            exact = _chord_mp(rho, phi, D, r)
            assert float(lo) <= exact <= float(hi)
            assert float(hi) - float(lo) <= 1e-5 * (r + D + rho) + 1e-9


@settings(max_examples=80, deadline=None)
@given(st.floats(0.01, 40), st.floats(0, 20), st.floats(0, math.pi), st.floats(0, 1),
       st.floats(0, 60), st.floats(0.1, 10))
def test_chord_polar_box_encloses_samples(rho0, drho, phi0, dphi, D, r):
    rho1, phi1 = rho0 + drho, min(phi0 + dphi, math.pi)
    lo, hi = chord_box_bounds(rho0, rho1, phi0, phi1, D, r)
    rng = np.random.default_rng(0)
    rho = np.concatenate([[rho0, rho1, rho0, rho1], rng.uniform(rho0, rho1, 60)])
    phi = np.concatenate([[phi0, phi1, phi1, phi0], rng.uniform(phi0, phi1, 60)])
    exact = np.array([_chord_mp(a, b, D, r) for a, b in zip(rho, phi, strict=True)])
    assert np.all(exact >= lo) and np.all(exact <= hi)
    # the floating-point chord agrees with the exact one to the documented accuracy
    assert np.all(np.abs(chord_polar(rho, phi, D, r) - exact) <= 1.2e-7 * (r + D + rho) + 1e-15)


def test_abs_angle_range_known_answers():
    tau = 2 * math.pi
    lo, hi = _abs_angle_range(np.array([0.1, -0.2, 3.0, 6.0, -3.5]),
                              np.array([0.3, 0.1, 3.3, 6.5, -3.0]))
    np.testing.assert_allclose(lo, [0.1, 0.0, tau - 3.3, 0.0, tau - 3.5], atol=1e-11)
    np.testing.assert_allclose(hi, [0.3, 0.2, math.pi, tau - 6.0, math.pi], atol=1e-11)
    assert np.all(lo <= np.array([0.1, 0.0, tau - 3.3, 0.0, tau - 3.5]))  # outward


def test_point_box_distances():
    assert point_box_distance(0, 0, 3, 4, 4, 5) == pytest.approx(5.0)
    assert point_box_distance(3.5, 4.5, 3, 4, 4, 5) == 0.0
    assert point_box_farthest(0, 0, 3, 4, 4, 5) == pytest.approx(math.hypot(4, 5))


def _enclosure_contains_samples(det: DeterministicChannel, x, y, n=30, seed=0):
    lo, hi = det.enclose_cells(x, y).widen()
    rng = np.random.default_rng(seed)
    for _ in range(n):
        u = rng.uniform(size=(len(y) - 1, len(x) - 1))
        v = rng.uniform(size=(len(y) - 1, len(x) - 1))
        px = x[None, :-1] + u * np.diff(x)[None, :]
        py = y[:-1, None] + v * np.diff(y)[:, None]
        s = det.snr_db(px, py)
        assert np.all(s >= lo) and np.all(s <= hi)
    # the corners too (closed cells)
    s = det.snr_db(x[None, :], y[:, None])
    for a in (s[:-1, :-1], s[1:, :-1], s[:-1, 1:], s[1:, 1:]):
        assert np.all(a >= lo) and np.all(a <= hi)
    return lo, hi


def test_cell_enclosure_contains_sampled_snr_paper_layout():
    ws = load_scenario("paper-fig3")
    det = DeterministicChannel.from_workspace(ws)
    x = np.linspace(0.0, 100.0, 101)
    lo, hi = _enclosure_contains_samples(det, x, x)
    # and it is tight enough to be useful: 1 m cells 10 m or more from the base station are
    # well under 1 dB wide (arrays are indexed [iy, ix])
    bx, by = ws.base_station.position
    xc = x[:-1] + 0.5
    far = np.hypot(xc[None, :] - bx, xc[:, None] - by) > 10
    assert np.median((hi - lo)[far]) < 1.0
    assert np.max((hi - lo)[far]) < 6.0


@settings(max_examples=25, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-4, 4), st.floats(-4, 4),
       st.floats(0.3, 3), st.floats(0.1, 3))
def test_cell_enclosure_contains_samples_random_layouts(bx, by, cx, cy, r, a):
    det = DeterministicChannel((bx, by), 80.0, 3.86, 1.0, ((cx, cy, r, a),), 80.0)
    x = np.linspace(-6, 6, 25)
    _enclosure_contains_samples(det, x, x, n=8)
