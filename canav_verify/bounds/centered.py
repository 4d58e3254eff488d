"""Mean-value (centred) enclosures and the smear split rule.

The natural interval extension of ``u`` over a box of width ``w`` overestimates by ``O(w)``; the
mean-value form

    u(X) ⊆ u(c) + sum_k  du/dz_k(X) * (X_k - c_k),      c in X,

overestimates by ``O(w^2)`` (the interval gradient has width ``O(w)`` and multiplies
``X_k - c_k = O(w)``). Near an extremum where the objective is flat in some directions (an
invariance such as a rotation of the whole team) first-order bounds need ``(1/w)^k`` boxes on
the flat set; second-order bounds need far fewer.

An objective of the form ``sqrt(u)`` (a norm) is not differentiable where ``u = 0``; the
centred form is applied to ``u`` and the square root (monotone, exact in intervals) afterwards.
:func:`centered_parts` derives ``(outer, inner, gradient)`` once, symbolically, from the SymPy
form; the engine encloses it with float64 intervals (:func:`centered_evaluator`) and the replay
with arb (:mod:`.replay`), from the same SymPy expressions but separate generated code.

The gradient enclosure also gives Kearfott's *smear* of each dimension, ``|du/dz_k(X)| * w_k``:
bisecting the dimension of largest smear cuts where the objective varies, not merely where the
box is wide (a dimension the objective does not depend on has smear 0 and is left alone).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.optimize import nnls

from canav_verify.bounds._compile import point_function
from canav_verify.bounds.proof import split_point
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.intervals.arith import Interval, intersect, sqrt
from canav_verify.intervals.printer import interval_lambdify
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["CenteredParts", "centered_evaluator", "centered_parts", "choose_multipliers",
           "conjuncts", "is_mean_value_safe", "relaxed_forms"]


@dataclass(frozen=True)
class CenteredParts:
    """One form ``f = outer(inner)`` with ``inner``'s gradient over the region's dimensions.

    Attributes
    ----------
    outer : {"sqrt", None}
        ``"sqrt"`` when ``f = sqrt(inner)``; None when ``f = inner``.
    inner : sympy.Expr
    gradient : tuple of sympy.Expr
        ``d inner / d z_k`` for every dimension ``z_k`` (0 where ``inner`` does not depend on it).
    """

    outer: str | None
    inner: sp.Expr
    gradient: tuple


def _continuous_heads():
    return (sp.Max, sp.Min, sp.Abs, sp.exp, sp.log, UnitX, UnitY)


def is_mean_value_safe(expr) -> bool:
    """Whether the mean-value form is sound for ``expr``: no jump a bounded derivative hides.

    The form integrates the symbolic derivative along segments, so ``expr`` must be continuous
    wherever that derivative stays bounded. Max, Min, Abs, exp, log, powers and the unit vectors
    qualify (the unit vectors and negative powers jump only at a point where their derivative's
    enclosure is unbounded, so the form gives nothing there); Heaviside, sign, Piecewise and any
    other function head do not, and such an expression is refused.
    """
    heads = _continuous_heads()
    return all(isinstance(f, heads) for f in sp.sympify(expr).atoms(sp.Function))


def centered_parts(form: sp.Expr, symbols: Sequence[sp.Symbol]) -> CenteredParts:
    """Split ``form`` into an outer monotone function and a differentiable inner expression."""
    form = sp.sympify(form)
    if isinstance(form, sp.Pow) and form.exp == sp.Rational(1, 2):
        outer, inner = "sqrt", form.base
    else:
        outer, inner = None, form
    return CenteredParts(outer, inner, tuple(sp.diff(inner, s) for s in symbols))


def centered_evaluator(symbols: Sequence[sp.Symbol], forms, *, one_sided=(),
                       kind: str = "inf") -> Callable:
    """``E(lo, hi) -> (lo_f, hi_f, smear)``: natural and mean-value enclosures intersected.

    Every form is enclosed twice (natural extension of ``inner`` and its mean-value form at the
    box's split point), the two are intersected, ``outer`` is applied, and the forms' results are
    intersected. ``one_sided`` forms (:func:`relaxed_forms`) bound ``f`` only on the region's
    part of a box, from below for ``kind="inf"`` and from above for ``"sup"``: they raise
    ``lo_f`` (lower ``hi_f``) and may leave ``lo_f > hi_f`` on a box with no point of the
    region. ``smear`` has shape ``(n, d)``: the largest smear over the forms (``inf`` where a
    gradient enclosure is unbounded).

    Raises
    ------
    CanavError
        From the call, when two enclosures of one function are disjoint on a box (a form or its
        derivative is wrong).
    """
    symbols = list(symbols)
    d = len(symbols)
    forms, one_sided = tuple(forms), tuple(one_sided)
    parts = [centered_parts(f, symbols) for f in forms + one_sided]
    for p in parts:
        if not is_mean_value_safe(p.inner):
            raise ArgumentError("centered: the objective (or a relaxed constraint) has a jump "
                                f"the mean-value form cannot see ({p.inner.atoms(sp.Function)}); "
                                "use centered=False")
    exprs, layout = [], []
    for p in parts:
        live = [k for k, g in enumerate(p.gradient) if g != 0]
        layout.append((len(exprs), live))
        exprs.extend([p.inner] + [p.gradient[k] for k in live])
    try:
        box_fn = interval_lambdify(symbols, exprs, cse=True, name="centered_box")
    except NotImplementedError as err:
        raise ArgumentError(f"centered: the objective's derivative cannot be enclosed ({err}); "
                            "use centered=False") from err
    point_fn = interval_lambdify(symbols, [p.inner for p in parts], cse=True,
                                 name="centered_point")

    def E(lo, hi):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n = lo.shape[0]
        c = np.clip(split_point(lo, hi), lo, hi)  # the mean-value form needs c in the box
        X = [Interval(lo[:, i], hi[:, i]) for i in range(d)]
        dX = [Interval(lo[:, i], hi[:, i]) - c[:, i] for i in range(d)]  # outward rounded
        on_box = box_fn(*X)
        at_c = point_fn(*[Interval(c[:, i], c[:, i]) for i in range(d)])
        smear = np.zeros((n, d))
        flo, fhi = np.full(n, -np.inf), np.full(n, np.inf)
        for m, ((start, live), p, uc) in enumerate(zip(layout, parts, at_c, strict=True)):
            nat = on_box[start]
            mv = uc
            for j, k in enumerate(live):
                G = on_box[start + 1 + j]
                mv = mv + G * dX[k]
                if m < len(forms):
                    mag = np.maximum(np.abs(np.broadcast_to(G.lo, (n,))),
                                     np.abs(np.broadcast_to(G.hi, (n,))))
                    with np.errstate(invalid="ignore"):
                        sk = mag * (hi[:, k] - lo[:, k])
                    smear[:, k] = np.maximum(smear[:, k], np.where(np.isnan(sk), np.inf, sk))
            u = intersect(nat, Interval(np.broadcast_to(mv.lo, (n,)),
                                        np.broadcast_to(mv.hi, (n,))))
            ulo = np.where(np.isnan(u.lo), -np.inf, u.lo)
            uhi = np.where(np.isnan(u.hi), np.inf, u.hi)
            if np.any(ulo > uhi):
                raise CanavError("the natural and mean-value enclosures of an objective are "
                                 "disjoint on a box: a form or its derivative is wrong")
            if p.outer == "sqrt":
                r = sqrt(Interval(ulo, uhi))
                ulo, uhi = r.lo, r.hi
            if m < len(forms):
                flo, fhi = np.maximum(flo, ulo), np.minimum(fhi, uhi)
                if np.any(flo > fhi):
                    raise CanavError("the objective's forms have disjoint enclosures on a box: "
                                     "they are not equal")
            elif kind == "inf":
                flo = np.maximum(flo, ulo)
            else:
                fhi = np.minimum(fhi, uhi)
        return flo, fhi, smear

    E.source = box_fn.source + "\n" + point_fn.source
    return E


# ---- Lagrangian relaxation at a constrained extremum ----------------------------------------
def conjuncts(constraint) -> tuple:
    """The top-level conjuncts ``a <= b`` (or ``<``, ``>=``, ``>``) as ``g = a - b`` (``g <= 0``).

    Only the relationals of the constraint's top-level ``And`` count (parts under ``Or``/``Not``
    are skipped). They are in SymPy's canonical order (``default_sort_key``), so the engine and
    the replay number them alike; a mismatch could only cost tightness, never soundness: any
    ``lambda >= 0`` times any ``g <= 0`` that holds on the region gives a valid bound.
    """
    c = sp.sympify(constraint)
    parts = c.args if isinstance(c, sp.And) else (c,)
    out = []
    for r in parts:
        if isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append(r.lhs - r.rhs)
        elif isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append(r.rhs - r.lhs)
    return tuple(sorted(out, key=sp.default_sort_key))


def relaxed_forms(forms, constraint, kind: str, multipliers) -> tuple:
    """One-sided forms of the objective on the region: ``outer(inner + s * sum lambda_k g_k)``.

    For ``kind="inf"`` (``s = +1``) every point of the region has ``f >= outer(inner + sum
    lambda_k g_k)`` because ``g_k <= 0`` there and ``outer`` (identity or square root) is
    increasing: a lower bound of the relaxed form on a box bounds ``f`` from below on the
    box's part of the region. For ``kind="sup"`` (``s = -1``) it bounds ``f`` from above. The
    multipliers ``lambda_k >= 0`` enter as exact rationals of their float values.
    """
    if not multipliers:
        return ()
    g = conjuncts(constraint)
    s = 1 if kind == "inf" else -1
    term = sp.Add(*(sp.Rational(float(lam)) * g[k] for k, lam in multipliers))
    out = []
    for f in forms:
        p = centered_parts(f, ())
        inner = p.inner + s * term
        out.append(sp.sqrt(inner) if p.outer == "sqrt" else inner)
    return tuple(out)


def choose_multipliers(form, constraint, symbols, point, kind: str, *,
                       tol: float = 1e-6) -> tuple:
    """KKT multipliers at a (witness) point: ``lambda >= 0`` minimising ``||grad L||``.

    ``L = inner + s * sum lambda_k g_k`` over the conjuncts active at ``point`` (``g_k >=
    -tol``), by non-negative least squares. Returns ``((k, lambda_k),
    ...)`` for the positive multipliers (empty when none helps). A float heuristic: any choice
    is sound, a good one makes the relaxed bound tight near the extremum.
    """
    if point is None:
        return ()
    g = conjuncts(constraint)
    if not g:
        return ()
    symbols = list(symbols)
    p = centered_parts(form, symbols)
    P = np.asarray(point, dtype=np.float64)[None, :]
    gv = point_function(symbols, list(g))(P)[0]
    active = [k for k in range(len(g)) if np.isfinite(gv[k]) and gv[k] >= -tol
              and is_mean_value_safe(g[k])]
    if not active:
        return ()
    grads = point_function(symbols, list(p.gradient)
                           + [sp.diff(g[k], z) for k in active for z in symbols])(P)[0]
    d = len(symbols)
    gu = grads[:d]
    A = grads[d:].reshape(len(active), d).T
    if not (np.all(np.isfinite(gu)) and np.all(np.isfinite(A))):
        return ()
    s = 1.0 if kind == "inf" else -1.0
    lam, _ = nnls(s * A, -gu)
    return tuple((k, float(v)) for k, v in zip(active, lam, strict=True) if v > 0)
