"""The fast first pass of the navigation re-check: every leaf claim batched per claim kind.

The claims are those of :mod:`.navigation_replay` (its ``_Checker`` methods, whose structure
this module mirrors one function per claim kind, with ``if not ...: return False`` read as a
mask), evaluated for all leaves of one claim kind and shell mask at once in the checker's
vectorised directed-rounding intervals (:mod:`.directed`), with the composition of
:mod:`canav_verify.navigation.compose` (written once for any arithmetic) on pieces from the
checker's own generated code (:mod:`.arb_code`). A leaf this pass proves is proved; every other
leaf goes on to the arb re-check, leaf by leaf. A claim kind this module does not know is left
to arb entirely, so a new claim kind in :mod:`.navigation_replay` is never accepted here by
mistake. ``tests/test_checker_fast.py`` checks, on committed records, that every leaf this pass
proves the arb re-check proves too.
"""

from __future__ import annotations

import numpy as np

from canav_verify.checker import fpu_mode
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.directed import Batch, Unsupported
from canav_verify.navigation import angular, centred, compose, cone, cone_tight
from canav_verify.navigation.record import (
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    OUTSIDE,
    RADIAL,
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_CONE,
    SADDLE_RADIAL,
    SADDLES,
    split_point,
)

__all__ = ["prove_leaves"]

CHUNK = 16384


