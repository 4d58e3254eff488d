"""sup R0 = +inf, proved along a ray from J's exact critical point (issue 16, N >= 2).

``R0 = J (grad_x J)^T Phi x / ||grad_q J||^2`` (:mod:`.moving_target`). At a member ``p*`` of the
collinear family of :mod:`canav_verify.certificates.collinear_family` (two robots on a ray from
the target at ``r_s -+ s/2``, the others on the sweet-spot ring, ``f(s*) = 0``):

* ``grad_q J(p*) = 0`` (the family's critical point), and
* ``grad_x J(p*) = 0``: J's sensing terms depend on ``q_k - x`` and its pair terms on ``q_i -
  q_j`` only, so ``grad_x J = -sum_k 2 (n_k - r_s) u_k = -(2 (-s/2) e + 2 (s/2) e) = 0``;
  hence ``N = (grad_x J)^T Phi x`` vanishes at ``p*``.

Along ``p*(t) = p* + t v`` (``v`` moves the robots only), the mean-value theorem on the
segment, which lies in the box hull ``H`` of the family and of its shift by ``t0 v``, gives for
``t`` in ``(0, t0]``::

    N(p*(t)) = t D_v N(xi),   grad_{q,k} J(p*(t)) = t D_v G_k(xi_k)   (xi, xi_k in H),

so, with ``||grad_q J||^2 = sum_k G_k^2`` (the model's norm, :mod:`canav_verify.symbolic`)::

    t R0(p*(t)) >= inf_H J * inf_H D_v N / sum_k sup_H |D_v G_k|^2 = c.

If ``H`` lies certainly in F3, ``inf_H J > 0``, ``inf_H D_v N > 0`` and some ``D_v G_k`` is
certainly non-zero on ``H`` (so ``grad_q J != 0`` and R0 is defined at ``p*(t)``, ``t > 0``),
then ``R0(p*(t)) >= c / t`` on all of ``(0, t0]``: ``sup_F3 R0 = +inf``. The enclosures are the
engine's interval evaluators here; the checker re-proves the record in arb
(:mod:`canav_verify.checker.unbounded_replay`). The ray needs ``||grad_q J||`` unfloored (a
floor ``> 0`` from ``inf_grad_J`` would make R0 bounded; for a team that floor is never
positive, the family being in F3).

This is about R0 only: the paper's law uses ``R``, whose denominator ``||grad_q J - (J/kappa)
grad beta'/beta'||^2`` does not vanish at ``p*``; the moving-target verdicts keep their own
sound side, and each law's witness side comes from the better of R0's witness point and the
law's own search (:mod:`.law_witness`).
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.certificates.collinear_family import _family
from canav_verify.certificates.conditions.moving_target import RATIO, SPEED, _numerator

__all__ = ["RAY_T0", "directional", "explain_speed", "hull", "prove_ray", "ray_bound", "settle"]

RAY_T0 = (1e-4, 1e-6, 1e-8)
"""Ray lengths ``t0`` tried (metres along the unit direction ``v``), longest first."""


def directional(prepared, numerator, v) -> list:
    """``[J, D_v N, D_v G_0, ..., D_v G_{2N-1}]`` as SymPy expressions (``v`` rational, over
    the robots' coordinates ``q``; ``G = grad_q J`` in the model's engine form)."""
    m = prepared.model
    q = list(m.q)
    dN = sp.Add(*(vk * sp.diff(numerator, s) for vk, s in zip(v, q, strict=True)))
    dG = [sp.Add(*(vk * sp.diff(g, s) for vk, s in zip(v, q, strict=True)))
          for g in m.grad_q_J_engine]
    return [m.J, dN, *dG]


def hull(lo, hi, v, t0) -> tuple[list[float], list[float]]:
    """The box hull of ``[lo, hi]`` and its shift by ``t0 v`` (``v`` over the first
    ``len(v)`` coordinates), exact in rationals and rounded outward to floats."""
    lo2, hi2 = list(map(float, lo)), list(map(float, hi))
    for k, vk in enumerate(v):
        step = Fraction(t0) * Fraction(vk)
        a = Fraction(lo2[k]) + min(step, Fraction(0))
        b = Fraction(hi2[k]) + max(step, Fraction(0))
        lo2[k] = float(a) if Fraction(float(a)) <= a else math.nextafter(float(a), -math.inf)
        hi2[k] = float(b) if Fraction(float(b)) >= b else math.nextafter(float(b), math.inf)
    return lo2, hi2


def ray_bound(J_lo: float, dN_lo: float, dG: list[tuple[float, float]]) -> float | None:
    """``c = J_lo dN_lo / sum_k max(|lo_k|, |hi_k|)^2`` rounded down, or None unless ``J_lo > 0``,
    ``dN_lo > 0`` and some ``[lo_k, hi_k]`` excludes 0 (exact rationals on the floats)."""
    if not (J_lo > 0 and dN_lo > 0 and all(math.isfinite(a) and math.isfinite(b)
                                           for a, b in dG)):
        return None
    if not any(a > 0 or b < 0 for a, b in dG):
        return None
    den = sum(max(abs(Fraction(a)), abs(Fraction(b))) ** 2 for a, b in dG)
    c = Fraction(J_lo) * Fraction(dN_lo) / den
    f = float(c)
    return f if Fraction(f) <= c else math.nextafter(f, 0.0)


def _float_direction(prepared, numerator, point, names) -> np.ndarray | None:
    """``grad_q N`` at the family's midpoint (floats), as a unit vector rounded to 12 bits."""
    q = list(prepared.model.q)
    by_name = {s.name: s for s in [*q, *prepared.model.x]}
    syms = [by_name[n] for n in names]
    F = _compile.point_function(syms, [sp.diff(numerator, s) for s in q])
    g = np.asarray(F(np.array([[point[n] for n in names]])), dtype=float).ravel()
    n = float(np.linalg.norm(g))
    if not (math.isfinite(n) and n > 0):
        return None
    return np.round(g / n * 4096) / 4096


