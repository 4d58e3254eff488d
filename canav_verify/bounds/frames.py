"""Changes of coordinates and symmetry reductions: the target-relative frame, rotations.

``J`` and its derivatives depend on a robot's position only through ``q_i - x`` and
``q_i - q_j`` (plus the obstacle and boundary terms). In the coordinates ``y_i = q_i - x`` the
objective of a problem without obstacles does not depend on ``x`` at all, so a branch and bound
never has to cut the target's dimensions to tighten it: the target's freedom (a 2-dimensional
flat set of the extremum in ``(q, x)``) disappears from the search.

:func:`relative_to_target` rewrites a region and its objective in those coordinates. The map
``(q, x) -> (q - x, x)`` is a bijection and the new region's constraint contains the old root
box's bounds on ``q`` (``lo <= y + x <= hi``), so the new region is exactly the image of the old
one and every extremum is the same number. A witness maps back by ``q = y + x`` (re-check it in
the original coordinates before quoting it there: the float addition rounds).

Without obstacle terms the objective is also invariant under rotating the whole team about the
target, and its extremum set is a circle of configurations. :func:`reduce_rotation` proves the
invariance symbolically, relaxes the constraint to its invariant part and fixes the rotation
(the first robot on a half axis): a sound side over the reduced region is a sound side of the
original problem, and the branch and bound no longer has to tile the circle.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from canav_verify.bounds._compile import as_forms
from canav_verify.bounds.region import Region
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["is_rotation_invariant", "reduce_rotation", "relative_to_target"]


def relative_to_target(region: Region, f, moving: Sequence[sp.Symbol],
                       anchor: Sequence[sp.Symbol]) -> tuple[Region, tuple]:
    """``region`` and ``f`` in the coordinates ``y = q - x`` for the robots' coordinates.

    Parameters
    ----------
    region : Region
    f : sympy.Expr or sequence of sympy.Expr
        The objective (one form or several equivalent forms).
    moving : sequence of sympy.Symbol
        The coordinates to make relative, interleaved ``(q0x, q0y, q1x, q1y, ...)``.
    anchor : pair of sympy.Symbol
        The target's coordinates ``(xx, xy)``; ``moving[2i]`` is taken relative to
        ``anchor[0]`` and ``moving[2i + 1]`` relative to ``anchor[1]``.

    Returns
    -------
    (Region, tuple of sympy.Expr)
        The region over ``(y, x)`` (same dimension order, ``q0x`` renamed ``q0x_rel``), and the
        objective's forms in the new coordinates.
    """
    if not isinstance(region, Region):
        raise ArgumentError(f"region: must be a Region, got {type(region).__name__}")
    syms = list(region.symbols)
    moving, anchor = list(moving), list(anchor)
    if len(anchor) != 2 or any(a not in syms for a in anchor):
        raise ArgumentError(f"anchor: expected two dimensions of the region, got {anchor}")
    if not moving or len(moving) % 2 or any(q not in syms or q in anchor for q in moving):
        raise ArgumentError(f"moving: expected pairs of dimensions of the region other than "
                            f"the anchor, got {moving}")
    forms = as_forms(f, region.symbols)
    lo, hi = region.lo.copy(), region.hi.copy()
    new_syms = list(syms)
    subs, bounds = {}, []
    for k, q in enumerate(moving):
        a = anchor[k % 2]
        i, ia = syms.index(q), syms.index(a)
        y = sp.Symbol(f"{q.name}_rel", real=True)
        new_syms[i] = y
        subs[q] = y + a
        bounds += [y + a >= sp.Rational(float(region.lo[i])),
                   y + a <= sp.Rational(float(region.hi[i]))]
        lo[i] = np.nextafter(region.lo[i] - region.hi[ia], -np.inf)
        hi[i] = np.nextafter(region.hi[i] - region.lo[ia], np.inf)
    constraint = sp.And(region.constraint.xreplace(subs), *bounds)
    out = Region(tuple(new_syms), (lo, hi), constraint, name=region.name + " (y = q - x)",
                 description=region.description)
    return out, tuple(e.xreplace(subs) for e in forms)


# ---- rotation about the target --------------------------------------------------------------
def is_rotation_invariant(e, moving: Sequence[sp.Symbol]) -> bool:
    """Proved symbolically: ``e(R y) == e(y)`` for every rotation ``R`` of all the pairs at once.

    ``R`` is ``(c, -s; s, c)`` with symbols ``c, s`` and ``c^2 + s^2 = 1``. Every unit vector
    ``(UnitX(a, b), UnitY(a, b))`` is replaced by a pair of free symbols ``U``, after checking
    that its argument is equivariant (``(a, b)(R y) = R (a, b)(y)``, by expansion); the rotated
    expression has ``R U`` in their place. The check then expands every radicand under
    ``s^2 = 1 - c^2`` and expands the difference: True only when it is the zero expression
    (False means "not proved"). Because ``U`` is free, the identity holds for every value of
    the unit vectors, in particular for the convention ``U = 0`` where the argument is 0 (which
    rotation keeps at 0): the function the interval printers enclose is invariant too.
    """
    moving = list(moving)
    c, s = sp.symbols("_rot_c _rot_s", real=True)
    rot = {}
    for a, b in zip(moving[0::2], moving[1::2], strict=True):
        rot[a], rot[b] = c * a - s * b, s * a + c * b

    def canon(arg):
        return sp.expand(sp.expand(arg).subs(s**2, 1 - c**2))

    def radicands(t):
        return t.replace(lambda u: isinstance(u, sp.Pow) and u.exp.is_Rational and u.exp.q == 2,
                         lambda u: sp.Pow(canon(u.base), u.exp))

    def one(expr):
        expr = sp.sympify(expr)
        if not (expr.free_symbols & set(moving)):
            return True
        units = sorted({u.args for u in expr.atoms(UnitX, UnitY)}, key=sp.default_sort_key)
        plain, rotated = {}, {}
        for k, (a, b) in enumerate(units):
            ra, rb = a.xreplace(rot), b.xreplace(rot)
            if canon(ra - (c * a - s * b)) != 0 or canon(rb - (s * a + c * b)) != 0:
                return False  # the argument does not rotate with the team
            ux, uy = sp.symbols(f"_unit{k}x _unit{k}y", real=True)
            plain[UnitX(a, b)], plain[UnitY(a, b)] = ux, uy
            rotated[UnitX(a, b)], rotated[UnitY(a, b)] = c * ux - s * uy, s * ux + c * uy
        base = expr.xreplace(plain)
        turned = expr.xreplace(rotated).xreplace(rot)
        if turned.atoms(UnitX, UnitY):
            return False  # a unit vector nested inside another one's argument
        diff = sp.expand(radicands(turned) - base)
        return sp.expand(diff.subs(s**2, 1 - c**2)) == 0

    e = sp.sympify(e)
    if isinstance(e, sp.core.relational.Relational):
        return one(e.lhs - e.rhs)
    if isinstance(e, sp.logic.boolalg.BooleanFunction):  # And, Or, Not, ...
        return all(is_rotation_invariant(a, moving) for a in e.args)
    if isinstance(e, sp.logic.boolalg.BooleanAtom):  # True, False
        return True
    return one(e)  # an expression (a Symbol is also a Boolean in SymPy: test it as one)


def reduce_rotation(region: Region, f, moving: Sequence[sp.Symbol]) -> tuple[Region, tuple,
                                                                                tuple]:
    """A relaxed region, invariant under rotations about the target, with the rotation fixed.

    For a region in the target-relative frame (:func:`relative_to_target`) and an objective
    proved invariant under rotating every ``y_i`` together (:func:`is_rotation_invariant`):

    1. relax: keep the top-level conjuncts of the constraint that are proved invariant, drop the
       others (the workspace disc and the old root box are not), and add ``||y_i|| <= rho_i``
       with ``rho_i`` the largest ``||y_i||`` on the root box (rounded up). Every point of the
       region satisfies all of these: the relaxed set is a superset;
    2. fix the rotation: the relaxed set is invariant, so every point has a rotated copy with the
       same objective and ``y_0`` on the non-negative first axis. The new root box has
       ``y_0 = ([0, rho_0], 0)`` and ``y_i`` in ``[-rho_i, rho_i]^2``.

    Hence ``inf`` over the returned region ``<=`` ``inf`` over ``region`` and ``sup`` ``>=``
    ``sup``: its sound sides are sound sides of the original problem (its witnesses are not;
    take those from the original region).

    Returns
    -------
    (Region, tuple of sympy.Expr, tuple of sympy Boolean)
        The reduced region, the objective's forms (unchanged) and the dropped conjuncts.

    Raises
    ------
    ArgumentError
        When a form of ``f`` is not proved invariant, or ``moving`` is not pairs of dimensions.
    """
    if not isinstance(region, Region):
        raise ArgumentError(f"region: must be a Region, got {type(region).__name__}")
    syms = list(region.symbols)
    moving = list(moving)
    if not moving or len(moving) % 2 or any(q not in syms for q in moving):
        raise ArgumentError(f"moving: expected pairs of dimensions of the region, got {moving}")
    forms = as_forms(f, region.symbols)
    for k, e in enumerate(forms):
        if not is_rotation_invariant(e, moving):
            raise ArgumentError(f"f: form {k} is not proved invariant under rotations of "
                                f"{[s.name for s in moving]}")
    c = region.constraint
    parts = c.args if isinstance(c, sp.And) else (c,)
    kept = tuple(p for p in parts if is_rotation_invariant(p, moving))
    dropped = tuple(p for p in parts if p not in kept)
    lo, hi = region.lo.copy(), region.hi.copy()
    radius = []
    for n, (a, b) in enumerate(zip(moving[0::2], moving[1::2], strict=True)):
        ia, ib = syms.index(a), syms.index(b)
        ma = max(abs(region.lo[ia]), abs(region.hi[ia]))
        mb = max(abs(region.lo[ib]), abs(region.hi[ib]))
        rho = np.nextafter(np.nextafter(float(np.sqrt(ma * ma + mb * mb)), np.inf), np.inf)
        radius.append(a**2 + b**2 <= sp.Rational(rho) ** 2)
        if n == 0:
            lo[ia], hi[ia], lo[ib], hi[ib] = 0.0, rho, 0.0, 0.0
        else:
            lo[ia], hi[ia], lo[ib], hi[ib] = -rho, rho, -rho, rho
    out = Region(region.symbols, (lo, hi), sp.And(*kept, *radius),
                 name=region.name + " (rotation fixed, relaxed)",
                 description=region.description)
    return out, forms, dropped
