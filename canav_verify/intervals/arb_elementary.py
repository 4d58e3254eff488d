"""arb enclosures of ``exp``, ``log``, ``erfc``, ``base**x`` and DiracDelta for the checker.

The runtime names of :mod:`canav_verify.intervals.arb_printer` for eq 51's SNR terms, in both of
its arithmetics: arb balls (:data:`BALL`) and intervals with exact arb ends (:data:`INTERVAL`,
:class:`~canav_verify.intervals.arb_interval.ArbInterval`). arb's own ``exp``, ``log`` and
``erfc`` are rigorous on balls; every function is monotone, so the interval versions take the
outer end of each end point's ball. A domain error (``log`` of a ball or interval that reaches
0 or below) is NaN / the whole line ("unknown"), as in the printers.
"""

from __future__ import annotations

from flint import arb

from canav_verify.intervals.arb_interval import WHOLE, ArbInterval, as_ai

__all__ = ["BALL", "INTERVAL"]


def _ball(value) -> arb:
    return value if isinstance(value, arb) else arb(value)


def _exp(x) -> arb:
    return _ball(x).exp()


def _log(x) -> arb:
    x = _ball(x)
    return x.log() if x > 0 else arb.nan()


def _erfc(x) -> arb:
    return _ball(x).erfc()


def _powc(base, x) -> arb:
    return _exp(_ball(x) * _log(base))


def _pi() -> arb:
    return arb.pi()


def _dirac(x, k: int = 0) -> arb:
    """DiracDelta (from a derivative of a kink): 0 away from 0, unknown on balls reaching 0."""
    x = _ball(x)
    return arb(0) if (x > 0 or x < 0) else arb.nan()


BALL = {"_exp": _exp, "_log": _log, "_erfc": _erfc, "_powc": _powc, "_pi": _pi,
        "_dirac": _dirac}
"""Ball versions (names of the generated code)."""


def _ai_exp(x) -> ArbInterval:
    x = as_ai(x)
    return WHOLE if x.whole else ArbInterval._outer(x.lo.exp(), x.hi.exp())


def _ai_log(x) -> ArbInterval:
    x = as_ai(x)
    if x.whole or not x.lo > 0:
        return WHOLE  # the lower end is -inf (or no real log)
    return ArbInterval._outer(x.lo.log(), x.hi.log())


_ERFC_RANGE = ArbInterval(arb(0), arb(2))


def _ai_erfc(x) -> ArbInterval:
    x = as_ai(x)
    if x.whole:
        return _ERFC_RANGE
    return ArbInterval._outer(x.hi.erfc(), x.lo.erfc())  # decreasing


def _ai_powc(base, x) -> ArbInterval:
    return _ai_exp(as_ai(x) * _ai_log(base))


def _ai_pi() -> ArbInterval:
    p = arb.pi()
    return ArbInterval(p.lower(), p.upper())


def _ai_dirac(x, k: int = 0) -> ArbInterval:
    x = as_ai(x)
    if not x.whole and (x.lo > 0 or x.hi < 0):
        return ArbInterval(arb(0), arb(0))
    return WHOLE


INTERVAL = {"_exp": _ai_exp, "_log": _ai_log, "_erfc": _ai_erfc, "_powc": _ai_powc,
            "_pi": _ai_pi, "_dirac": _ai_dirac}
"""ArbInterval versions (names of the generated code)."""