class _Fast:
    """The directed-rounding twin of ``_Checker``'s arithmetic over a batch of boxes."""

    def __init__(self, ch):
        self.ch = ch
        syms = list(ch.region.symbols[:-1])
        L = ch.L
        tx = getattr(ch, "tx", list)  # at q = a + x for a NEAR tree (navigation/relative.py)
        self.fn = tuple(arb_code(syms, tx([L.exprs[i] for i in part]), name="nav_arb").directed
                        for part in ch.parts) + (
            arb_code(syms, tx(ch.region.constraints), name="nav_arb").directed,)
        self._layouts = {}

    def _layout_values(self, key, build, lo, hi):
        """``(layout, pieces)`` of an extra piece layout (``build(model)``, or None when the model
        has none) on the boxes; compiled on first use and kept under ``key``."""
        if key not in self._layouts:
            T = build(self.ch.region.model)
            tx = getattr(self.ch, "tx", list)
            fn = (arb_code(list(self.ch.region.symbols[:-1]), tx(T.exprs),
                           name="nav_arb").directed if T is not None else None)
            self._layouts[key] = (T, fn)
        T, fn = self._layouts[key]
        if T is None:
            return None, None
        return T, fn(*[Batch(lo[:, k], hi[:, k]) for k in range(lo.shape[1])])

    def third_values(self, lo, hi):
        """The third-derivative layout (:mod:`..navigation.centred`) and its pieces."""
        return self._layout_values("third", centred.third_layout, lo, hi)

    def angular_values(self, lo, hi):
        """The angular layout (:mod:`..navigation.angular`) and its pieces."""
        return self._layout_values("angular", angular.angular_layout, lo, hi)

    def cone_values(self, lo, hi):
        """The cone layout (:mod:`..navigation.cone`) and its pieces."""
        return self._layout_values("cone", cone.cone_layout, lo, hi)

    def values(self, lo, hi, which, full=False):
        box = [Batch(lo[:, k], hi[:, k]) for k in range(lo.shape[1])]
        if which == 1:
            return self.fn[2](*box)
        V = [None] * len(self.ch.L.exprs)
        for part, fn in zip(self.ch.parts[:2 if full else 1], self.fn[:2], strict=False):
            for i, val in zip(part, fn(*box), strict=True):
                V[i] = val
        return V

    # -- the claims (mirroring _Checker) -------------------------------------------------------
    def outside(self, lo, hi, k):
        g = self.values(lo, hi, 1)
        ok = np.zeros(lo.shape[0], dtype=bool)
        for j, gj in enumerate(g):
            sel = k == j
            up = np.broadcast_to(gj.hi, ok.shape)
            ok |= sel & ((up <= 0) if j < self.ch.P else (up < 0))
        return ok

    def _onesided(self, V, mask, ok):
        tops = {}
        for kk in range(self.ch.P):
            if mask >> kk & 1:
                t = np.broadcast_to(V[self.ch.L.beta[kk]].hi, ok.shape)
                ok &= t > 0
                fin = np.isfinite(t)  # as the arb path: an infinite top is the whole line
                tops[kk] = Batch(np.where(fin, t, -np.inf), np.where(fin, t, np.inf))

        def sel(k, b):
            return 1.0

        def inv(k, b):
            return 1.0 / tops[k] if k in tops else 1.0 / b

        return sel, inv

    def no_critical(self, lo, hi, kappa, u, mask):
        ch, L = self.ch, self.ch.L
        ok = np.ones(lo.shape[0], dtype=bool)
        V = self.values(lo, hi, 0)
        sel, inv = self._onesided(V, mask, ok)
        F = compose.field(L, V, kappa, sel, inv)
        s = 0.0
        for c in range(ch.q):
            if np.any(u[:, c] != 0.0):
                s = F[c] * u[:, c] + s
        natural = np.broadcast_to(s.lo > 0, ok.shape) if isinstance(s, Batch) else \
            np.zeros(ok.shape, bool)
        if mask != 0:
            ok &= natural
        else:
            need = ok & ~natural & (not getattr(ch, "relative", False))  # d/dx at fixed q
            if need.any():  # the mean-value form at the split point, where the natural fails
                n = np.flatnonzero(need)
                ok[n] = self._mean_value(lo[n], hi[n], kappa, u[n])
        for kk in range(ch.P):
            if not mask >> kk & 1:
                continue
            d, zero = 0.0, np.ones(ok.shape, bool)
            for c in range(ch.q):
                if (kk, c) in L.gb and np.any(u[:, c] != 0.0):
                    d = V[L.gb[(kk, c)]] * u[:, c] + d
                    zero &= u[:, c] == 0.0
            if isinstance(d, Batch):
                ok &= zero | (np.broadcast_to(d.hi, ok.shape) < 0)
        return ok

    def _mean_value(self, lo, hi, kappa, u):
        c = split_point(lo, hi)
        vc = self.values(c, c, 0, full=True)
        V = self.values(lo, hi, 0, full=True)
        dz = [Batch(lo[:, k], hi[:, k]) - Batch(c[:, k], c[:, k]) for k in range(lo.shape[1])]
        mv = compose.mean_value_dot(self.ch.L, V, vc, kappa, [u[:, k] for k in range(u.shape[1])],
                                    dz)
        return np.broadcast_to(mv.lo > 0, (lo.shape[0],)) if isinstance(mv, Batch) else \
            np.zeros(lo.shape[0], bool)

    def radial(self, lo, hi, kappa, signed, mask):
        ch, L = self.ch, self.ch.L
        ok = np.ones(lo.shape[0], dtype=bool)
        j, sgn = abs(int(signed)) - 1, (1.0 if signed > 0 else -1.0)
        if not 0 <= j < ch.region.n_robots:
            return ~ok
        V = self.values(lo, hi, 0)
        sel, inv = self._onesided(V, mask, ok)
        R = compose.radial(L, V, kappa, sel, inv, j)
        ok &= np.broadcast_to((R * sgn).lo > 0, ok.shape)
        for kk, d in compose.radial_shell_dots(L, V, j).items():
            if mask >> kk & 1:
                ok &= np.broadcast_to((d * sgn).hi < 0, ok.shape)
        return ok

    def saddle(self, lo, hi, kappa, eta, mask):
        V = self.values(lo, hi, 0, full=True)

        def sel(k, b):
            return b if mask >> k & 1 else 1.0

        def inv(k, b):
            return 1.0 if mask >> k & 1 else 1.0 / b

        C = compose.curvature(self.ch.L, V, kappa, sel, inv)
        s = 0.0
        for a, b in self.ch.upper:
            coef = Batch(eta[:, a], eta[:, a]) * eta[:, b]
            if a != b:
                coef = coef * 2.0
            s = C[(a, b)] * coef + s
        return np.broadcast_to(s.hi < 0, (lo.shape[0],))


    def saddle_radial(self, lo, hi, kappa, eta):
        """``sup P - kappa inf S^2 < 0`` (mirrors ``_Checker.saddle_radial``; mask 0 by the
        caller)."""
        n = lo.shape[0]
        T, v3 = self.third_values(lo, hi)
        if T is None:
            return np.zeros(n, dtype=bool)
        V = self.values(lo, hi, 0, full=True)

        def const(a):
            return Batch(a, a)

        P, S = centred.saddle_radial(self.ch.L, T, V, list(v3), kappa,
                                     [eta[:, k] for k in range(eta.shape[1])], const)
        s_lo = np.broadcast_to(S.lo, (n,))
        s_hi = np.broadcast_to(S.hi, (n,))
        lb = np.where(s_lo > 0, s_lo, np.where(s_hi < 0, -s_hi, 0.0))
        L = Batch(lb, lb)
        up = np.broadcast_to((P - (L * L) * kappa).hi if isinstance(P, Batch) else P, (n,))
        return up < 0

    def saddle_angular(self, lo, hi, kappa, w):
        """``sup W W psi < 0`` (mirrors ``_Checker.saddle_angular``; mask 0 by the caller)."""
        n, N = lo.shape[0], self.ch.region.n_robots
        T, v = self.angular_values(lo, hi)
        if T is None:
            return np.zeros(n, dtype=bool)
        ok = np.all(w[:, N:] == 0.0, axis=1)

        def const(a):
            return Batch(a, a)

        P, S = angular.angular_quad(T, list(v), kappa, [w[:, j] for j in range(N)], const)
        s_lo = np.broadcast_to(S.lo, (n,))
        s_hi = np.broadcast_to(S.hi, (n,))
        lb = np.where(s_lo > 0, s_lo, np.where(s_hi < 0, -s_hi, 0.0))
        L = Batch(lb, lb)
        up = np.broadcast_to((P - L * L).hi if isinstance(P, Batch) else P, (n,))
        return ok & (up < 0)


    def saddle_cone(self, lo, hi, kappa, w):
        """``sup E_j < 0`` (mirrors ``_Checker.saddle_cone``; mask 0 by the caller)."""
        n, N = lo.shape[0], self.ch.region.n_robots
        out = np.zeros(n, dtype=bool)
        T, v = self.cone_values(lo, hi)
        if T is None:
            return out
        one = w == 1.0
        rest = np.where(one, 0.0, w)
        for j in range(N):
            rows = one[:, j] & (one[:, :N].sum(axis=1) == 1) & np.all(rest == 0.0, axis=1)
            if T.plans[j] is None or not rows.any():
                continue
            r = np.flatnonzero(rows)
            sub = [Batch(np.broadcast_to(x.lo, (n,))[r], np.broadcast_to(x.hi, (n,))[r])
                   for x in v]

            E = cone.cone_quad(T, j, sub, kappa, _point, _top)
            ok = np.broadcast_to(E.hi, (r.size,)) < 0
            if not ok.all():  # round 8: the joint bound (:mod:`..navigation.cone_tight`)
                up = cone_tight.cone_tight(T, j, sub, kappa, self.ch.region.delta,
                                           self.cone_arith(T))
                ok = ok | (np.broadcast_to(up, (r.size,)) < 0)
            out[r] = ok
        return out

    def cone_arith(self, T) -> cone_tight.ConeArith:
        """:func:`..navigation.cone_tight.cone_tight`'s operations in directed rounding."""
        if "cone_arith" not in self._layouts:
            fn = (arb_code([cone.R_SYMBOL], list(T.r_exprs), name="nav_arb").directed
                  if T.r_exprs else None)  # None: no robot has a pair term (never called)

            def r_fun(k, r):
                out = fn(r)
                return out[k], out[k + 1]

            self._layouts["cone_arith"] = cone_tight.ConeArith(
                make=lambda a, b: Batch(np.asarray(a, dtype=float), np.asarray(b, dtype=float)),
                lo=lambda y: np.asarray(y.lo, dtype=float),
                hi=lambda y: np.asarray(y.hi, dtype=float), sqrt=lambda y: y.sqrt(),
                r_fun=r_fun)
        return self._layouts["cone_arith"]


