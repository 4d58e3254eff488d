"""Sound enclosures of ``exp``, ``log``, ``log10``, ``b**x`` and ``erfc`` (eq 51's SNR terms).

The communication-noise objective (eq 51) has ``erfc(sqrt(10^(SNR/10)))`` with the SNR a
``log10`` of the distance; its gradient adds ``exp(-u^2)``. numpy's ``exp``/``log`` and scipy's
``erfc`` are not correctly rounded and document no proved error bound, so they are not used for
the sound ends. Every function here is monotone, so each end of a result is one rigorous point
enclosure: the end point goes through range reduction and a short polynomial, computed with the
correctly rounded ``+ - * /`` and one outward ulp per operation (as
:mod:`canav_verify.intervals.arith`), plus a proved bound of the truncation error.

* ``exp(t) = 2^k 2^(j/256) e^r``, ``n = 256 k + j = round(256 t / ln 2)``, ``r = t - n ln2/256``,
  ``|r| <= 0.00136``; ``e^r = P4(r) + e^xi r^5 / 120`` (Taylor, Lagrange remainder,
  ``|.| < 4.1e-17``). ``2^(j/256)`` and ``ln 2`` are tabulated as outward-rounded doubles of arb balls
  computed at 200 bits. ``ldexp`` is exact except in the subnormal range, where one extra
  outward ulp covers its rounding.
* ``log(x) = e ln 2 + 2 atanh(s)``, ``x = 2^e m``, ``m`` in ``[0.7071, 1.4143)``,
  ``s = (m - 1)/(m + 1)``, ``|s| <= 0.17158``; ``atanh(s) = sum_{k<12} s^(2k+1)/(2k+1) + rem``,
  ``|rem| <= |s|^25 / (25 (1 - s^2)) < 4e-21`` (geometric tail).
* ``erfc(x)`` for ``0 <= x < 6``: Taylor polynomial of degree 9 about the nearest node
  ``a = m/16`` (``|h| = |x - a| <= 1/32``, ``h`` exact by Sterbenz's lemma) with coefficients
  ``erfc^(k)(a)/k! = (-1)^k (2/sqrt(pi)) H_{k-1}(a) e^(-a^2) / k!`` tabulated from arb. The
  remainder is ``erfc^(10)(xi) h^10 / 10!`` and Cramer's inequality
  ``|H_n(y)| <= 1.086435 2^(n/2) sqrt(n!) e^(y^2/2)`` (Abramowitz and Stegun 22.14.17) bounds it
  by ``(2/sqrt(pi)) 1.0865 sqrt(2^9 9!) e^(-xi^2/2) / (32^10 10!)``, with ``xi >= a - 1/32``
  (below 4.1e-18 absolute).
* ``erfc(x)`` for ``x >= 6``: ``2 e^(-x^2) / (sqrt(pi) (x + sqrt(x^2 + 2))) < erfc(x) <=
  2 e^(-x^2) / (sqrt(pi) (x + sqrt(x^2 + 4/pi)))`` (DLMF 7.8.2); ``erfc(x) = 2 - erfc(-x)``.

The engine needs only enclosures, not tight ones; absolute widths are about 1e-16 (the tests
compare every function with mpmath at 50 digits).
"""

from __future__ import annotations

import math

import numpy as np
from flint import arb, ctx

from canav_verify.intervals.arith import Interval, _make, _quietly, as_interval
from canav_verify.intervals.rounding import _down, _up

__all__ = ["erfc", "exp", "log", "log10", "pow_const", "LN2", "LN10", "PI", "SQRT_PI"]

_INF = np.inf
_TINY = 5e-324  # the smallest subnormal


# -- tables (arb at 200 bits, rounded outward to doubles) --------------------------------------
def _enclose(ball: arb) -> tuple[float, float]:
    """Outward doubles around an arb ball (its exact ends, then one more ulp each way)."""
    lo, hi = float(ball.lower()), float(ball.upper())
    return float(np.nextafter(lo, -_INF)), float(np.nextafter(hi, _INF))


