"""Re-proof of the moving-target condition on F3 minus the navigation record's saddle boxes.

The record (:mod:`canav_verify.certificates.conditions.moving_off_saddle`, format
``canav-moving-off-saddle/1``) lists the navigation record's no-critical-point leaves
(``NO_CRITICAL``, ``RADIAL`` and ``NO_CRITICAL_HC4``; it must list exactly those: a saddle or
undecided leaf listed is rejected), a local bisection tree per refined leaf (the navigation
record's split rule), a kind per box (``MISS``, ``VECTOR`` with a recorded ``u``, ``RADIAL``
with a recorded signed robot, ``TRIANGLE``), a bound per leaf and the sound side
``sup_R_upper``. Re-proved here, independently of the prover's float intervals, for every
box ``B`` of every leaf::

    MISS:     sup_B beta'_k < epsilon for some k, sup_B J < delta (one robot) or x outside the
              target disc (the navigation region's constraint);
    else:     kappa^2 sup (J N)_+ / d^2 <= the leaf's recorded bound (0 where J N <= 0), with
              d = (u . F)_lo / ||u|| (natural or mean-value form), (sign e_j . F)_lo, or
              kappa max(g, ||grad J||_mig) - sup J sup ||grad log beta'||,

``F = kappa grad J - J grad log beta'``, ``N = (grad_x J)^T Phi x``, every ``beta'_k``
intersected with ``[epsilon, inf)`` and ``J`` with ``[J floor, inf)`` (values on F3), ``g`` the
re-proved ``inf_grad_J``; and ``sup_R_upper`` at least every leaf bound. Each box is first
evaluated in the checker's directed rounding (:mod:`.directed`, batched), and in arb balls, then
arb end points, where that does not prove it. The leaves' claims and boxes come from the
navigation record, which the navigation re-check proves (this re-check relies on it). For a
split navigation record the part ``"near"`` lists the NEAR tree's no-critical-point leaves, boxes
over ``(a, x)``, ``a_j = q_j - x``, re-proved with every expression at ``q = a + x`` (the checker's
``tx``) and the mean-value form's x-derivative at fixed a; FAR's ``covered`` leaves are not
no-critical-point leaves.
"""

from __future__ import annotations

import base64
import math

import numpy as np
from flint import arb

from canav_verify.checker import fpu_mode
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.directed import Batch, Unsupported
from canav_verify.checker.navigation_fast import _Fast
from canav_verify.checker.navigation_replay import _Ball, _Checker, _Ends
from canav_verify.errors import ArgumentError
from canav_verify.navigation import compose
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    RADIAL,
    UNDECIDED,
    NavigationTree,
    split_point,
)

__all__ = ["recheck_off_saddle"]

FORMAT = "canav-moving-off-saddle/1"
MISS, VECTOR, RADIAL_BOX, TRIANGLE = 0, 1, 2, 3
CHUNK = 8192
MAX_LISTED = 5


def _unb64(s, dtype, name):
    try:
        return np.frombuffer(base64.b64decode(str(s).encode("ascii"), validate=True),
                             dtype=dtype).copy()
    except (ValueError, TypeError) as err:
        raise ArgumentError(f"{name}: not base64 of {np.dtype(dtype).str}") from err


# ---- the two arithmetics: batched directed rounding, one box in arb --------------------------
class _DirectedOps:
    """Batches of boxes (:class:`.directed.Batch`)."""

    def __init__(self, n):
        self.n = n

    def lo(self, v):
        return np.broadcast_to(np.asarray(v.lo if isinstance(v, Batch) else v, dtype=float),
                               (self.n,))

    def hi(self, v):
        return np.broadcast_to(np.asarray(v.hi if isinstance(v, Batch) else v, dtype=float),
                               (self.n,))

    def make(self, lo, hi):
        return Batch(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))

    def clamp(self, v, floor):
        return v.max(float(floor))  # [max(lo, f), max(hi, f)]: the values >= f

    @staticmethod
    def sqrt(v):
        return v.sqrt()

    @staticmethod
    def mig(v):
        lo, hi = np.asarray(v.lo, dtype=float), np.asarray(v.hi, dtype=float)
        m = np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))
        return Batch(m, m)

    def absmax(self, v):
        a = np.maximum(np.abs(self.lo(v)), np.abs(self.hi(v)))
        return Batch(a, a)