def _point(a):
    return Batch(a, a)


def _top(y):
    return Batch(y.hi, y.hi)


def _data_index(claims, tree):
    """Per leaf, the row of its recorded data (constraint, vector, mask, radial robot)."""
    def rows(sel):
        return np.cumsum(sel) - 1

    # every saddle form carries a vector (record.py: SADDLES); the fast pass proves the natural
    # form only and leaves the others to arb, but their rows must be counted
    is_v = (claims == NO_CRITICAL) | np.isin(claims, SADDLES)
    return (rows(claims == OUTSIDE), rows(is_v), rows(is_v | (claims == RADIAL)),
            rows(claims == RADIAL))


def prove_leaves(ch, tree, lo, hi, kappa) -> np.ndarray:
    """The leaves of a navigation record the fast pass proves (a boolean array per leaf).

    Parameters
    ----------
    ch : navigation_replay._Checker
        The re-check's pieces (layout, parts, region) for this deployment.
    tree : NavigationTree or LeafBatch
        The leaves (their claims and data).
    lo, hi : numpy.ndarray
        The leaf boxes.
    kappa : float
    """
    claims = np.asarray(tree.claims).astype(np.int64)
    out = np.zeros(claims.size, dtype=bool)
    if not fpu_mode.available() or not claims.size:
        return out
    fast = ch.__dict__.get("fast_pass") or _Fast(ch)
    ch.fast_pass = fast  # one per checker: its layouts are compiled once for all batches
    io, iv, im, ir = _data_index(claims, tree)
    try:
        hc4 = np.flatnonzero(claims == NO_CRITICAL_HC4)  # the box alone (navigation_hc4)
        if hc4.size:
            out[hc4] = ch.critical(kappa).prove_batch(lo[hc4], hi[hc4])
        for code in (OUTSIDE, NO_CRITICAL, RADIAL, SADDLE, SADDLE_ANGULAR, SADDLE_RADIAL,
                     SADDLE_CONE):
            leaves = np.flatnonzero(claims == code)
            if not leaves.size:
                continue
            if code == OUTSIDE:
                keys = np.zeros(leaves.size, np.int64)
            elif code == RADIAL:
                keys = (np.asarray(tree.masks)[im[leaves]].astype(np.int64) << 8) + (
                    np.asarray(tree.radial)[ir[leaves]].astype(np.int64) + 128)
            else:
                keys = np.asarray(tree.masks)[im[leaves]].astype(np.int64)
            for key in np.unique(keys):
                group = leaves[keys == key]
                for a in range(0, group.size, CHUNK):
                    g = group[a:a + CHUNK]
                    out[g] = _claim(fast, code, int(key), g, tree, lo, hi, kappa,
                                    (io, iv, im, ir))
    except Unsupported:
        out[:] = False  # an operation outside the fast arithmetic: arb decides every leaf
    return out


def _claim(fast, code, key, g, tree, lo, hi, kappa, idx) -> np.ndarray:
    io, iv, im, ir = idx
    blo, bhi = lo[g], hi[g]
    if code == OUTSIDE:
        return fast.outside(blo, bhi, np.asarray(tree.constraint)[io[g]].astype(np.int64))
    if code == RADIAL:
        return fast.radial(blo, bhi, kappa, (key & 0xFF) - 128, key >> 8)
    u = np.asarray(tree.vectors, dtype=np.float64)[iv[g]]
    if code == NO_CRITICAL:
        return fast.no_critical(blo, bhi, kappa, u, key)
    if code == SADDLE_ANGULAR:
        return fast.saddle_angular(blo, bhi, kappa, u) if key == 0 else np.zeros(g.size, bool)
    if code == SADDLE_RADIAL:
        return fast.saddle_radial(blo, bhi, kappa, u) if key == 0 else np.zeros(g.size, bool)
    if code == SADDLE_CONE:
        return fast.saddle_cone(blo, bhi, kappa, u) if key == 0 else np.zeros(g.size, bool)
    return fast.saddle(blo, bhi, kappa, u, key)