def _tables():
    old = ctx.prec
    ctx.prec = 200
    try:
        ln2 = _enclose(arb.const_log2())
        ln10 = _enclose(arb.const_log10())
        pi = _enclose(arb.pi())
        sqrt_pi = _enclose(arb.const_sqrt_pi())
        step = _enclose(arb.const_log2() / 256)
        pow2 = np.array([_enclose(arb(2) ** (arb(j) / 256)) for j in range(256)])
        two_over_sqrt_pi = 2 / arb.const_sqrt_pi()
        coef = np.empty((_ERFC_NODES + 1, _ERFC_DEGREE + 1, 2))
        for m in range(_ERFC_NODES + 1):
            a = arb(m) / 16
            scale = two_over_sqrt_pi * (-(a * a)).exp()
            coef[m, 0] = _enclose(a.erfc())
            h_prev, h = arb(0), arb(1)  # H_{-1} (unused), H_0
            fact = arb(1)
            for k in range(1, _ERFC_DEGREE + 1):  # c_k uses H_{k-1}
                fact *= k
                coef[m, k] = _enclose((-1) ** k * scale * h / fact)
                h_prev, h = h, 2 * a * h - 2 * (k - 1) * h_prev
        return ln2, ln10, pi, sqrt_pi, step, pow2, coef
    finally:
        ctx.prec = old


_ERFC_NODES = 96  # nodes m/16, m = 0..96: the Taylor branch covers [0, 6)
_ERFC_DEGREE = 9
_ERFC_SPLIT = 6.0
LN2, LN10, PI, SQRT_PI, _STEP, _POW2, _ERFC_COEF = _tables()
"""``(lo, hi)`` doubles around ln 2, ln 10, pi and sqrt(pi) (the printers' constants)."""

# Cramer's inequality (A&S 22.14.17) for the degree-9 Taylor remainder, per node: 1.0865 >=
# 1.086435; 2/sqrt(pi) < 1.1284; the bound is rounded up generously (factor 1.01).
_ERFC_REM = np.array([
    1.01 * 1.1284 * 1.0865 * math.sqrt(2**9 * math.factorial(9)) / math.factorial(10)
    * 32.0**-10 * math.exp(-max(0.0, m / 16 - 1 / 32) ** 2 / 2)
    for m in range(_ERFC_NODES + 1)
])
_EXP_REM = 4.1e-17  # >= 0.00137^5 e^0.00137 / 120 (degree-4 Taylor remainder)
_LOG_TERMS = 12
_LOG_REM = 2 * 0.17158 ** (2 * _LOG_TERMS + 1) / ((2 * _LOG_TERMS + 1) * (1 - 0.17158**2)) * 1.01
_LOG_COEF = np.array([_enclose(arb(1) / (2 * k + 1)) for k in range(_LOG_TERMS)])
_EXP_COEF = np.array([_enclose(arb(1) / math.factorial(k)) for k in range(5)])
_SQRT_HALF = 0.7071067811865476
_FOUR_OVER_PI_LO = float(np.nextafter(4.0 / PI[1], -_INF))
_TWO_OVER_SQRT_PI = (float(np.nextafter(2.0 / SQRT_PI[1], -_INF)),
                     float(np.nextafter(2.0 / SQRT_PI[0], _INF)))


# -- helpers on (lo, hi) end arrays --------------------------------------------------------------
def _mul_point(h, lo, hi):
    """``h * [lo, hi]`` for a point array ``h`` (outward)."""
    a, b = h * lo, h * hi
    neg = h < 0
    return _down(np.where(neg, b, a)), _up(np.where(neg, a, b))


def _horner_point(coef_lo, coef_hi, h):
    """Enclose ``sum_k c_k h^k`` at the point ``h``; ``coef_*[..., k]`` are the c_k ends."""
    lo, hi = coef_lo[..., -1], coef_hi[..., -1]
    for k in range(coef_lo.shape[-1] - 2, -1, -1):
        lo, hi = _mul_point(h, lo, hi)
        lo, hi = _down(lo + coef_lo[..., k]), _up(hi + coef_hi[..., k])
    return lo, hi


def _mul_pos(alo, ahi, blo, bhi):
    """Product of two non-negative intervals (outward)."""
    return _down(alo * blo), _up(ahi * bhi)


