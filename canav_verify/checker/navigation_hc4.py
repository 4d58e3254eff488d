"""Re-proof of the navigation claim no_critical_hc4: the critical equations contract a box to empty.

The record holds the claim's code and (through the split record) its box, nothing else. The
relations are rebuilt here from the workspace's model (:func:`~canav_verify.navigation.
critical_hc4.critical_relations`: the region's constraints, closed, and the 2N critical
equations ``kappa dJ/dq_c - J d(log beta')/dq_c = 0``), never read from the record. A leaf is
re-proved when its box holds no cone point (every unit-vector argument of J's gradient has a
coordinate whose box excludes 0, :func:`~canav_verify.navigation.critical_hc4.unit_args_clear`)
and

1. the checker's HC4 in directed rounding (:class:`.directed_hc4.DirectedHC4`, batched) empties
   it (the fast pass), or, failing that,
2. the arb HC4 of :mod:`.contract` (exact end points, one box at a time) empties it or every
   part of it bisected up to BISECT times, or the directed HC4 does.

Both only drop points that violate a relation, so an emptied box holds no point of the region
where the field vanishes: no critical point of psi. Trusted base: the SymPy model and the
composition of the critical equations (symbolic), and the trusted bases of those two HC4s.
"""

from __future__ import annotations

import math

import numpy as np
from flint import arb

from canav_verify.checker import fpu_mode
from canav_verify.checker.contract import _Arb, _empty_on
from canav_verify.checker.directed_hc4 import DirectedHC4
from canav_verify.errors import ArgumentError
from canav_verify.navigation.critical_hc4 import critical_relations, unit_args_clear
from canav_verify.navigation.relative import relative_args_clear, shift_all

__all__ = ["CriticalCheck"]

CHUNK = 8192
BISECT = 3  # the arb re-proof bisects a box up to this many times (the arb HC4 is the weaker)
STAGES = (1,) * 8
"""Directed HC4 rounds per stage; each stage runs on the boxes the last one left non-empty, from
their contracted boxes (which hold every solution of the box). On 9,936 leaves of a paper-fig3
run, 6 rounds at once emptied all (84 us a box), 3 rounds 91%, six stages of one round all
(49 us a box); arb takes 8-13 ms a box."""


class CriticalCheck:
    """The no_critical_hc4 re-proof for one region and gain.

    Parameters
    ----------
    region : NavigationRegion
        Rebuilt from the workspace.
    kappa : float
        The record's gain.
    relative : bool
        Boxes over ``(a, x)``, ``a_j = q_j - x`` (a NEAR tree, :mod:`..navigation.relative`):
        the relations are the model's at ``q = a + x``.
    """

    def __init__(self, region, kappa: float, relative: bool = False):
        self.region = region
        self.relative = bool(relative)
        rel = critical_relations(region, kappa)
        if self.relative:
            rel = tuple(zip(shift_all(region.model, [e for e, _, _ in rel]),
                            *zip(*[(a, b) for _, a, b in rel], strict=True), strict=True))
        syms = list(region.symbols[:-1])
        self.exprs = tuple(e for e, _, _ in rel)
        self.ranges = [(-math.inf if a is None else float(a), math.inf if b is None else float(b))
                       for _, a, b in rel]
        self.arb_relations = [(e, None if a is None else arb(a), None if b is None else arb(b))
                              for e, a, b in rel]
        self.syms = syms
        self._directed = None
        self._arb = None

    def _clear(self, lo, hi) -> np.ndarray:
        """Per box: no cone point (every unit-vector argument of J's gradient excludes 0)."""
        if self.relative:
            return relative_args_clear(lo, hi, self.region)
        return unit_args_clear(lo, hi, self.region)

    def prove_batch(self, lo, hi) -> np.ndarray:
        """Per box (rows): proved by the directed HC4 (all False without directed rounding)."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        out = self._clear(lo, hi)
        if not fpu_mode.available():
            return np.zeros(lo.shape[0], dtype=bool)
        if self._directed is None:
            self._directed = DirectedHC4(self.syms, self.exprs)
        r = np.flatnonzero(out)
        out[:] = False
        for a in range(0, r.size, CHUNK):
            g = r[a:a + CHUNK]
            glo, ghi = lo[g], hi[g]
            for rounds in STAGES:
                try:
                    glo, ghi, empty = self._directed(glo, ghi, self.ranges, rounds=rounds)
                except ArgumentError:  # a contracted box the directed HC4 refuses: arb decides
                    break
                out[g[empty]] = True
                g, glo, ghi = g[~empty], glo[~empty], ghi[~empty]
                if g.size == 0:
                    break
        return out

    def prove_one(self, lo, hi) -> bool:
        """One box: the arb HC4 empties it or each part of it bisected up to BISECT times
        (along its widest side relative to the box), or else the directed HC4 empties it."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        if not self._clear(lo[None, :], hi[None, :])[0]:
            return False
        if self._arb is None:
            self._arb = _Arb(self.syms)
        scale = np.where(hi > lo, hi - lo, 1.0)
        return (_empty_on(self._arb, self.arb_relations, lo, hi, scale, BISECT)
                or bool(self.prove_batch(lo[None, :], hi[None, :])[0]))

