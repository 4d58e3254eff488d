"""Verdicts of sufficient conditions from brackets (DESIGN 3.3).

For a condition ``value < threshold`` (or ``<=``, ``>``, ``>=``) where ``value`` is known only as a
bracket ``[lower, upper]``:

* ``holds`` when the sound side proves it (e.g. ``upper < threshold``);
* ``fails`` when the witness side disproves it (e.g. ``lower >= threshold``);
* ``inconclusive`` otherwise, with the gap that separates the two.

``not-applicable`` (issue 17) is the verdict of a lemma whose proof does not cover the
deployment (eq 51's receiver, where J is not C^1): it is never decided from a bracket, and a
conjunction that contains it cannot hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from canav_verify.errors import ArgumentError

__all__ = ["HOLDS", "FAILS", "INCONCLUSIVE", "NOT_APPLICABLE", "VERDICTS", "Decision", "decide",
           "combine"]

HOLDS, FAILS, INCONCLUSIVE = "holds", "fails", "inconclusive"
NOT_APPLICABLE = "not-applicable"  # issue 17 (helper "noise"): a lemma that does not apply
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_APPLICABLE)
_OPS = ("<", "<=", ">", ">=")


@dataclass(frozen=True)
class Decision:
    """The verdict of ``value OP threshold`` with the numbers behind it.

    Attributes
    ----------
    verdict : {"holds", "fails", "inconclusive"}
    op : str
        One of ``<``, ``<=``, ``>``, ``>=``.
    value : tuple of float
        Bracket of the left-hand side.
    threshold : tuple of float
        Bracket of the right-hand side (a point for a gain).
    gap : float
        For ``inconclusive``: how far the sound side is from proving the condition (0 otherwise).
    """

    verdict: str
    op: str
    value: tuple[float, float]
    threshold: tuple[float, float]
    gap: float


def decide(value: tuple[float, float], op: str, threshold) -> Decision:
    """Decide ``value OP threshold`` from brackets.

    Parameters
    ----------
    value : (float, float)
        Bracket ``(lower, upper)`` of the left-hand side.
    op : {"<", "<=", ">", ">="}
    threshold : float or (float, float)
        The right-hand side, a number or a bracket.
    """
    if op not in _OPS:
        raise ArgumentError(f"op: must be one of {_OPS}, got {op!r}")
    v_lo, v_hi = (float(v) for v in value)
    if isinstance(threshold, tuple | list):
        t_lo, t_hi = (float(t) for t in threshold)
    else:
        t_lo = t_hi = float(threshold)
    if any(math.isnan(z) for z in (v_lo, v_hi, t_lo, t_hi)):
        raise ArgumentError("value/threshold: NaN in a bracket")
    if v_lo > v_hi or t_lo > t_hi:
        raise ArgumentError("value/threshold: lower > upper in a bracket")
    if op == "<":
        proved, refuted, gap = v_hi < t_lo, v_lo >= t_hi, v_hi - t_lo
    elif op == "<=":
        proved, refuted, gap = v_hi <= t_lo, v_lo > t_hi, v_hi - t_lo
    elif op == ">":
        proved, refuted, gap = v_lo > t_hi, v_hi <= t_lo, t_hi - v_lo
    else:
        proved, refuted, gap = v_lo >= t_hi, v_hi < t_lo, t_hi - v_lo
    verdict = HOLDS if proved else FAILS if refuted else INCONCLUSIVE
    if verdict != INCONCLUSIVE or math.isnan(gap):
        gap = 0.0
    return Decision(verdict, op, (v_lo, v_hi), (t_lo, t_hi), float(gap))


def combine(verdicts) -> str:
    """Verdict of a conjunction: fails if any fails, else not-applicable if any does not apply,
    holds if all hold, else inconclusive."""
    verdicts = list(verdicts)
    for v in verdicts:
        if v not in VERDICTS:
            raise ArgumentError(f"verdicts: unknown verdict {v!r}")
    if any(v == FAILS for v in verdicts):
        return FAILS
    if any(v == NOT_APPLICABLE for v in verdicts):
        return NOT_APPLICABLE
    if all(v == HOLDS for v in verdicts):
        return HOLDS
    return INCONCLUSIVE