# -- exp -----------------------------------------------------------------------------------------
def _exp_side(t, upper: bool):
    """A lower (``upper=False``) or upper bound of ``exp(t)`` for each double of ``t``."""
    tt = np.clip(t, -800.0, 800.0)
    n = np.rint(tt * (256.0 / LN2[0]))
    k = np.floor(n / 256.0)
    j = (n - 256.0 * k).astype(np.intp)
    # r = tt - n * step, step in [_STEP]; n is an exact integer, its product rounded outward
    if upper:  # the largest r: subtract a lower bound of n * step
        r = _up(tt - _down(np.where(n >= 0, n * _STEP[0], n * _STEP[1])))
    else:
        r = _down(tt - _up(np.where(n >= 0, n * _STEP[1], n * _STEP[0])))
    lo, hi = _horner_point(_EXP_COEF[:, 0], _EXP_COEF[:, 1], r)  # P4 increasing on |r| < 1
    if upper:
        v = _up(_up(hi + _EXP_REM) * _POW2[j, 1])
        return _up(np.ldexp(v, k.astype(np.int64)))
    v = _down(_down(lo - _EXP_REM) * _POW2[j, 0])  # the remainder r^5 e^xi / 120 has r's sign
    v = np.maximum(_down(np.ldexp(v, k.astype(np.int64))), 0.0)
    return np.where(t < -800.0, 0.0, v)


def _monotone(side, x: Interval, increasing: bool) -> Interval:
    """Apply a monotone function given by its one-sided point bounds ``side(t, upper)``."""
    if increasing:
        return _make(side(x.lo, False), side(x.hi, True))
    return _make(side(x.hi, False), side(x.lo, True))


@_quietly
def exp(x) -> Interval:
    """Enclosure of ``exp(x)`` (increasing; ``[0, 5e-324]`` far below, ``inf`` above 709.8).

    Parameters
    ----------
    x : Interval or float
    """
    return _monotone(_exp_side, as_interval(x), increasing=True)


# -- log -----------------------------------------------------------------------------------------
def _log_points(x):
    """``(lo, hi)`` around ``log(x)`` for doubles ``x > 0`` (``x = inf`` gives ``hi = inf``)."""
    xf = np.minimum(x, np.finfo(np.float64).max)
    f, e = np.frexp(xf)
    small = f < _SQRT_HALF
    m = np.where(small, 2.0 * f, f)  # exact
    e = np.where(small, e - 1, e).astype(np.float64)
    num = m - 1.0  # exact (Sterbenz)
    den_lo, den_hi = _down(m + 1.0), _up(m + 1.0)
    pos = num >= 0
    s_lo = _down(np.where(pos, num / den_hi, num / den_lo))
    s_hi = _up(np.where(pos, num / den_lo, num / den_hi))
    mag = np.maximum(np.abs(s_lo), np.abs(s_hi))
    mig = np.where(pos, np.maximum(s_lo, 0.0), np.maximum(-s_hi, 0.0))
    u_lo, u_hi = np.maximum(_down(mig * mig), 0.0), _up(mag * mag)
    a_lo, a_hi = _LOG_COEF[-1, 0], _LOG_COEF[-1, 1]
    for k in range(_LOG_TERMS - 2, -1, -1):  # A(u) = sum u^k / (2k+1), all terms >= 0
        a_lo, a_hi = _mul_pos(u_lo, u_hi, a_lo, a_hi)
        a_lo, a_hi = _down(a_lo + _LOG_COEF[k, 0]), _up(a_hi + _LOG_COEF[k, 1])
    # atanh(s) = s A(s^2) + rem, s of one sign (num's), A > 0
    t_lo = _down(_down(np.where(pos, s_lo * a_lo, s_lo * a_hi)) - _LOG_REM)
    t_hi = _up(_up(np.where(pos, s_hi * a_hi, s_hi * a_lo)) + _LOG_REM)
    t_lo, t_hi = _down(2.0 * t_lo), _up(2.0 * t_hi)
    el, eh = _mul_point(e, LN2[0], LN2[1])
    lo, hi = _down(el + t_lo), _up(eh + t_hi)
    hi = np.where(x == _INF, _INF, hi)
    return lo, hi


