"""``log`` in the checker's directed-rounding intervals (:mod:`.directed`), without libm.

Every double ``v > 0`` is ``m 2^e`` with ``m`` in ``[sqrt(1/2), sqrt(2))`` (``frexp`` and a
doubling: exact), and ``log v = e ln 2 + 2 atanh(s)``, ``s = (m - 1) / (m + 1)``, ``|s| <=
3 - 2 sqrt(2) < 0.1716``. ``m - 1`` is exact (Sterbenz), ``m + 1`` and the quotient are
enclosed by the directed operations of :class:`.directed.Batch`, and so is the series
``atanh(s) = sum_{k < K} s^(2k+1) / (2k+1)``; its tail is at most ``|s|^(2K+1) / ((2K+1)(1 -
s^2))``, added as ``[-t, t]`` (``K = 12``: ``t < 2^-62 |s|``). ``ln 2`` is enclosed from arb.
Only ``+``, ``-``, ``*``, ``/`` in a set rounding mode, so the result encloses the exact
``log`` like every other operation of the fast arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from flint import arb

from canav_verify.checker.directed import Batch, from_floats, rat

__all__ = ["log"]

_K = 12
_SQRT_HALF = 0.7071067811865476  # any split point in [1/2, 1) keeps |s| small; this one exact


def _ln2() -> Batch:
    v = arb.const_log2()
    lo = math.nextafter(float(v.lower()), -math.inf)
    hi = math.nextafter(float(v.upper()), math.inf)
    return from_floats(lo, hi)


_LN2 = _ln2()
_TAIL = 1.0 / ((2 * _K + 1) * (1.0 - 0.1716**2)) * (1.0 + 2.0**-40)  # above 1/((2K+1)(1-s^2))


def _log_points(v) -> Batch:
    """An enclosure of ``log v`` for each double ``v > 0`` (finite)."""
    m, e = np.frexp(v)
    small = m < _SQRT_HALF
    m = np.where(small, 2.0 * m, m)
    e = np.where(small, e - 1, e).astype(np.float64)
    num = from_floats(m - 1.0, m - 1.0)
    s = num / (from_floats(m, m) + 1)
    s2 = s.sqr()
    term, total = s, s
    for k in range(1, _K):
        term = term * s2
        total = total + term * rat(1, 2 * k + 1)
    tail = (abs(s).pow(2 * _K + 1) * _TAIL).hi  # rounded up
    total = total + Batch(-tail, tail)
    return from_floats(e, e) * _LN2 + total * 2


def log(x) -> Batch:
    """``log`` of a :class:`.directed.Batch` (increasing): an end at or below 0 gives ``-inf``,
    ``+inf`` gives ``+inf``; an interval with no positive point gives the whole line (no real
    log: it proves nothing)."""
    lo = np.asarray(x.lo, dtype=np.float64)
    hi = np.asarray(x.hi, dtype=np.float64)
    ok_lo = (lo > 0) & np.isfinite(lo)
    ok_hi = (hi > 0) & np.isfinite(hi)
    with np.errstate(all="ignore"):
        a = _log_points(np.where(ok_lo, lo, 1.0)).lo
        b = _log_points(np.where(ok_hi, hi, 1.0)).hi
    a = np.where(ok_lo, a, np.where(lo == math.inf, math.inf, -math.inf))
    b = np.where(ok_hi, b, np.where(hi == math.inf, math.inf, -math.inf))
    none = ~(hi > 0)
    return Batch(np.where(none, -math.inf, a), np.where(none, math.inf, b))