class _ArbOps:
    """One box in arb balls or arb end points (``A`` of :mod:`.navigation_replay`)."""

    def __init__(self, A):
        self.A = A

    def lo(self, v):
        return self.A.lo(v)

    def hi(self, v):
        return self.A.hi(v)

    def _from(self, lo: arb, hi: arb):
        if self.A is _Ball:
            return lo.union(hi)
        return ArbInterval(lo, hi)

    def make(self, lo, hi):
        return self.A.make(float(lo), float(hi))

    def clamp(self, v, floor):
        f = arb(float(floor))
        lo = self.A.lo(v)
        lo = lo if lo > f else f
        hi = self.A.hi(v)
        hi = hi if hi > lo else lo
        return self._from(lo, hi)

    def sqrt(self, v):
        """Of a non-negative enclosure (sums of squares)."""
        if self.A is _Ball:
            return v.sqrt()
        if v.whole:
            return v
        lo = v.lo if v.lo > 0 else arb(0)
        return ArbInterval._outer(lo.sqrt(), v.hi.sqrt())

    def mig(self, v):
        lo, hi = self.A.lo(v), self.A.hi(v)
        m = lo if lo > 0 else (-hi if hi < 0 else arb(0))
        return self._from(m, m)

    def absmax(self, v):
        lo, hi = abs(self.A.lo(v)), abs(self.A.hi(v))
        a = lo if lo > hi else hi
        return self._from(a, a)


def _sel(k, b):
    return 1.0


def _inv(k, b):
    return 1.0 / b


class _Replay:
    """The bound of one kind of box, in either arithmetic (pieces ``V`` on the box)."""

    def __init__(self, prepared, ch, *, kappa, j_floor, grad_floor, epsilon):
        self.ch, self.L = ch, ch.L
        self.kappa, self.j_floor = float(kappa), float(j_floor)
        self.g, self.eps = max(float(grad_floor), 0.0), float(epsilon)
        ws = prepared.workspace
        self.Phi = [[float(v) for v in row] for row in ws.target.Phi]
        self.off = [float(v) for v in prepared.dynamics_offset]

    def _around(self, ops, v):
        return ops.make(np.nextafter(v, -np.inf), np.nextafter(v, np.inf))

    def on_F3(self, ops, V):
        V = list(V)
        V[self.L.J] = ops.clamp(V[self.L.J], self.j_floor)
        for i in self.L.beta:
            V[i] = ops.clamp(V[i], self.eps)
        return V

    def miss(self, ops, V, G):
        """The box certainly misses F3."""
        out = ops.hi(G[self.ch.P + 1]) < 0
        for i in self.L.beta:
            out = out | (ops.hi(V[i]) < self.eps)
        if self.j_floor > 0:
            out = out | (ops.hi(V[self.L.J]) < self.j_floor)
        return out

    def jn(self, ops, Vf, xlo, xhi):
        """``sup J N`` (``N = (grad_x J)^T Phi x``, x in the frame of eq 3)."""
        xt = [ops.make(xlo[k], xhi[k]) + self._around(ops, self.off[k]) for k in range(2)]
        px = [self._around(ops, self.Phi[r][0]) * xt[0] + self._around(ops, self.Phi[r][1])
              * xt[1] for r in range(2)]
        N = Vf[self.L.gxJ[0]] * px[0] + Vf[self.L.gxJ[1]] * px[1]
        return ops.hi(Vf[self.L.J] * N)

    def vector(self, ops, Vf, V, Vc, dz, u):
        """``((u . F)_lo, ||u||^2 upper)``: the natural form on box and F3, the mean-value form
        on the box."""
        F = compose.field(self.L, Vf, self.kappa, _sel, _inv)
        s, n2 = 0.0, 0.0
        for c in range(self.ch.q):
            s = F[c] * u[c] + s
            n2 = ops.make(u[c], u[c]) * u[c] + n2
        mv = compose.mean_value_dot(self.L, V, Vc, self.kappa, u, dz,
                                    relative=self.ch.relative)  # NEAR: d/dx at fixed a
        a, b = ops.lo(s), ops.lo(mv)
        return (np.maximum(a, b) if isinstance(a, np.ndarray) else (a if a > b else b)), \
            ops.hi(n2)

    def radial(self, ops, Vf, signed):
        j, sgn = abs(int(signed)) - 1, (1.0 if signed > 0 else -1.0)
        return ops.lo(compose.radial(self.L, Vf, self.kappa, _sel, _inv, j) * sgn)

    def triangle(self, ops, Vf):
        L = self.L
        mig, gl2 = 0.0, 0.0
        for c in range(self.ch.q):
            m = ops.mig(Vf[L.gJ[c]])
            mig = m * m + mig
            s = 0.0
            for kk in range(self.ch.P):
                if (kk, c) in L.gb:
                    s = Vf[L.gb[(kk, c)]] / Vf[L.beta[kk]] + s
            a = ops.absmax(s)
            gl2 = a * a + gl2
        gn = ops.lo(ops.sqrt(mig))
        if isinstance(gn, np.ndarray):
            gn = np.maximum(gn, self.g)
        else:
            gn = gn if gn > self.g else arb(self.g)
        Jhi = ops.hi(Vf[L.J])
        d = ops.make(gn, gn) * self.kappa - ops.make(Jhi, Jhi) * ops.sqrt(gl2) \
            if isinstance(gn, np.ndarray) else (ops._from(gn, gn) * self.kappa
                                                 - ops._from(Jhi, Jhi) * ops.sqrt(gl2))
        return ops.lo(d)

    def bound(self, ops, jn, d, n2):
        """``kappa^2 jn n2 / d^2`` rounded up (the caller handles ``jn <= 0`` and ``d <= 0``)."""
        k = self.kappa
        if isinstance(jn, np.ndarray):
            num = Batch(jn, jn) * k * k * Batch(n2, n2)
            den = Batch(d, d) * Batch(d, d)
            return ops.hi(num / den)
        num = ops._from(jn, jn) * k * k * ops._from(n2, n2)
        den = ops._from(d, d) * ops._from(d, d)
        return ops.hi(num / den)


