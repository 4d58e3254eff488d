"""Convergence of a bracket at 0, where its relative gap says nothing (issue 16).

A bracket ``[lower, upper]`` that contains 0 has a relative gap ``(upper - lower) / max(|lower|,
|upper|)`` of 1 whatever its width: ``inf_beta_grad_J = [-1.1e-298, 0]`` (the witness side
exactly 0 at J's exact critical point, :mod:`canav_verify.checker.exact_witness`) is as tight
as a bracket can be, yet fails the relative test. For such a bracket the test is absolute,
against the quantity's natural scale (:data:`SCALES`)::

    upper - lower <= gap * scale,

which is the relative test of a bracket whose value had the size of the scale. ``scale`` is the
value the quantity takes at the thresholds that define its region, the smallest non-zero value
its condition compares it with:

* ``inf_J`` (eq 51's goal level): ``delta``, the level of ``F_d`` (eq 22);
* ``inf_grad_J``: ``2 sqrt(delta)``, ``||grad J||`` on the level ``J = delta`` of one robot
  (``||grad J|| = 2 sqrt(J)``, :mod:`.exact_forms`);
* ``inf_beta_grad_J``: ``epsilon^P 2 sqrt(delta)``, its value where each of the ``P`` factors of
  ``beta'`` is ``epsilon`` (F3's threshold, eq 26) and ``||grad J||`` is the above.

A bracket of width 0 (``[0, 0]``: both sides proved equal) is converged whatever the quantity.
Only the status and the message change: both sides stay what they are, and a verdict never
reads a status.
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["SCALES", "at_zero", "natural_scale"]

SCALES = {
    "inf_J": "delta (the level of F_d, eq 22)",
    "inf_grad_J": "2 sqrt(delta) (||grad J|| at J = delta for one robot)",
    "inf_beta_grad_J": "epsilon^P 2 sqrt(delta) (each of beta's P factors at epsilon, eq 26)",
}
"""The quantities with a natural scale, and what it is."""


def natural_scale(name: str, *, delta: float, epsilon: float, n_factors: int) -> float | None:
    """The natural scale of ``name`` (:data:`SCALES`), or None when it has none.

    Parameters
    ----------
    name : str
        The quantity's canonical name.
    delta, epsilon : float
        The certification's delta and epsilon (eqs 22, 26).
    n_factors : int
        ``P``, the number of factors ``beta'_ij`` of ``beta'``.
    """
    if name == "inf_J":
        return float(delta)
    if name == "inf_grad_J":
        return 2.0 * math.sqrt(delta)
    if name == "inf_beta_grad_J":
        return float(epsilon) ** int(n_factors) * 2.0 * math.sqrt(delta)
    return None


def at_zero(b, scale: float | None, gap: float):
    """``b`` with status ``converged`` when it contains 0 and meets the absolute test.

    Parameters
    ----------
    b : canav_verify.bounds.bracket.Bracket
    scale : float or None
        The quantity's :func:`natural_scale` (None: only a width-0 bracket converges).
    gap : float
        The relative gap target (``certification.gap``).

    Returns
    -------
    Bracket
        ``b`` unchanged unless it stopped on a budget, contains 0 and has ``upper - lower <=
        gap * scale`` (or width 0); then ``converged`` with the test in its message.
    """
    if b.status != "budget" or not (b.lower <= 0.0 <= b.upper):
        return b
    width = b.upper - b.lower
    if width == 0.0:
        why = "both sides are 0 (width 0)"
    elif scale is not None and math.isfinite(width) and scale > 0 and width <= gap * scale:
        shown = f"{width:.3g}" if width >= 1e-300 else "below 1e-300"  # no subnormal in text
        why = (f"the bracket contains 0, so its relative gap is meaningless; its width "
               f"{shown} <= gap {gap:g} x the natural scale {scale:.6g}")
    else:
        return b
    return dataclasses.replace(
        b, status="converged",
        message=f"{b.message}; converged at 0: {why}")
