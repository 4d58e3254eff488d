"""The checker's arb ball runtime: the functions its generated code calls in ball mode.

Integer powers are taken at the two exact ends of the monotone piece (``arb ** 2`` is NaN on
balls containing 0 and ``x * x`` of a ball is not even non-negative); ``sqrt`` after
``nonnegative_part()``; Max/Min are arb's own; Heaviside, Piecewise, sign and the unit vectors
are enclosed with ``arb.union``; ``log`` needs a certainly positive ball. A NaN ball means
unknown (the whole line). The checker's own code (see :mod:`.arb_code`), not the engine's.
"""

from __future__ import annotations

from flint import arb

from canav_verify.checker.arb_truth import FALSE, TRUE, ArbTruth

__all__ = ["NAMESPACE"]

_UNIT = arb(0, 1)  # [-1, 1], exact


def _ball(value) -> arb:
    return value if isinstance(value, arb) else arb(value)


def _rat(p: int, q: int) -> arb:
    return arb(p) / q


def _sqr(x: arb) -> arb:
    # t -> t*t is increasing in |t|: square the exact ends abs_lower/abs_upper (point balls, so
    # no NaN from ** and no dependency effect: a ball times itself is not even non-negative).
    x = _ball(x)
    lo, hi = x.abs_lower(), x.abs_upper()
    return (lo * lo).union(hi * hi)


def _sqrt(x: arb) -> arb:
    x = _ball(x)
    if x < 0:
        return arb.nan()  # no real square root anywhere on the ball
    return x.nonnegative_part().sqrt()


def _pow(x: arb, n: int) -> arb:
    """``x**n`` for an integer ``n >= 2`` from the ends of the monotone piece."""
    x = _ball(x)
    if n % 2 == 0:
        return (x.abs_lower() ** n).union(x.abs_upper() ** n)
    return (x.lower() ** n).union(x.upper() ** n)


def _max(a, b) -> arb:
    return _ball(a).max(_ball(b))


def _min(a, b) -> arb:
    return _ball(a).min(_ball(b))


def _heaviside(x, h0) -> arb:
    x = _ball(x)
    if x > 0:
        return arb(1)
    if x < 0:
        return arb(0)
    return arb(0).union(arb(1)).union(_ball(h0))


def _sign(x) -> arb:
    x = _ball(x)
    if x > 0:
        return arb(1)
    if x < 0:
        return arb(-1)
    if x.is_zero():
        return arb(0)
    if x.is_finite() and x.lower() >= 0:
        return arb(0.5, 0.5)  # [0, 1]
    if x.is_finite() and x.upper() <= 0:
        return arb(-0.5, 0.5)  # [-1, 0]
    return _UNIT


def _piecewise(*pairs) -> arb:
    result = None
    for value, cond in pairs:
        if cond.no:
            continue
        value = _ball(value)
        result = value if result is None else result.union(value)
        if cond.yes:
            break  # later branches cannot be taken
    return arb.nan() if result is None else result


def _unit(component, ax, ay) -> arb:
    c = _ball(component)
    if c.is_zero():
        return arb(0)  # 0 on the box (and 0 at the origin)
    natural = c / _sqrt(_sqr(_ball(ax)) + _sqr(_ball(ay)))
    if not natural.is_finite():  # the box touches the origin: the component's sign bounds it
        if c.is_finite() and c.lower() >= 0:
            return arb(0.5, 0.5)  # [0, 1]
        if c.is_finite() and c.upper() <= 0:
            return arb(-0.5, 0.5)  # [-1, 0]
        return _UNIT
    if not natural.overlaps(_UNIT):
        return _UNIT
    return natural.intersection(_UNIT)


def _unit_x(ax, ay) -> arb:
    return _unit(ax, ax, ay)


def _unit_y(ax, ay) -> arb:
    return _unit(ay, ax, ay)


def _lt(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a < b, a >= b)  # on overlapping balls both are False


def _le(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a <= b, a > b)


def _gt(a, b) -> ArbTruth:
    return _lt(b, a)


def _ge(a, b) -> ArbTruth:
    return _le(b, a)


def _eq(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a == b, a != b)


def _ne(a, b) -> ArbTruth:
    return ~_eq(a, b)


def _log(x) -> arb:
    x = _ball(x)
    if not x > 0:
        return arb.nan()  # not certainly positive: unknown
    return x.log()


def _erfc(x) -> arb:
    return _ball(x).erfc()


def _exp(x) -> arb:  # issue 17 (eq 51)
    return _ball(x).exp()


def _dirac(x, k: int = 0) -> arb:
    """``DiracDelta(x, k)`` (issue 17): 0 where ``x`` is certainly not 0, else unknown."""
    x = _ball(x)
    return arb(0) if (x > 0 or x < 0) else arb.nan()


def _pi() -> arb:  # issue 17
    return arb.pi()


NAMESPACE = {
    "_arb": arb,
    "_rat": _rat,
    "_sqr": _sqr,
    "_sqrt": _sqrt,
    "_pow": _pow,
    "_max": _max,
    "_min": _min,
    "_heaviside": _heaviside,
    "_sign": _sign,
    "_piecewise": _piecewise,
    "_unit_x": _unit_x,
    "_unit_y": _unit_y,
    "_lt": _lt,
    "_le": _le,
    "_gt": _gt,
    "_ge": _ge,
    "_eq": _eq,
    "_ne": _ne,
    "_TRUE": TRUE,
    "_FALSE": FALSE,
    "_log": _log,
    "_erfc": _erfc,
    "_exp": _exp,
    "_dirac": _dirac,
    "_pi": _pi,
}
