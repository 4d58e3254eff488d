"""A wider multi-start witness search for Lemma 5's ``inf_eps_ij`` (issue 16).

The engine's own witness search (2,048 samples, 8 polished starts) misses the infimum of eq
42's ``-Gamma / |Xi|`` on paper-fig2: it reported 264.28 for obstacle 1, where 100,000 samples
and 16 polished starts find 172.11 (the centred sound side is 172.07). The infimum lies
inside the 4-dimensional region, away from the boundaries the structured seeds
(:mod:`canav_verify.bounds.seeds`) sit on, so a plain wider search is what finds it.
Deterministic for a seed; the value recorded is the outward-rounded enclosure of the original
form at the point (a proved witness side).
"""

from __future__ import annotations

import dataclasses
import math

from canav_verify.bounds.witness import WitnessSearch
from canav_verify.errors import CanavError

__all__ = ["N_SAMPLES", "N_STARTS", "widened"]

N_SAMPLES = 100_000
"""Uniform samples of the root box (the feasible ones are ranked)."""
N_STARTS = 16
"""Best samples polished locally."""


def widened(b, spec, form, *, seed: int, gap: float):
    """``b`` with its witness side from the wider search when that is better.

    Parameters
    ----------
    b : canav_verify.bounds.bracket.Bracket
        An ``inf`` bracket over ``spec.region``.
    spec : QuantitySpec
    form : sympy.Expr
        The original expression (the witness side is evaluated with it).
    seed : int
        The certificate's seed.
    gap : float
        The relative gap target: a bracket the better witness brings within it is
        ``converged``.
    """
    if b.kind != "inf" or b.status in ("converged", "empty-region"):
        return b
    res = WitnessSearch(form, spec.region, "min").run(
        seed=seed, n_samples=N_SAMPLES, n_starts=N_STARTS, maxiter=200)
    if res.point is None or not math.isfinite(res.value) or not res.value < b.upper:
        return b
    if res.value < b.lower:
        raise CanavError(f"internal error: {spec.name}: a witness value {res.value!r} lies "
                         f"below the sound side {b.lower!r}")
    w = dict(zip(spec.region.names, (float(v) for v in res.point), strict=True))
    msg = (b.message + "; " if b.message else "") + (
        f"witness side from a wider multi-start search ({N_SAMPLES:,} samples, {N_STARTS} "
        "polished)")
    out = dataclasses.replace(b, upper=float(res.value), witness=w, message=msg)
    if out.status == "budget" and out.relative_gap <= gap:
        out = dataclasses.replace(out, status="converged",
                                  message=msg + f" (relative gap <= {gap:g})")
    return out