def _boxes(tree, leaves, refined):
    """Every box of the record in order, with its leaf row."""
    lo, hi, _ = tree.boxes()
    q = tree.dim - 2
    subs, prev = {}, -1
    for r in refined:
        k = int(r["leaf"])
        if not (prev < k < leaves.size):
            raise ArgumentError("refined: leaf rows must increase and exist")
        prev = k
        sp_ = _unb64(r["split_parent"], "<i4", "split_parent")
        sd = _unb64(r["split_dim"], "u1", "split_dim")
        t = NavigationTree(dim=tree.dim, root_lo=lo[leaves[k]], root_hi=hi[leaves[k]],
                           split_parent=sp_, split_dim=sd,
                           claims=np.full(sp_.size + 1, UNDECIDED, dtype=np.uint8),
                           constraint=np.zeros(0, np.uint8), vectors=np.zeros((0, q)),
                           masks=np.zeros(0, np.uint32), radial=np.zeros(0, np.int8))
        subs[k] = t.boxes()[:2]
    blo, bhi, own = [], [], []
    for k in range(leaves.size):
        if k in subs:
            a, b = subs[k]
        else:
            a, b = lo[leaves[k]][None, :], hi[leaves[k]][None, :]
        blo.append(a)
        bhi.append(b)
        own.append(np.full(a.shape[0], k))
    if not blo:  # a tree with no leaf free of critical points (a NEAR tree still undecided)
        return np.zeros((0, tree.dim)), np.zeros((0, tree.dim)), np.zeros(0, dtype=np.int64)
    return np.concatenate(blo), np.concatenate(bhi), np.concatenate(own)


