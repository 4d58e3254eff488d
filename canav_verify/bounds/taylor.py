"""Second-order Taylor bound and monotonicity test of a sup of a product (issues 16, 21).

For ``f = prod_k a_k`` (Lemma 6's ``beta' ||grad_x J|| ||x||``, eq 49: nine factors
``Max(beta'_k, epsilon)``, two norms) the natural enclosure of ``f`` on a box is the product of
the factors' maxima, each at its own corner: on paper-fig3's worst 3 m boxes every factor alone
is enclosed within 0.05 in ``log`` while their sum exceeds the joint max by 1.15 (the wall and
the obstacles pull a robot opposite ways). The mean-value form captures that coupling only to
first order in the gradient enclosure. Here, on the log form without the clamps,

    g~ = sum_k log b_k,   b_k = a_k with every Max(e, beta) replaced by beta,

which equals ``log f`` on the region when the region has the conjunct ``beta >= e`` for every
replaced ``Max`` (:func:`log_parts` checks that symbolically), two tests use its gradient ``G``
and Hessian ``H`` (SymPy derivatives, enclosed in outward-rounded intervals):

* **Taylor bound.** ``g~`` is analytic on a box ``B`` where every argument of a ``log`` or of a
  fractional power, every base of a negative power and every ``UnitX``/``UnitY`` argument's
  squared norm is enclosed above 0 (the *domain* test). Then for ``z = c + d`` in ``B``,
  ``g~(z) = g~(c) + G(c).d + 1/2 d^T H(xi) d`` with ``xi`` in ``B``, so ``g~(z) <= g~(c) +
  sum_j max_{|t| <= r_j} (A_j t + 1/2 h_j t^2) + sum_{j<k} |H_jk| r_j r_k`` with ``A_j =
  |G_j(c)|``, ``h_j`` the upper end of ``H_jj(B)`` and ``r_j`` the half-widths; the one-variable
  maxima are exact (``A^2 / (-2 h)`` inside, the end point otherwise). Second order: near the
  maximiser the linear terms are themselves of the order of the box width.
* **Monotonicity** (:mod:`.monotone`): ``G_k`` on a slightly larger box, by the mean-value form
  of the gradient ``G_k(c) + sum_j H_kj (z_j - c_j)``.

Both use the Hessian on ``B+`` (``B`` widened by ``w / 256`` on each side within the root box),
which contains ``B``. The engine takes them with ``taylor=True`` (run flag ``+taylor``); the
checker re-derives both from its own expression (:mod:`canav_verify.checker.taylor`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.bounds.monotone import MonotoneTest
from canav_verify.bounds.proof import split_point
from canav_verify.errors import ArgumentError
from canav_verify.intervals import elementary
from canav_verify.intervals.arith import Interval
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["WIDEN", "LogParts", "SecondOrder", "domain_terms", "log_parts", "widened",
           "with_taylor"]

WIDEN = 256
"""``B+`` is ``B`` widened by its width over this on each side, clipped to the root box."""


@dataclass(frozen=True)
class LogParts:
    """``g~ = sum_k log factors[k]``, equal to ``log f`` on the region, with its domain terms.

    Attributes
    ----------
    factors : tuple of sympy.Expr
        The factors of ``f`` with every clamp ``Max(e, beta)`` the region implies replaced by
        ``beta``.
    form : sympy.Expr
        ``g~``.
    domain : tuple of sympy.Expr
        Expressions that must be enclosed above 0 (:func:`domain_terms`).
    """

    factors: tuple
    form: sp.Expr
    domain: tuple


def _conjunct_differences(constraint) -> list:
    """``lhs - rhs`` of every top-level ``>=`` / ``>`` conjunct (``rhs - lhs`` for ``<=``)."""
    c = sp.sympify(constraint)
    parts = c.args if isinstance(c, sp.And) else (c,)
    out = []
    for r in parts:
        if isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append(sp.expand(r.lhs - r.rhs))
        elif isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append(sp.expand(r.rhs - r.lhs))
    return out


def _unclamped(factor, implied: list):
    """``factor`` without its clamp ``Max(e, beta)`` when the region implies ``beta >= e``."""
    if not isinstance(factor, sp.Max):
        return factor
    nums = [a for a in factor.args if a.is_Number]
    rest = [a for a in factor.args if not a.is_Number]
    if len(nums) != 1 or len(rest) != 1:
        return None
    beta, e = rest[0], nums[0]
    if any(sp.expand(beta - e - s) == 0 for s in implied):
        return beta
    return None


_ALLOWED = (UnitX, UnitY, sp.log)


def domain_terms(expr) -> tuple:
    """The terms whose enclosure must be above 0 for ``expr`` to be analytic on a box: the
    arguments of ``log``, the bases of non-integer or negative powers, and ``a^2 + b^2`` of every
    ``UnitX(a, b)`` / ``UnitY(a, b)``. Raises when ``expr`` has any other function head (a
    Max, Abs, Heaviside, ... has kinks a Hessian cannot see)."""
    expr = sp.sympify(expr)
    bad = [h for h in expr.atoms(sp.Function) if not isinstance(h, _ALLOWED)]
    if bad:
        raise ArgumentError(f"taylor: the form has a non-smooth head {bad[0]}")
    out = []
    for e in sp.preorder_traversal(expr):
        if isinstance(e, sp.log):
            out.append(e.args[0])
        elif isinstance(e, sp.Pow) and not (e.exp.is_Integer and e.exp >= 0):
            out.append(e.base)
        elif isinstance(e, UnitX | UnitY):
            out.append(e.args[0] ** 2 + e.args[1] ** 2)
    return tuple(dict.fromkeys(out))


def log_parts(f, constraint) -> LogParts:
    """The :class:`LogParts` of a product ``f`` on a region with ``constraint``.

    Every factor must be a square root, a positive number, or a clamp ``Max(e, beta)`` with
    ``e > 0`` whose ``beta >= e`` is a top-level conjunct of the constraint (checked by
    expanding ``beta - e`` against ``lhs - rhs``). On the region each factor is then ``> 0`` or
    a square root ``>= 0``, so ``log f = g~`` wherever ``f > 0`` (the domain test excludes the
    rest).
    """
    implied = _conjunct_differences(constraint)
    factors = []
    for a in sp.Mul.make_args(sp.sympify(f)):
        if a.is_Number:
            if not a > 0:
                raise ArgumentError(f"f: taylor needs positive factors, got {a}")
            factors.append(a)
            continue
        if isinstance(a, sp.Max):
            b = _unclamped(a, implied)
            if b is None or not all(t > 0 for t in a.args if t.is_Number):
                raise ArgumentError(f"f: taylor needs the region to imply the clamp {a}")
            factors.append(b)
        elif isinstance(a, sp.Pow) and a.exp == sp.Rational(1, 2):
            factors.append(a)
        else:
            raise ArgumentError(f"f: taylor needs clamps and square roots as factors, got {a}")
    form = sp.Add(*(sp.log(a, evaluate=False) for a in factors), evaluate=False)
    return LogParts(tuple(factors), form, domain_terms(form))


def widened(lo, hi, root_lo, root_hi):
    """``B+``: each box widened by ``w / WIDEN`` on both sides, clipped to the root box."""
    eta = (hi - lo) / WIDEN
    return np.maximum(lo - eta, root_lo), np.minimum(hi + eta, root_hi)


class SecondOrder:
    """The engine's evaluators of :class:`LogParts`: Taylor bound and gradient enclosure.

    Parameters
    ----------
    parts : LogParts
    symbols : sequence of sympy.Symbol
    root_lo, root_hi : array_like
        The region's root box (``B+`` stays inside it).
    """

    def __init__(self, parts: LogParts, symbols: Sequence[sp.Symbol], root_lo, root_hi):
        self.symbols = list(symbols)
        d = self.d = len(self.symbols)
        self.root_lo = np.asarray(root_lo, dtype=np.float64)
        self.root_hi = np.asarray(root_hi, dtype=np.float64)
        G = [sp.diff(parts.form, z) for z in self.symbols]
        self.pairs = [(j, k) for j in range(d) for k in range(j, d)]
        H = [sp.diff(G[j], self.symbols[k]) for j, k in self.pairs]
        self._box = _compile.interval_evaluator(self.symbols, list(H) + list(parts.domain) + G)
        self._point = _compile.interval_evaluator(self.symbols, [parts.form] + G)
        self._n_h = len(H)

    def evaluate(self, lo, hi):
        """``(upper, glo, ghi, plus)`` on each box ``[lo, hi]``: the Taylor upper end of ``g~``
        (``+inf`` where the domain test fails), the enclosure of the gradient on ``B+`` (rows of
        NaN there too) and ``B+`` itself (``(lo+, hi+)``)."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n, d = lo.shape
        plo, phi = widened(lo, hi, self.root_lo, self.root_hi)
        BL, BH = self._box(plo, phi)
        dom_lo = BL[:, self._n_h:-d]
        ok = (dom_lo > 0).all(axis=1)
        c = np.clip(split_point(lo, hi), lo, hi)
        PL, PH = self._point(c, c)
        with np.errstate(all="ignore"):
            r = np.nextafter(np.maximum(c - lo, hi - c), np.inf)  # rounded up
            up = PH[:, 0].copy()
            hlo, hhi = np.zeros((n, d, d)), np.zeros((n, d, d))
            for m, (j, k) in enumerate(self.pairs):
                hlo[:, j, k] = hlo[:, k, j] = BL[:, m]
                hhi[:, j, k] = hhi[:, k, j] = BH[:, m]
            A = np.maximum(np.abs(PL[:, 1:]), np.abs(PH[:, 1:]))
            for j in range(d):
                up = _up(up + _one_variable(A[:, j], hhi[:, j, j], r[:, j]))
                for k in range(j + 1, d):
                    mag = np.maximum(np.abs(hlo[:, j, k]), np.abs(hhi[:, j, k]))
                    up = _up(up + _up(_up(mag * r[:, j]) * r[:, k]))
            up = np.where(ok & ~np.isnan(up), up, np.inf)
            # the gradient on B+ by its mean-value form: G(c) + H(B+) (B+ - c)
            dlo, dhi = plo - c, phi - c
            glo, ghi = PL[:, 1:].copy(), PH[:, 1:].copy()
            for k in range(d):
                for j in range(d):
                    prods = (hlo[:, k, j] * dlo[:, j], hlo[:, k, j] * dhi[:, j],
                             hhi[:, k, j] * dlo[:, j], hhi[:, k, j] * dhi[:, j])
                    glo[:, k] = _down(glo[:, k] + _down(np.minimum.reduce(prods)))
                    ghi[:, k] = _up(ghi[:, k] + _up(np.maximum.reduce(prods)))
            glo, ghi = np.maximum(glo, BL[:, -d:]), np.minimum(ghi, BH[:, -d:])
        bad = ~ok[:, None] | np.isnan(glo) | np.isnan(ghi)
        glo, ghi = np.where(bad, np.nan, glo), np.where(bad, np.nan, ghi)
        return up, glo, ghi, (plo, phi)


