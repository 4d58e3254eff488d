"""Claim no_critical_hc4: constraint propagation over the critical equations empties the box.

A critical point of psi (eq 27's phi) in the region of NF(kappa, delta) satisfies, besides the
region's constraints (every ``beta'_k >= 0``, ``J - delta >= 0``, x in the target disc), the
``2N`` critical equations

    F_c = kappa dJ/dq_c - J d(log beta')/dq_c = 0,        c = 1 .. 2N

(``grad log beta' = sum_k grad beta'_k / beta'_k``, eq 34; J's unit vectors written out as
``a / sqrt(a^2 + b^2)``). HC4-revise over these ``P + 2 + 2N`` relations keeps every point of
the box that satisfies all of them; when it empties the box, the box holds no critical point.
Unlike claim (b), which bounds one fixed combination ``u . F`` by interval arithmetic, the
propagation intersects each equation with what the others allow: on paper-fig3's open boxes
with J near delta (where ``|kappa grad J| = J |grad log beta'|`` is small but ``J >= delta``)
it closes most of what (b) leaves.

The claim is offered only on boxes that hold no cone point (:func:`unit_args_clear`): every
vector whose unit vector J uses, ``q_j - x`` and ``q_i - q_k`` over the pair terms, has a
coordinate whose box excludes 0, so that every expression is defined on the whole box (J is not
differentiable at ``q_j = x``, which is never a critical point nor a local minimum; see
:mod:`.cone`). The record holds the code alone: the checker rebuilds the relations from the
workspace (:func:`critical_relations`) and contracts the box itself, in directed rounding
(:mod:`canav_verify.checker.directed_hc4`) and, failing that, in arb
(:mod:`canav_verify.checker.contract`).

Symbolic only (no float arithmetic): shared by the prover and the checker, as :mod:`.cone` is.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from canav_verify.symbolic.functions import UnitX, UnitY, expand_units

__all__ = ["critical_relations", "unit_args_clear", "unit_arguments"]


def critical_relations(region, kappa: float) -> tuple:
    """The relations ``(expr, lo, hi)``, ``lo <= expr <= hi`` (``None``: unbounded side), that
    every critical point of psi in ``region`` satisfies: the region's constraints (closed:
    ``g_k >= 0``) then ``F_c = 0`` for the 2N coordinates of q.

    Parameters
    ----------
    region : NavigationRegion
    kappa : float
        The certified gain (an exact double, taken as the rational it is).

    Returns
    -------
    tuple of (sympy.Expr, int or None, int or None)
    """
    m = region.model
    k = sp.Rational(float(kappa))
    rel = [(g, 0, None) for g in region.constraints]
    for gJ, gl in zip(m.grad_q_J_engine, m.grad_beta_over_beta, strict=True):
        rel.append((k * expand_units(gJ) - m.J * gl, 0, 0))
    return tuple(rel)


def unit_arguments(region) -> tuple | None:
    """The vectors whose unit vectors J's gradient uses, each as its coordinates' pairs of box
    dimensions ``((i, k), (i', k'))`` (the vector is ``(z_i - z_k, z_i' - z_k')``), or None when
    some argument is not such a difference of two box dimensions."""
    syms = list(region.symbols[:-1])
    out = set()
    for g in region.model.grad_q_J_engine:
        for u in g.atoms(UnitX, UnitY):
            pair = []
            for a in u.args:
                terms = sp.Add.make_args(sp.expand(a))
                pos = [t for t in terms if t in syms]
                neg = [-t for t in terms if -t in syms]
                if len(terms) != 2 or len(pos) != 1 or len(neg) != 1:
                    return None
                pair.append((syms.index(pos[0]), syms.index(neg[0])))
            out.add(tuple(pair))
    return tuple(sorted(out))


def unit_args_clear(lo, hi, region) -> np.ndarray:
    """Per box (rows of ``lo``/``hi``, shape (n, 2N+2)): True when the box of every vector of
    :func:`unit_arguments` (``q_j - x``, ``q_i - q_k``) excludes 0 in some coordinate (exact
    float comparisons of the box's ends); all False when the arguments are of another form."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    args = unit_arguments(region)
    ok = np.full(lo.shape[0], args is not None)
    for vec in args or ():
        clear = np.zeros(lo.shape[0], dtype=bool)
        for i, k in vec:
            clear |= (lo[:, i] > hi[:, k]) | (hi[:, i] < lo[:, k])
        ok &= clear
    return ok