def _directed(R, fast, lo, hi, kinds, U, signed, limit):
    """Per box: proved in directed rounding (boolean array)."""
    n = lo.shape[0]
    ops = _DirectedOps(n)
    V = fast.values(lo, hi, 0, full=True)
    G = fast.values(lo, hi, 1)
    miss = R.miss(ops, V, G)
    ok = np.zeros(n, dtype=bool)
    ok[kinds == MISS] = miss[kinds == MISS]
    Vf = R.on_F3(ops, V)
    q = R.ch.q
    jn = R.jn(ops, Vf, [lo[:, q], lo[:, q + 1]], [hi[:, q], hi[:, q + 1]])
    c = split_point(lo, hi)
    Vc = fast.values(c, c, 0, full=True)
    dz = [Batch(lo[:, k], hi[:, k]) - Batch(c[:, k], c[:, k]) for k in range(lo.shape[1])]
    d = np.full(n, -np.inf)
    n2 = np.ones(n)
    v = kinds == VECTOR
    if v.any():
        dv, nv = R.vector(ops, Vf, V, Vc, dz, [U[:, k] for k in range(q)])
        d, n2 = np.where(v, dv, d), np.where(v, nv, n2)
    t = kinds == TRIANGLE
    if t.any():
        d = np.where(t, R.triangle(ops, Vf), d)
    for s in np.unique(signed[kinds == RADIAL_BOX]):
        r = (kinds == RADIAL_BOX) & (signed == s)
        d = np.where(r, R.radial(ops, Vf, s), d)
    with np.errstate(all="ignore"):
        b = R.bound(ops, np.maximum(jn, 0.0), np.where(d > 0, d, 1.0), n2)
    b = np.where(jn <= 0, 0.0, np.where(d > 0, b, np.inf))
    live = kinds != MISS
    ok[live] = (b <= limit)[live] & ~np.isnan(b[live])
    return ok


def _arb_one(R, ch, A, lo, hi, kind, u, signed, limit) -> bool:
    ops = _ArbOps(A)
    V = ch._values(A, lo, hi, 0, full=True)
    if kind == MISS:
        G = ch._values(A, lo, hi, 1)
        return bool(R.miss(ops, V, G))
    Vf = R.on_F3(ops, V)
    q = R.ch.q
    jn = R.jn(ops, Vf, lo[q:], hi[q:])
    if jn <= 0:
        return bool(limit >= 0)  # R <= 0 on the box
    n2 = arb(1)
    if kind == VECTOR:
        c = [float(v) for v in split_point(lo, hi)]
        Vc = ch._values(A, c, c, 0, full=True)
        dz = [A.make(float(a), float(b)) - A.make(m, m) for a, b, m in zip(lo, hi, c,
                                                                             strict=True)]
        d, n2 = R.vector(ops, Vf, V, Vc, dz, [float(x) for x in u])
    elif kind == TRIANGLE:
        d = R.triangle(ops, Vf)
    else:
        d = R.radial(ops, Vf, signed)
    if not d > 0:
        return False
    return bool(R.bound(ops, jn, d, n2) <= arb(float(limit)))