def _up(x):
    return np.nextafter(x, np.inf)


def _down(x):
    return np.nextafter(x, -np.inf)


def _one_variable(A, h, r):
    """An upper end of ``max_{0 <= t <= r} (A t + h t^2 / 2)`` (``A >= 0``): ``A^2 / (-2h)``
    (the parabola's top, always above) unless ``A >= -h r`` holds certainly, then the end point
    ``A r + h r^2 / 2``; for ``h >= 0`` the end point."""
    edge = _up(_up(A * r) + _up(_up(0.5 * h * r) * r))
    top = _up(_up(A * A) / _down(-2.0 * h))
    at_end = (h >= 0) | (A >= _up(-h * r))
    return np.where(at_end, edge, top)


def with_taylor(g_box, forms, region, kind: str):
    """``g_box`` with its upper end lowered to ``exp`` of the Taylor bound of ``g~`` (rounded
    up) and set to ``-inf`` on the boxes the monotonicity test drops (sup only; the first
    form is used)."""
    if kind != "sup":
        raise ArgumentError("taylor: for a sup only (the monotonicity test drops boxes without "
                            "a maximiser)")
    f = forms[0] if isinstance(forms, tuple | list) else forms
    so = SecondOrder(log_parts(f, region.constraint), region.symbols, region.lo, region.hi)
    mono = MonotoneTest(region)

    def boxed(lo, hi):
        a, b, sm = g_box(lo, hi)
        todo = np.flatnonzero(b >= boxed.level)  # the others are pruned anyway
        if not todo.size:
            return a, b, sm
        up, glo, ghi, plus = so.evaluate(lo[todo], hi[todo])
        with np.errstate(all="ignore"):
            e = elementary.exp(Interval(np.minimum(up, 700.0), np.minimum(up, 700.0))).hi
        e = np.where(up < 700.0, e, np.inf)
        drop = mono.drops(lo[todo], hi[todo], glo, ghi, plus)
        b = b.copy()
        b[todo] = np.where(drop, -np.inf, np.minimum(b[todo], e))
        return a, b, sm

    boxed.level = -np.inf  # the engine sets its pruning level before each call
    return boxed
