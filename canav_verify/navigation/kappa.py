"""find_kappa: bracket the smallest kappa for which NF(kappa, delta) is certified.

Bisection in log kappa between ``kappa_lo`` and ``kappa_hi``: every trial runs
:func:`~canav_verify.navigation.prover.prove_navigation`; a ``holds`` moves the upper end down,
anything else (a proved failure, or inconclusive) moves the lower end up. NF need not be monotone
in kappa, so the bracket states what was proved at its two ends, nothing in between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from canav_verify.errors import ArgumentError
from canav_verify.navigation.prover import check_gain, prove_navigation

__all__ = ["KappaBracket", "find_kappa"]


@dataclass(frozen=True)
class KappaBracket:
    """Outcome of :func:`find_kappa`.

    Attributes
    ----------
    lower : float or None
        Largest kappa tried that did not hold (None when ``kappa_lo`` already holds).
    lower_verdict : str or None
        ``"fails"`` (proved) or ``"inconclusive"`` at ``lower``.
    upper : float or None
        Smallest kappa tried where NF holds (None when ``kappa_hi`` does not hold).
    trials : tuple of (float, str)
        Every kappa tried with its verdict, in order.
    status : {"bracketed", "holds-at-lower-end", "not-certified"}
    """

    lower: float | None
    lower_verdict: str | None
    upper: float | None
    trials: tuple
    status: str

    @property
    def ratio(self) -> float | None:
        """``upper / lower`` (the bracket's width), when both ends exist."""
        if self.lower is None or self.upper is None:
            return None
        return self.upper / self.lower

    def to_dict(self) -> dict:
        """JSON form."""
        return {"lower": self.lower, "lower_verdict": self.lower_verdict, "upper": self.upper,
                "ratio": self.ratio, "status": self.status,
                "trials": [{"kappa": k, "verdict": v} for k, v in self.trials]}


def find_kappa(prepared, *, delta, kappa_lo: float = 0.5, kappa_hi: float = 100.0,
               rel_tol: float = 0.1, max_trials: int = 10, max_boxes: int = 2_000_000,
               budget_s: float = 60.0, seed: int = 0) -> KappaBracket:
    """Bracket the smallest certified kappa in ``[kappa_lo, kappa_hi]``.

    Parameters
    ----------
    prepared : Prepared
    delta : float
    kappa_lo, kappa_hi : float
        ``0 < kappa_lo < kappa_hi``.
    rel_tol : float
        Stop when ``upper / lower <= 1 + rel_tol``.
    max_trials : int
        Most calls of :func:`prove_navigation`.
    max_boxes, budget_s, seed
        Per trial, as in :func:`prove_navigation`.

    Returns
    -------
    KappaBracket

    Raises
    ------
    ArgumentError
        For ``kappa_lo <= 0`` or an empty range (``kappa_hi <= kappa_lo``).
    """
    lo = check_gain(kappa_lo, "kappa_lo")
    hi = check_gain(kappa_hi, "kappa_hi")
    if not hi > lo:
        raise ArgumentError(f"kappa_hi: the range [{kappa_lo!r}, {kappa_hi!r}] is empty "
                            "(kappa_hi must be > kappa_lo)")
    rel_tol = check_gain(rel_tol, "rel_tol")
    if isinstance(max_trials, bool) or not isinstance(max_trials, int) or max_trials < 2:
        raise ArgumentError(f"max_trials: must be an integer >= 2, got {max_trials!r}")
    trials = []

    def run(k):
        r = prove_navigation(prepared, kappa=k, delta=delta, max_boxes=max_boxes,
                             budget_s=budget_s, seed=seed)
        trials.append((k, r.verdict))
        return r.verdict

    if run(hi) != "holds":
        return KappaBracket(hi, trials[-1][1], None, tuple(trials), "not-certified")
    v_lo = run(lo)
    if v_lo == "holds":
        return KappaBracket(None, None, lo, tuple(trials), "holds-at-lower-end")
    upper, lower, lower_v = hi, lo, v_lo
    while len(trials) < max_trials and upper / lower > 1 + rel_tol:
        mid = math.exp((math.log(lower) + math.log(upper)) / 2)
        v = run(mid)
        if v == "holds":
            upper = mid
        else:
            lower, lower_v = mid, v
    return KappaBracket(lower, lower_v, upper, tuple(trials), "bracketed")