def _recheck_part(part, tree, ch, R, where) -> tuple[str, np.ndarray]:
    """Re-prove one tree's part of the record (``ch`` reads that tree's boxes); ``("",
    leaf bounds)`` or ``(why, _)``."""
    claims = tree.claims
    leaves = _unb64(part["leaves"], "<i4", "leaves").astype(np.int64)
    free = (NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)  # the HC4 claim's leaves too
    want = np.flatnonzero(np.isin(claims, free))
    if leaves.size != want.size or np.any(leaves != want):
        bad = [int(k) for k in leaves if not (0 <= k < claims.size)
               or claims[k] not in free][:MAX_LISTED]
        return ((f"{where}: leaves {bad} are listed as off-saddle but are not no-critical-point "
                 "leaves of the navigation record" if bad else
                 f"{where}: the listed leaves are not the navigation record's no-critical-point "
                 "leaves"), None)
    blo, bhi, own = _boxes(tree, leaves, part.get("refined", []))
    kinds = _unb64(part["kinds"], "i1", "kinds").astype(np.int64)
    if kinds.size != blo.shape[0]:
        return (f"{where}: {kinds.size} box kinds for {blo.shape[0]} boxes (a sub-box dropped "
                "or added)", None)
    q = tree.dim - 2
    vec = _unb64(part["vectors"], "<f2", "vectors").astype(np.float64).reshape(-1, q)
    if vec.shape[0] != int(np.count_nonzero(kinds == VECTOR)):
        return f"{where}: one vector per VECTOR box expected", None
    U = np.zeros((kinds.size, q))
    U[kinds == VECTOR] = vec
    if not np.all(np.isfinite(vec)):
        return f"{where}: a recorded vector is not finite", None
    rad = _unb64(part["radial"], "i1", "radial").astype(np.int64)
    if rad.size != int(np.count_nonzero(kinds == RADIAL_BOX)):
        return f"{where}: one signed robot per RADIAL box expected", None
    if np.any((rad == 0) | (np.abs(rad) > tree.dim // 2 - 1)):
        return f"{where}: a radial box's signed robot is not a robot", None
    signed = np.zeros(kinds.size, dtype=np.int64)
    signed[kinds == RADIAL_BOX] = rad
    if np.any((kinds < MISS) | (kinds > TRIANGLE)):
        return f"{where}: unknown box kind", None
    lb = _unb64(part["leaf_bounds"], "<f8", "leaf_bounds")
    if lb.size != leaves.size:
        return f"{where}: one bound per leaf expected", None
    limit = lb[own]
    ok = np.zeros(kinds.size, dtype=bool)
    if fpu_mode.available():
        fast = _Fast(ch)
        try:
            for a in range(0, kinds.size, CHUNK):
                s = slice(a, a + CHUNK)
                ok[s] = _directed(R, fast, blo[s], bhi[s], kinds[s], U[s], signed[s], limit[s])
        except Unsupported:
            ok[:] = False
    for i in np.flatnonzero(~ok):
        if not any(_arb_one(R, ch, A, blo[i], bhi[i], int(kinds[i]), U[i], int(signed[i]),
                            limit[i]) for A in (_Ball, _Ends)):
            what = "misses F3" if kinds[i] == MISS else f"has sup R <= {float(limit[i])!r}"
            return (f"{where}: box {int(i)} (leaf {int(leaves[own[i]])}): not re-proved that it "
                    f"{what}"), None
    return "", lb


def recheck_off_saddle(record, nav_record, prepared, *, kappa, j_floor, grad_floor, epsilon,
                       delta) -> str:
    """``""`` when the record re-proves (see the module), else why not.

    A split navigation record (a NEAR tree over ``(a, x)``, :mod:`..navigation.relative`) needs
    NEAR's part under ``record["near"]``: its leaves must be NEAR's no-critical-point leaves and
    its boxes are re-proved over ``(a, x)`` (every expression at ``q = a + x``, the mean-value
    form's x-derivative at fixed a); FAR's part (the top level) lists FAR's, ``covered`` leaves
    excluded.

    Parameters
    ----------
    record : dict
        The off-saddle record.
    nav_record : dict
        The certificate's navigation record (``{"tree": ...}``, and ``"near"`` when split),
        re-proved by the navigation re-check.
    prepared : Prepared
    kappa, j_floor, grad_floor, epsilon, delta : float
        The certified gain, J's floor on F3, the re-proved ``inf_grad_J`` lower side, F3's
        epsilon and the navigation region's delta.
    """
    try:
        if record.get("format") != FORMAT:
            return f"format: expected {FORMAT!r}"
        if "leaves" not in record and float(record.get("sup_R_upper", 0.0)) == math.inf:
            return ""  # the compact record: sup R <= +inf claims nothing, no leaf is listed
        near_nav = nav_record.get("near")
        if (near_nav is None) != (record.get("near") is None):
            return ("near: the navigation record has a NEAR tree and the off-saddle record no "
                    "part for it, or the other way round")
        region = navigation_region(prepared, delta=float(delta))
        parts = [(record, nav_record["tree"], _Checker(region), "tree")]
        if near_nav is not None:
            parts.append((record["near"], near_nav["tree"], _Checker(region, relative=True),
                          "near.tree"))
        bounds = []
        for part, tree_d, ch, where in parts:
            R = _Replay(prepared, ch, kappa=kappa, j_floor=j_floor, grad_floor=grad_floor,
                        epsilon=epsilon)
            why, lb = _recheck_part(part, NavigationTree.from_dict(tree_d), ch, R, where)
            if why:
                return why.removeprefix("tree: ") if len(parts) == 1 else why
            bounds.append(lb)
        sup = float(record["sup_R_upper"])
        allb = np.concatenate(bounds)
        if not (sup >= 0 and np.all(sup >= allb)):
            return f"sup_R_upper {sup!r} is below a leaf's bound"
        return ""
    except (KeyError, TypeError, ValueError, ArgumentError) as err:
        return f"malformed off-saddle record ({err})"
