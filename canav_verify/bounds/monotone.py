"""The monotonicity test of a sup (Hansen): a box that holds no maximiser is dropped.

Let ``R`` be the region (its root box and the conjuncts of its constraint), ``f`` bounded on
``R``, and ``B`` a leaf box, ``B+`` the box of :func:`canav_verify.bounds.taylor.widened`
(``B`` widened by ``w / 256`` each side, clipped to the root box). Suppose, for a coordinate
direction ``v = s e_k`` (``s = +-1``):

1. every top-level conjunct of the constraint whose symbols include ``z_k`` is certainly true on
   ``B+`` (the others do not change along ``v``);
2. the exit face of ``B`` (``hi_k`` for ``s = +1``, ``lo_k`` for ``s = -1``) is strictly inside
   the root box, so that ``B+`` reaches beyond it, and on every other side ``B+`` reaches
   beyond ``B`` or ``B`` is on the root box's side (points of ``R`` near ``B`` are in ``B+``);
3. ``s dg~/dz_k >= m > 0`` on ``B+``, where ``g~ = log f`` on ``R`` is analytic on ``B+`` (its
   domain test, :class:`~canav_verify.bounds.taylor.SecondOrder`).

Then no point of the closure of ``R`` in ``B`` is where ``sup_R f`` is approached: let ``F`` be
the upper semicontinuous envelope of ``f`` on ``R`` (``limsup`` over points of ``R``), which
attains ``sup_R f`` at some ``p`` of the compact closure of ``R``. If ``p`` were in ``B``, take
``z_n`` in ``R`` with ``z_n -> p`` and ``f(z_n) -> F(p)``; for large ``n`` and small ``t > 0``
the segment ``z_n + [0, t] v`` lies in ``B+`` (2), in ``R`` (1: the conjuncts on ``z_k`` hold on
``B+``, the others as at ``z_n``; the root box by 2), and ``g~`` rises along it by at least
``t m`` (3, mean value theorem), so ``F(p + t v) >= F(p) e^(t m) > F(p)``: a contradiction.
So ``p`` lies in no dropped box, hence a neighbourhood of ``p`` meets none (they are finitely
many and closed), and points of ``R`` there, with ``f`` as close to ``sup_R f`` as wished, lie
in the other leaves (or removed contraction slabs), whose claims ``f <= claim`` then bound
``sup_R f``. The argument needs every other leaf proved, which the checker does anyway; a
dropped leaf is recorded as ``BOUNDED`` and the checker re-proves it by its own copy of the
test (:mod:`canav_verify.checker.taylor`), trying both signs of every coordinate.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from canav_verify.bounds import _compile

__all__ = ["MonotoneTest"]


class MonotoneTest:
    """``drops(lo, hi, glo, ghi, plus) -> bool``: boxes the test proves hold no maximiser.

    Parameters
    ----------
    region : Region
        Its constraint's top-level conjuncts and root box.
    """

    def __init__(self, region):
        self.symbols = list(region.symbols)
        self.root_lo, self.root_hi = region.lo, region.hi
        c = region.constraint
        parts = c.args if isinstance(c, sp.And) else (c,)
        if c is sp.true:
            parts = ()
        self.truths = [_compile.truth_evaluator(self.symbols, p) for p in parts]
        self.dep = np.array([[z in p.free_symbols for z in self.symbols] for p in parts],
                            dtype=bool).reshape(len(parts), len(self.symbols))

    def drops(self, lo, hi, glo, ghi, plus) -> np.ndarray:
        plo, phi = plus
        n, d = lo.shape
        yes = np.ones((n, len(self.truths)), dtype=bool)
        for i, T in enumerate(self.truths):
            yes[:, i] = T(plo, phi)[0]
        # every side of B+ reaches beyond B's or is on the root box: points of R near B are in B+
        around = (((plo < lo) | (lo <= self.root_lo)) & ((phi > hi) | (hi >= self.root_hi))).all(1)
        out = np.zeros(n, dtype=bool)
        with np.errstate(invalid="ignore"):
            for k in range(d):
                feasible = yes[:, self.dep[:, k]].all(axis=1)
                up = (glo[:, k] > 0) & (hi[:, k] < self.root_hi[k]) & (phi[:, k] > hi[:, k])
                down = (ghi[:, k] < 0) & (lo[:, k] > self.root_lo[k]) & (plo[:, k] < lo[:, k])
                out |= feasible & (up | down)
        return out & around
