"""Regions: a root box and a SymPy Boolean constraint over its dimensions.

A :class:`Region` is the set ``{p in root box | constraint(p)}``. The constraint is built from
model expressions with relationals and ``And``/``Or``/``Not`` (``True`` for the whole box). It is
compiled lazily, once per region, into

* an interval truth evaluator: a box is *outside* when the constraint is certainly false on it,
  *inside* when certainly true, *undecided* otherwise (the branch and bound prunes the outside
  boxes; only this evaluator ever proves anything);
* a float margin evaluator (positive where the constraint holds), which guides the witness
  search; a witness is accepted only when the interval evaluator also says "certainly true" on
  the degenerate box ``[p, p]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.errors import ArgumentError

__all__ = ["Region"]


def _frozen(a) -> np.ndarray:
    out = np.array(a, dtype=np.float64).reshape(-1)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class Region:
    """A box with a constraint: ``{p in [lo, hi] | constraint(p)}``.

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The box dimensions, in order (e.g. ``q`` then ``x``).
    root : pair of array_like
        ``(lo, hi)``, the root box (finite, ``lo <= hi``; a dimension with ``lo == hi`` is fixed).
    constraint : sympy Boolean, optional
        Relationals combined with ``And``/``Or``/``Not``; ``True`` (default) is the whole box.
        Its free symbols must be among ``symbols``.
    name : str, optional
        Short name, used as the bracket's ``region``.
    description : str, optional
        One line on what the region is (with the paper's equation numbers).

    Raises
    ------
    ArgumentError
        Naming the offending parameter.
    """

    symbols: tuple
    root: tuple
    constraint: object = sp.true
    name: str = "region"
    description: str = ""

    def __post_init__(self):
        syms = tuple(self.symbols)
        if not syms or not all(isinstance(s, sp.Symbol) for s in syms):
            raise ArgumentError(f"symbols: expected a non-empty sequence of SymPy symbols, "
                                f"got {self.symbols!r}")
        if len(set(syms)) != len(syms):
            raise ArgumentError(f"symbols: repeated symbol in {syms}")
        try:
            lo, hi = self.root
        except (TypeError, ValueError) as err:
            raise ArgumentError("root: expected a pair (lo, hi) of arrays") from err
        lo, hi = _frozen(lo), _frozen(hi)
        d = len(syms)
        if lo.shape != (d,) or hi.shape != (d,):
            raise ArgumentError(f"root: expected {d} bounds per corner, got {lo.size} and "
                                f"{hi.size}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ArgumentError("root: corners must be finite")
        if np.any(lo > hi):
            k = int(np.flatnonzero(lo > hi)[0])
            raise ArgumentError(f"root: lo > hi in dimension {syms[k]} ({lo[k]!r} > {hi[k]!r})")
        c = sp.sympify(self.constraint)
        if not isinstance(c, sp.logic.boolalg.Boolean):
            raise ArgumentError(f"constraint: expected a SymPy Boolean, got {c!r}")
        extra = c.free_symbols - set(syms)
        if extra:
            raise ArgumentError(f"constraint: symbols {sorted(map(str, extra))} are not box "
                                f"dimensions {[str(s) for s in syms]}")
        set_ = object.__setattr__
        set_(self, "symbols", syms)
        set_(self, "root", (lo, hi))
        set_(self, "constraint", c)
        set_(self, "name", str(self.name))
        set_(self, "description", str(self.description))

    # ---- box ------------------------------------------------------------------------------
    @property
    def lo(self) -> np.ndarray:
        """Lower corner of the root box."""
        return self.root[0]

    @property
    def hi(self) -> np.ndarray:
        """Upper corner of the root box."""
        return self.root[1]

    @property
    def dim(self) -> int:
        """Number of dimensions."""
        return len(self.symbols)

    @property
    def names(self) -> tuple:
        """Names of the dimensions."""
        return tuple(s.name for s in self.symbols)

    def with_constraint(self, extra, *, name: str | None = None,
                        description: str | None = None) -> Region:
        """This region intersected with ``extra`` (same root box)."""
        return Region(self.symbols, self.root, sp.And(self.constraint, sp.sympify(extra)),
                      name=self.name if name is None else name,
                      description=self.description if description is None else description)

    # ---- compiled evaluators (lazy, cached per region) ------------------------------------
    @cached_property
    def _truth(self):
        return _compile.truth_evaluator(self.symbols, self.constraint)

    @cached_property
    def _margin(self):
        return _compile.margin_function(self.symbols, self.constraint)

    def classify(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        """Interval truth of the constraint on boxes ``[lo, hi]`` (arrays of shape ``(n, d)``).

        Returns
        -------
        inside, outside : numpy.ndarray of bool
            Certainly true / certainly false on the whole box (neither: undecided).
        """
        lo = np.atleast_2d(np.asarray(lo, dtype=np.float64))
        hi = np.atleast_2d(np.asarray(hi, dtype=np.float64))
        return self._truth(lo, hi)

    def margin(self, points) -> np.ndarray:
        """Float margin of the constraint at points (``> 0`` where it holds; a guide only)."""
        return self._margin(points)

    def feasible(self, points) -> np.ndarray:
        """Points that certainly satisfy the constraint and lie in the root box.

        A point is accepted when the float margin is positive AND the interval evaluator says
        certainly true on the degenerate box ``[p, p]``.
        """
        P = np.atleast_2d(np.asarray(points, dtype=np.float64))
        ok = np.all((self.lo <= P) & (P <= self.hi), axis=1)
        with np.errstate(invalid="ignore"):
            ok &= self.margin(P) >= 0
        if ok.any():
            inside, _ = self.classify(P[ok], P[ok])
            ok[np.flatnonzero(ok)] = inside
        return ok

    def __repr__(self) -> str:
        return (f"Region(name={self.name!r}, symbols={self.names}, "
                f"constraint={self.constraint})")
