"""The raw-array inverses of the contractor after round 6's fast paths (issue 21)."""

from __future__ import annotations

import mpmath
import numpy as np

from canav_verify.intervals import raw


def _hull_of_branches(xl, xh, rl, rh):
    """Reference: the hull of ``x & [rl, rh]`` and ``x & [-rh, -rl]`` (empty: ``lo > hi``)."""
    lo, hi = [], []
    for a, b, c, d in zip(xl, xh, rl, rh, strict=True):
        parts = [(max(a, c), min(b, d)), (max(a, -d), min(b, -c))]
        parts = [p for p in parts if p[0] <= p[1]]
        lo.append(min(p[0] for p in parts) if parts else np.inf)
        hi.append(max(p[1] for p in parts) if parts else -np.inf)
    return np.array(lo), np.array(hi)


def _random_intervals(rng, n, scale=3.0):
    a = rng.uniform(-scale, scale, n)
    b = a + rng.exponential(scale / 2, n) * (rng.random(n) < 0.9)  # some points
    return a, b


def test_branches_is_the_hull_of_the_two_branches():
    rng = np.random.default_rng(6)
    xl, xh = _random_intervals(rng, 4000)
    rl = rng.uniform(0, 2, 4000) * (rng.random(4000) < 0.8)
    rh = rl + rng.exponential(1.0, 4000)
    lo, hi = raw._branches(xl, xh, rl, rh)
    want_lo, want_hi = _hull_of_branches(xl, xh, rl, rh)
    empty = want_lo > want_hi
    assert np.all((lo > hi) == empty)
    assert np.array_equal(lo[~empty], want_lo[~empty])
    assert np.array_equal(hi[~empty], want_hi[~empty])


def test_sqr_and_abs_inverses_keep_every_consistent_point_at_50_digits():
    """Random x and z: every sampled t in x with t^2 in z (and |t| in z), checked at 50 digits,
    lies in the narrowed x; an emptied x holds no such sample."""
    rng = np.random.default_rng(61)
    n = 400
    xl, xh = _random_intervals(rng, n)
    zl, zh = _random_intervals(rng, n, scale=6.0)
    kept = 0
    with np.errstate(all="ignore"):
        for name, inv, f in (("sqr", raw.sqr_inv, lambda t: t * t), ("abs", raw.iabs_inv, abs)):
            cl, ch = inv(zl, zh, xl, xh)
            empty = np.zeros(n, bool)
            nl, nh = raw.narrow(xl, xh, cl, ch, empty)
            for k in range(n):
                for t in rng.uniform(xl[k], xh[k], 12).tolist() + [xl[k], xh[k]]:
                    with mpmath.workdps(50):
                        v = f(mpmath.mpf(t))
                        ok = mpmath.mpf(zl[k]) <= v <= mpmath.mpf(zh[k])
                    if ok:
                        kept += 1
                        assert not empty[k], (name, k, t)
                        assert nl[k] <= t <= nh[k], (name, k, t)
    assert kept > 200


def test_narrow_fast_path_agrees_with_the_general_one():
    """No NaN, nothing emptied: the intersection itself; otherwise NaN ends are ignored and
    emptied elements keep their old ends and are flagged."""
    ol, oh = np.array([0.0, 0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0, 1.0])
    cl, ch = np.array([0.5, np.nan, 2.0, -1.0]), np.array([2.0, 0.25, 3.0, 0.75])
    empty = np.zeros(4, bool)
    nl, nh = raw.narrow(ol, oh, cl, ch, empty)
    assert empty.tolist() == [False, False, True, False]
    assert nl.tolist() == [0.5, 0.0, 0.0, 0.0] and nh.tolist() == [1.0, 0.25, 1.0, 0.75]
    e2 = np.zeros(2, bool)
    nl, nh = raw.narrow(ol[:2], oh[:2], np.array([0.25, -1.0]), np.array([0.5, 2.0]), e2)
    assert not e2.any() and nl.tolist() == [0.25, 0.0] and nh.tolist() == [0.5, 1.0]