def prove_ray(prepared, region, critical: dict, numerator) -> dict | None:
    """The ray record (module docstring) from the exact critical point ``critical``
    (:func:`~canav_verify.certificates.collinear_family.find_collinear_critical_point`), or None.

    Parameters
    ----------
    prepared : Prepared
    region : Region
        F3 (R0's region), dimensions ``q`` then ``x``.
    critical : dict
        The collinear family's record (``pair``, ``t_pair``, ``others``, ``x``, ``s``,
        ``point``).
    numerator : sympy.Expr
        ``(grad_x J)^T Phi x`` (:func:`.moving_target._numerator`).

    Returns
    -------
    dict or None
        ``critical`` with a ``ray`` entry: ``v`` (hex floats, one per robot coordinate),
        ``t0`` (hex), ``c_lower`` (``t R0 >= c_lower`` on ``(0, t0]``) and the enclosures used.
    """
    m = prepared.model
    v = _float_direction(prepared, numerator, critical["point"], region.names)
    if v is None:
        return None
    vq = [sp.Rational(Fraction(float(a))) for a in v]
    exprs = directional(prepared, numerator, vq)
    E = _compile.interval_evaluator(region.symbols, exprs)
    i, j = (int(k) for k in critical["pair"])
    x = tuple(Fraction(a) for a in critical["x"])
    others = {int(k): Fraction(t) for k, t in critical["others"].items()}
    lo, hi = _family(m, x, i, j, Fraction(critical["t_pair"]), others, *critical["s"])
    for t0 in RAY_T0:
        hlo, hhi = hull(lo, hi, v, t0)
        inside, _ = region.classify(np.array([hlo]), np.array([hhi]))
        if not bool(inside[0]):
            continue
        LO, HI = E(np.array([hlo]), np.array([hhi]))
        dG = [(float(LO[0, k]), float(HI[0, k])) for k in range(2, len(exprs))]
        c = ray_bound(float(LO[0, 0]), float(LO[0, 1]), dG)
        if c is None or not c > 0:
            continue
        return {**critical, "ray": {
            "v": [float(a).hex() for a in v], "t0": float(t0).hex(), "c_lower": c,
            "J_lower": float(LO[0, 0]), "dN_lower": float(LO[0, 1]),
            "statement": "t R0(p* + t v) >= c_lower for every t in (0, t0], p* the family's "
                         "critical point: sup R0 = +inf"}}
    return None


def settle(prepared, specs, brackets: dict, critical: dict | None, grad_floor) -> dict | None:
    """Set ``sup_moving_target_R0`` to ``[+inf, +inf]`` when :func:`prove_ray` proves it from
    ``critical``; returns the ray record for its ``exact_witness`` (None: nothing changed).

    The bracket keeps its witness point (the moving-target laws evaluate ``R`` there, whose
    sup is another quantity) and gets status ``converged``: both sides are proved ``+inf``.
    """
    spec = next((s for s in specs if s.name == RATIO), None)
    if critical is None or spec is None or spec.name not in brackets or (
            grad_floor is not None and grad_floor > 0):
        return None
    rec = prove_ray(prepared, spec.region, critical, _numerator(prepared))
    if rec is None:
        return None
    b = brackets[RATIO]
    t0, c = float.fromhex(rec["ray"]["t0"]), rec["ray"]["c_lower"]
    brackets[RATIO] = dataclasses.replace(
        b, lower=math.inf, upper=math.inf, status="converged",
        message=f"{b.message}; unbounded above (proved): along a ray from J's exact critical "
                f"point p*, where grad_q J and (grad_x J)^T Phi x vanish, t R0(p* + t v) >= "
                f"{c:.4g} for every t in (0, {t0:.3g}], so R0 >= {c:.4g} / t (see "
                "exact_witness.ray; the witness point is the branch and bound's)")
    return rec


def explain_speed(prepared, specs, brackets: dict, ray: dict | None) -> None:
    """Say why ``sup_moving_target_V0``'s sound side is +inf where J has an exact critical
    point, with what V0 does along the proved ray of R0 (floats: evidence, never a bound)."""
    spec = next((s for s in specs if s.name == SPEED), None)
    if ray is None or spec is None or SPEED not in brackets or brackets[SPEED].upper < math.inf:
        return
    names = spec.region.names
    v = np.array([float.fromhex(a) for a in ray["ray"]["v"]] + [0.0] * (len(names) - len(
        ray["ray"]["v"])))
    p0 = np.array([ray["point"][n] for n in names])
    f = spec.expression(None)
    F = _compile.point_function(spec.region.symbols, [f[0] if isinstance(f, tuple) else f])
    vals = [float(np.asarray(F((p0 + t * v)[None, :])).ravel()[0]) for t in (1e-3, 1e-5)]
    b = brackets[SPEED]
    brackets[SPEED] = dataclasses.replace(b, message=(
        f"{b.message}; why the sound side is +inf: V0 = (grad_x J)^T Phi x / ||grad_q J|| is "
        "0/0 at J's exact critical point p* (exact_witness of sup_moving_target_R0), where "
        "both vanish to first order, so every box around p* divides by an enclosure that "
        f"reaches 0; along R0's ray V0(p* + t v) = {vals[0]:.4g} (t = 1e-3), {vals[1]:.4g} "
        "(t = 1e-5) (floats): V0 stays bounded along rays but is discontinuous at p*, and "
        "whether sup V0 is finite is not proved"))