@_quietly
def log(x) -> Interval:
    """Enclosure of the natural ``log(x)`` (increasing).

    An end at or below 0 gives ``-inf``; an interval with no positive point (no real log: an
    error in the model) gives the whole line, never NaN.

    Parameters
    ----------
    x : Interval or float
    """
    x = as_interval(x)
    lo, _ = _log_points(np.where(x.lo > 0.0, x.lo, 1.0))
    _, hi = _log_points(np.where(x.hi > 0.0, x.hi, 1.0))
    lo = np.where(x.lo > 0.0, lo, -_INF)
    hi = np.where(x.hi > 0.0, hi, _INF)
    return _make(lo, hi)


_INV_LN10 = _make(float(np.nextafter(1.0 / LN10[1], -_INF)),
                  float(np.nextafter(1.0 / LN10[0], _INF)))


def log10(x) -> Interval:
    """Enclosure of ``log10(x) = log(x) / ln 10`` (conventions of :func:`log`).

    Parameters
    ----------
    x : Interval or float
    """
    return log(x) * _INV_LN10


def pow_const(base, x) -> Interval:
    """Enclosure of ``base**x = exp(x ln(base))`` for a constant ``base > 0``.

    Parameters
    ----------
    base : Interval or float
        Positive (a base with a point at or below 0 gives the conventions of :func:`log`).
    x : Interval or float
    """
    return exp(as_interval(x) * log(base))


# -- erfc ----------------------------------------------------------------------------------------
def _erfc_nonneg(x, upper: bool):
    """A lower or upper bound of ``erfc(x)`` for doubles ``x >= 0`` (``inf`` allowed)."""
    out = np.empty_like(x)
    near = x < _ERFC_SPLIT
    if near.any():
        xs = x[near]
        m = np.rint(xs * 16.0)
        h = xs - m / 16.0  # exact (Sterbenz); |h| <= 1/32
        mi = m.astype(np.intp)
        c = _ERFC_COEF[mi]
        plo, phi = _horner_point(c[..., 0], c[..., 1], h)
        rem = _ERFC_REM[mi]
        out[near] = _up(phi + rem) if upper else np.maximum(_down(plo - rem), 0.0)
    far = ~near
    if far.any():
        xs = np.minimum(x[far], 1e150)  # erfc(1e150) < 5e-324: the bounds below still hold
        # DLMF 7.8.2: 2 e^{-x^2} / (sqrt(pi)(x + sqrt(x^2 + 2))) < erfc(x)
        #             <= 2 e^{-x^2} / (sqrt(pi)(x + sqrt(x^2 + 4/pi)))
        if upper:
            x2 = _down(xs * xs)
            e = _exp_side(-x2, True)
            den = _down(xs + _down(np.sqrt(_down(x2 + _FOUR_OVER_PI_LO))))
            g = _up(_up(_TWO_OVER_SQRT_PI[1] * e) / den)
            out[far] = np.where(x[far] == _INF, 0.0, g)
        else:
            x2 = _up(xs * xs)
            e = _exp_side(-x2, False)
            den = _up(xs + _up(np.sqrt(_up(x2 + 2.0))))
            out[far] = np.maximum(_down(_down(_TWO_OVER_SQRT_PI[0] * e) / den), 0.0)
    return out


def _erfc_side(x, upper: bool):
    """A lower or upper bound of ``erfc(x)`` (``erfc(x) = 2 - erfc(-x)`` below 0)."""
    neg = x < 0
    if not neg.any():
        return np.minimum(_erfc_nonneg(x, upper), 2.0)
    v = _erfc_nonneg(np.abs(x), upper)
    w = _erfc_nonneg(np.abs(x), not upper)
    v = np.where(neg, _up(2.0 - w) if upper else _down(2.0 - w), v)
    return np.clip(v, 0.0, 2.0)


@_quietly
def erfc(x) -> Interval:
    """Enclosure of the complementary error function (decreasing, values in ``[0, 2]``).

    Parameters
    ----------
    x : Interval or float
    """
    return _monotone(_erfc_side, as_interval(x), increasing=False)
