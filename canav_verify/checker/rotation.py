"""The checker's own rotation reduction of a sup's region (issue 16), re-derived from scratch.

A bracket with ``"reduction": "rotation"`` has its sound side's tree over a relaxed region: the
conjuncts of the region that are invariant under rotating every robot about the model's origin
(the workspace centre) together, plus ``||q_i|| <= rho_i`` with ``rho_i`` the largest
``||q_i||`` on the root box, and the rotation fixed by ``q_0`` on the non-negative first axis.
If the objective is invariant too, every point of the region has a rotated copy in the relaxed
region with the same value, so a sup bound there is a sup bound of the region.

The checker proves both invariances itself (SymPy, nothing from the engine's
:mod:`canav_verify.bounds.frames`): it rotates every ``(q_ix, q_iy)`` by ``(c, -s; s, c)``,
canonicalises every sub-expression bottom-up (expanded, ``s^2 = 1 - c^2``) and requires the
difference with the unrotated expression to be 0. Unit-vector atoms are refused (not needed
for ``beta'``). It rebuilds the root box and the radius constraints in exact rationals.
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

from canav_verify.checker.rebuilt_regions import CheckRegion
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["RotationError", "invariant", "rotation_reduced"]

_C, _S = sp.symbols("_chk_rot_c _chk_rot_s", real=True)


class RotationError(ValueError):
    """The reduction does not apply (a form not proved invariant, no robot dimensions)."""


def _canon(e):
    if not e.args:
        return e
    e = e.func(*(_canon(a) for a in e.args))
    if isinstance(e, sp.Add | sp.Mul | sp.Pow):
        e = sp.expand(sp.expand(e).subs(_S**2, 1 - _C**2))
    return e


def invariant(e, pairs) -> bool:
    """Proved: ``e`` is unchanged by rotating every pair of ``pairs`` by the same angle (False:
    not proved). Relations, And/Or/Not are taken part by part."""
    e = sp.sympify(e)
    if isinstance(e, sp.core.relational.Relational):
        return invariant(e.lhs - e.rhs, pairs)
    if isinstance(e, sp.logic.boolalg.BooleanFunction):
        return all(invariant(a, pairs) for a in e.args)
    if isinstance(e, sp.logic.boolalg.BooleanAtom):
        return True
    moving = {v for p in pairs for v in p}
    if not e.free_symbols & moving:
        return True
    if e.atoms(UnitX, UnitY):
        return False
    rot = {}
    for a, b in pairs:
        rot[a], rot[b] = _C * a - _S * b, _S * a + _C * b
    return _canon(e.xreplace(rot) - e) == 0


def _sqrt_up(v: Fraction) -> float:
    """The smallest double whose square is at least ``v`` (``v >= 0``)."""
    r = math.sqrt(float(v))
    while Fraction(r) ** 2 < v:
        r = math.nextafter(r, math.inf)
    return r


def rotation_reduced(region: CheckRegion, forms) -> CheckRegion:
    """The relaxed region with the rotation fixed; raises :class:`RotationError` when a form is
    not proved invariant."""
    syms = list(region.symbols)
    names = [s.name for s in syms]
    pairs = []
    for i in range(len(syms)):
        if f"q{i}x" in names and f"q{i}y" in names:
            pairs.append((syms[names.index(f"q{i}x")], syms[names.index(f"q{i}y")]))
    if not pairs:
        raise RotationError("no robot coordinates q<i>x, q<i>y in the region")
    for k, f in enumerate(forms):
        if not invariant(f, pairs):
            raise RotationError(f"form {k} is not proved invariant under rotations of the robots")
    c = region.constraint
    parts = c.args if isinstance(c, sp.And) else (c,)
    kept = [p for p in parts if invariant(p, pairs)]
    lo, hi = list(region.lo), list(region.hi)
    radius = []
    for n, (a, b) in enumerate(pairs):
        ia, ib = syms.index(a), syms.index(b)
        ma = max(abs(Fraction(region.lo[ia])), abs(Fraction(region.hi[ia])))
        mb = max(abs(Fraction(region.lo[ib])), abs(Fraction(region.hi[ib])))
        r2 = ma * ma + mb * mb  # the largest ||q_n||^2 on the root box, exactly
        radius.append(a**2 + b**2 <= sp.Rational(r2.numerator, r2.denominator))
        rho = _sqrt_up(r2)
        if n == 0:  # rotate q_0 onto the non-negative first axis
            lo[ia], hi[ia], lo[ib], hi[ib] = 0.0, rho, 0.0, 0.0
        else:
            lo[ia], hi[ia], lo[ib], hi[ib] = -rho, rho, -rho, rho
    return CheckRegion(region.name + " (rotation fixed, relaxed)", region.symbols, tuple(lo),
                       tuple(hi), sp.And(*kept, *radius))
