"""The functions the checker's generated code (:mod:`.arb_code`) calls in the fast arithmetic.

The same source the arb ball and arb end-point runtimes run, over :class:`.directed.Batch`
values (a batch of leaves at once): Max/Min, Abs, Heaviside, sign, Piecewise and the unit
vectors by exact comparisons and selections, relations as three-valued :class:`.directed.Truth`
arrays; ``log`` by :mod:`.directed_log` (frexp and a series in directed rounding, no libm).
``erfc``, ``exp``, ``DiracDelta`` and ``pi`` raise :class:`.directed.Unsupported` (arb takes
over).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from canav_verify.checker import directed_log
from canav_verify.checker.directed import Batch, Truth, Unsupported, const, rat

__all__ = ["NAMESPACE"]

_INF = math.inf


@functools.lru_cache(maxsize=4096)
def _rat(p: int, q: int) -> Batch:
    return rat(p, q)


def _sqr(x) -> Batch:
    return const(x).sqr()


def _sqrt(x) -> Batch:
    return const(x).sqrt()


def _pow(x, n: int) -> Batch:
    return const(x).pow(n)


def _max(a, b) -> Batch:
    return const(a).max(b)


def _min(a, b) -> Batch:
    return const(a).min(b)


def _mask(*arrays):
    shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
    return [np.broadcast_to(a, shape) for a in arrays]


def _heaviside(x, h0) -> Batch:
    x, h = const(x), const(h0)
    pos, neg, lo0, hi0 = _mask(x.lo > 0, x.hi < 0, np.minimum(0.0, h.lo), np.maximum(1.0, h.hi))
    return Batch(np.where(pos, 1.0, np.where(neg, 0.0, lo0)),
                 np.where(pos, 1.0, np.where(neg, 0.0, hi0)))


def _sign(x) -> Batch:
    x = const(x)
    pos, neg = x.lo > 0, x.hi < 0
    zero = (x.lo == 0) & (x.hi == 0)
    nonneg, nonpos = x.lo >= 0, x.hi <= 0
    pos, neg, zero, nonneg, nonpos = _mask(pos, neg, zero, nonneg, nonpos)
    lo = np.select([pos, neg, zero, nonneg, nonpos], [1.0, -1.0, 0.0, 0.0, -1.0], -1.0)
    hi = np.select([pos, neg, zero, nonneg, nonpos], [1.0, -1.0, 0.0, 1.0, 0.0], 1.0)
    return Batch(lo, hi)


def _piecewise(*pairs) -> Batch:
    """The union of the values of the branches that may be taken (a branch certainly taken
    ends the list); the whole line where no branch can be taken."""
    lo = hi = None
    active = True
    for value, cond in pairs:
        v = const(value)
        take = active & ~np.asarray(cond.no)
        vlo, vhi = np.where(take, v.lo, _INF), np.where(take, v.hi, -_INF)
        lo = vlo if lo is None else np.minimum(lo, vlo)
        hi = vhi if hi is None else np.maximum(hi, vhi)
        active = active & ~np.asarray(cond.yes)
    none = lo > hi
    return Batch(np.where(none, -_INF, lo), np.where(none, _INF, hi))


def _unit(component, ax, ay) -> Batch:
    c = const(component)
    natural = c / ((const(ax).sqr() + const(ay).sqr()).sqrt())
    fin = natural.finite()
    cfin = c.finite()
    zero = (c.lo == 0) & (c.hi == 0)
    inside = fin & natural.overlaps(Batch(-1.0, 1.0))
    zero, fin, inside, up, down = _mask(zero, fin, inside, ~fin & cfin & (c.lo >= 0),
                                        ~fin & cfin & (c.hi <= 0))
    lo = np.select([zero, inside, up, down], [0.0, np.maximum(natural.lo, -1.0), 0.0, -1.0],
                   -1.0)
    hi = np.select([zero, inside, up, down], [0.0, np.minimum(natural.hi, 1.0), 1.0, 0.0], 1.0)
    return Batch(lo, hi)


def _unit_x(ax, ay) -> Batch:
    return _unit(ax, ax, ay)


def _unit_y(ax, ay) -> Batch:
    return _unit(ay, ax, ay)


def _lt(a, b) -> Truth:
    a, b = const(a), const(b)
    return Truth(a.hi < b.lo, a.lo >= b.hi)


def _le(a, b) -> Truth:
    a, b = const(a), const(b)
    return Truth(a.hi <= b.lo, a.lo > b.hi)


def _gt(a, b) -> Truth:
    return _lt(b, a)


def _ge(a, b) -> Truth:
    return _le(b, a)


def _eq(a, b) -> Truth:
    a, b = const(a), const(b)
    same = (a.lo == a.hi) & (b.lo == b.hi) & (a.lo == b.lo)
    return Truth(same, (a.hi < b.lo) | (b.hi < a.lo))


def _ne(a, b) -> Truth:
    return ~_eq(a, b)


def _unsupported(name):
    def fn(*args):
        raise Unsupported(f"{name} is not in the fast arithmetic")
    return fn


NAMESPACE = {
    "_arb": const,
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
    "_TRUE": Truth(True, False),
    "_FALSE": Truth(False, True),
    "_log": lambda x: directed_log.log(const(x)),
    "_erfc": _unsupported("erfc"),
    # eq 51's nodes (issue 17): arb decides them
    "_exp": _unsupported("exp"),
    "_dirac": _unsupported("DiracDelta"),
    "_pi": _unsupported("pi"),
}
