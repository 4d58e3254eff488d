"""Compiled evaluators of the navigation claims: float intervals (prover) and numpy (guides).

One interval function encloses the region's constraints, another every piece of
:func:`~canav_verify.navigation.compose.piece_layout`; the claims are composed from the pieces
(:mod:`.compose`) with the shell mask of each box as a selector, so one vectorized pass serves
every mask.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from canav_verify.bounds._compile import point_function
from canav_verify.bounds.contractor import Contractor
from canav_verify.intervals.arith import Interval
from canav_verify.intervals.arith import sqrt as isqrt
from canav_verify.intervals.printer import interval_lambdify
from canav_verify.navigation import angular, centred, compose, cone, cone_tight
from canav_verify.navigation.critical_hc4 import critical_relations

__all__ = ["ClaimEvaluators", "dot_lower", "quad_upper"]


# HC4 of claim no_critical_hc4: rounds per stage, and the side gain that earns another stage (on
# 13,408 open boxes of a 240 s paper-fig3 run: 1 round emptied 2,556, 2: 3,996, 3: 4,520, 5: 4,884)
HC4_STAGES = (2, 2, 2)
HC4_GAIN = 0.02


def _args(lo, hi) -> list:
    return [Interval(lo[:, i], hi[:, i]) for i in range(lo.shape[1])]


def _clean(iv, n) -> Interval:
    lo = np.broadcast_to(np.asarray(iv.lo, dtype=float), (n,))
    hi = np.broadcast_to(np.asarray(iv.hi, dtype=float), (n,))
    bad = np.isnan(lo) | np.isnan(hi)
    return Interval(np.where(bad, -np.inf, lo), np.where(bad, np.inf, hi))


class ClaimEvaluators:
    """Interval and point evaluators for one :class:`NavigationRegion`."""

    def __init__(self, region):
        self.region = region
        self.psi = region.psi
        self.syms = list(region.symbols[:-1])  # q, x (kappa enters the composition)
        q = self.psi.dim
        self.upper = [(a, b) for a in range(q) for b in range(a, q)]
        self._hc4 = {}

    @cached_property
    def layout(self) -> compose.PieceLayout:
        """The pieces."""
        return compose.piece_layout(self.region.model)

    @cached_property
    def third(self) -> centred.ThirdLayout | None:
        """The third-derivative pieces of the centred claim (c), or None."""
        return centred.third_layout(self.region.model)

    @cached_property
    def angular(self) -> angular.AngularLayout | None:
        """The pieces of the angular saddle claim (:mod:`.angular`), or None."""
        return angular.angular_layout(self.region.model)

    @cached_property
    def cone(self) -> cone.ConeLayout | None:
        """The pieces of the cone saddle claim (:mod:`.cone`), or None."""
        return cone.cone_layout(self.region.model)

    @cached_property
    def _cone(self):
        return interval_lambdify(self.syms, list(self.cone.exprs), name="nav_cone")

    @cached_property
    def cone_arith(self) -> cone_tight.ConeArith:
        """:func:`.cone_tight.cone_tight`'s operations in float intervals."""
        fn = (interval_lambdify([cone.R_SYMBOL], list(self.cone.r_exprs), name="nav_cone_r")
              if self.cone.r_exprs else None)  # None: no robot has a pair term

        def r_fun(k, r):
            out = fn(r)
            return out[k], out[k + 1]

        return cone_tight.ConeArith(
            make=lambda a, b: Interval(np.asarray(a, dtype=float), np.asarray(b, dtype=float)),
            lo=lambda y: np.asarray(y.lo, dtype=float), hi=lambda y: np.asarray(y.hi, dtype=float),
            sqrt=isqrt, r_fun=r_fun)

    @cached_property
    def _angular(self):
        return interval_lambdify(self.syms, list(self.angular.exprs), name="nav_angular")

    @cached_property
    def _angular_at(self):
        return point_function(self.syms, list(self.angular.exprs))

    @cached_property
    def _pieces3(self):
        return interval_lambdify(self.syms, list(self.third.exprs), name="nav_pieces3")

    @cached_property
    def _g(self):
        return interval_lambdify(self.syms, list(self.region.constraints), name="nav_region")

    @cached_property
    def _pieces(self):
        return interval_lambdify(self.syms, list(self.layout.exprs), name="nav_pieces")

    @cached_property
    def _pieces_at(self):
        return point_function(self.syms, list(self.layout.exprs))

    def critical_empty(self, lo, hi, kappa, stages=HC4_STAGES) -> np.ndarray:
        """Per box: HC4 over :func:`.critical_hc4.critical_relations` empties it (the
        contractor is compiled once per kappa). ``stages`` rounds at a time, each stage on the
        boxes the last one shrank by more than HC4_GAIN of a side (a contracted box holds every
        solution of its box, so it may be contracted again)."""
        if kappa not in self._hc4:
            rel = critical_relations(self.region, kappa)
            self._hc4[kappa] = (Contractor(self.syms, [e for e, _, _ in rel]),
                                [(float(a) if a is not None else -np.inf,
                                  float(b) if b is not None else np.inf) for _, a, b in rel])
        C, ranges = self._hc4[kappa]
        empty = np.zeros(lo.shape[0], dtype=bool)
        rows = np.arange(lo.shape[0])
        for rounds in stages:
            if rows.size == 0:
                break
            nlo, nhi, e = C(lo, hi, ranges, rounds=rounds)
            empty[rows[e]] = True
            w = hi - lo
            with np.errstate(invalid="ignore", divide="ignore"):
                gain = np.where(w > 0, ((nlo - lo) + (hi - nhi)) / np.where(w > 0, w, 1.0), 0.0)
            go = ~e & (gain.max(axis=1) > HC4_GAIN)
            rows, lo, hi = rows[go], nlo[go], nhi[go]
        return empty

    # ---- interval enclosures -----------------------------------------------------------------
    def constraints(self, lo, hi):
        """Enclosures ``(LO, HI)`` of the region's constraints, shape (n, P + 2)."""
        n = lo.shape[0]
        outs = [_clean(iv, n) for iv in self._g(*_args(lo, hi))]
        return (np.stack([o.lo for o in outs], axis=1), np.stack([o.hi for o in outs], axis=1))

    def pieces(self, lo, hi) -> list:
        """Interval enclosures of every piece (one Interval of shape (n,) each)."""
        n = lo.shape[0]
        return [_clean(iv, n) for iv in self._pieces(*_args(lo, hi))]

    def pieces3(self, lo, hi) -> list:
        """Interval enclosures of the third-derivative pieces (``third`` must not be None)."""
        n = lo.shape[0]
        return [_clean(iv, n) for iv in self._pieces3(*_args(lo, hi))]

    def angular_pieces(self, lo, hi) -> list:
        """Interval enclosures of the angular pieces (``angular`` must not be None)."""
        n = lo.shape[0]
        return [_clean(iv, n) for iv in self._angular(*_args(lo, hi))]

    def cone_pieces(self, lo, hi) -> list:
        """Interval enclosures of the cone pieces (``cone`` must not be None)."""
        n = lo.shape[0]
        return [_clean(iv, n) for iv in self._cone(*_args(lo, hi))]

    def angular_pieces_at(self, P) -> list:
        """Float angular pieces at points (n, 2N+2)."""
        V = self._angular_at(P)
        return [V[:, k] for k in range(V.shape[1])]

    @staticmethod
    def selectors(masks):
        """``sel``/``inv`` for interval pieces under per-box masks (int array)."""
        masks = np.asarray(masks, dtype=np.int64)

        def sel(k, b):
            on = (masks >> k & 1).astype(bool)
            return Interval(np.where(on, b.lo, 1.0), np.where(on, b.hi, 1.0))

        def inv(k, b):
            on = (masks >> k & 1).astype(bool)
            safe = Interval(np.where(on, 1.0, b.lo), np.where(on, 1.0, b.hi))
            r = 1.0 / safe
            return Interval(np.where(on, 1.0, r.lo), np.where(on, 1.0, r.hi))

        return sel, inv

    @staticmethod
    def onesided_selectors(masks, beta_hi):
        """``sel = 1`` and ``inv = 1 / sup beta'_k`` on the shells of the mask, ``1 / beta'_k``
        elsewhere (claim (b): valid where ``u . grad beta'_k < 0``, see :mod:`.closing`)."""
        masks = np.asarray(masks, dtype=np.int64)
        beta_hi = np.asarray(beta_hi, dtype=float)

        def sel(k, b):
            return 1.0

        def inv(k, b):
            on = (masks >> k & 1).astype(bool)
            top = np.where(beta_hi[:, k] > 0, beta_hi[:, k], 1.0)
            safe = Interval(np.where(on, top, b.lo), np.where(on, top, b.hi))
            return 1.0 / safe

        return sel, inv

    @staticmethod
    def point_selectors(masks):
        """``sel``/``inv`` for float pieces."""
        masks = np.asarray(masks, dtype=np.int64)

        def sel(k, b):
            return np.where((masks >> k & 1).astype(bool), b, 1.0)

        def inv(k, b):
            on = (masks >> k & 1).astype(bool)
            with np.errstate(all="ignore"):
                return np.where(on, 1.0, 1.0 / np.where(on, 1.0, b))

        return sel, inv

    def pieces_at(self, P) -> list:
        """Float pieces at points (n, 2N+2)."""
        V = self._pieces_at(P)
        return [V[:, k] for k in range(V.shape[1])]


def as_arrays(ivs) -> tuple[np.ndarray, np.ndarray]:
    """Stack a list of Intervals into ``(LO, HI)`` of shape (n, m) (NaN -> whole line)."""
    LO = np.stack([np.asarray(v.lo, dtype=float) for v in ivs], axis=1)
    HI = np.stack([np.asarray(v.hi, dtype=float) for v in ivs], axis=1)
    bad = np.isnan(LO) | np.isnan(HI)
    LO[bad], HI[bad] = -np.inf, np.inf
    return LO, HI


def dot_lower(LO, HI, U) -> np.ndarray:
    """Sound lower end of ``sum_k U_k [LO_k, HI_k]`` per row (U exact floats)."""
    acc = Interval(np.zeros(LO.shape[0]), np.zeros(LO.shape[0]))
    for k in range(LO.shape[1]):
        acc = acc + Interval(LO[:, k], HI[:, k]) * U[:, k]
    lo = np.asarray(acc.lo)
    return np.where(np.isnan(lo), -np.inf, lo)


def quad_upper(LO, HI, E, upper) -> np.ndarray:
    """Sound upper end of ``eta^T C eta`` per row from the upper triangle of C."""
    acc = Interval(np.zeros(LO.shape[0]), np.zeros(LO.shape[0]))
    for j, (a, b) in enumerate(upper):
        coef = Interval(E[:, a], E[:, a]) * E[:, b]  # the rounded product, enclosed
        if a != b:
            coef = coef * 2.0
        acc = acc + Interval(LO[:, j], HI[:, j]) * coef
    hi = np.asarray(acc.hi)
    return np.where(np.isnan(hi), np.inf, hi)
