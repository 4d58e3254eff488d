"""Independent re-check of a navigation record in arb arithmetic (python-flint).

Rebuilds the region from the workspace (not from the record), the leaf boxes from the split
record (a batch of leaves at a time, :meth:`NavigationTree.leaf_batches`), and re-proves every closed leaf's claim and the failure witness with evaluators that
:mod:`canav_verify.checker.arb_code` generates from the same SymPy pieces: arb balls first,
then intervals with exact arb end points (:mod:`canav_verify.checker.arb_endpoints`) where balls
are too wide. A batched first pass in directed rounding (:mod:`.navigation_fast`) proves most
leaves at once; only the others are re-proved here, leaf by leaf. It imports neither the bound
engine nor the float interval arithmetic of the prover (the arb printer itself still imports the
shared code generator, see the package notes).
"""

from __future__ import annotations

import base64
import math
from fractions import Fraction

import numpy as np
from flint import arb

from canav_verify.checker import navigation_fast
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import WHOLE, ArbInterval
from canav_verify.checker.navigation_hc4 import CriticalCheck
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.navigation import angular, centred, compose, cone, cone_tight
from canav_verify.navigation.krawczyk import congruent_gershgorin, krawczyk_contains
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    COVERED,
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    OUTSIDE,
    RADIAL,
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_CENTRED,
    SADDLE_CONE,
    SADDLE_RADIAL,
    SADDLES,
    UNDECIDED,
    NavigationTree,
    split_point,
)
from canav_verify.navigation.relative import COORDINATES, near_root, shift_all
from canav_verify.pipeline import prepare
from canav_verify.workspace import Workspace

__all__ = ["recheck_navigation"]

RECORD_FORMAT = "canav-navigation-record/1"
MAX_LISTED = 10


def box_to_arb(lo: float, hi: float) -> arb:
    """The arb ball containing ``[lo, hi]`` (both ends exactly; infinite ends give ``+/- inf``)."""
    return arb(float(lo)).union(arb(float(hi)))


def _compiled(syms, exprs, arithmetic: str):
    """The checker's own arb code (:mod:`canav_verify.checker.arb_code`) in one arithmetic."""
    code = arb_code(syms, exprs, name="nav_arb")
    return code.ball if arithmetic == "ball" else code.interval


class _Ball:
    """arb balls."""

    name = "ball"

    @staticmethod
    def box(lo, hi):
        return [box_to_arb(a, b) for a, b in zip(lo, hi, strict=True)]

    @staticmethod
    def lo(v):
        v = v if isinstance(v, arb) else arb(v)
        return v.lower() if v.is_finite() else arb("-inf")

    @staticmethod
    def hi(v):
        v = v if isinstance(v, arb) else arb(v)
        return v.upper() if v.is_finite() else arb("inf")

    @staticmethod
    def make(a, b):
        return box_to_arb(a, b)

    @staticmethod
    def point(a):
        return arb(a)


class _Ends:
    """Intervals with exact arb end points."""

    name = "interval"

    @staticmethod
    def box(lo, hi):
        return [ArbInterval.from_floats(float(a), float(b)) for a, b in zip(lo, hi, strict=True)]

    @staticmethod
    def lo(v):
        if isinstance(v, int | float):
            return arb(v)
        return arb("-inf") if v.whole else v.lo

    @staticmethod
    def hi(v):
        if isinstance(v, int | float):
            return arb(v)
        return arb("inf") if v.whole else v.hi

    @staticmethod
    def make(a, b):
        return ArbInterval.from_floats(float(a), float(b))

    @staticmethod
    def point(a):
        return ArbInterval(a, a) if a.is_finite() else WHOLE


class _Checker:
    """The leaf re-proofs for one region; ``relative``: boxes over ``(a, x)``, ``a_j = q_j -
    x`` (a NEAR tree, :mod:`..navigation.relative`: every expression compiled at ``q = a + x``,
    the mean-value forms refused); ``near``: the half-width D of the record's NEAR box, which
    ``covered`` leaves must lie in (0: none may)."""

    def __init__(self, region, relative: bool = False, near: float = 0.0):
        self.region = region
        self.relative, self.near = bool(relative), float(near)
        self.L = compose.piece_layout(region.model)
        syms = list(region.symbols[:-1])
        self.P = region.n_pairs
        self.q = region.model.dim
        self.upper = [(a, b) for a in range(self.q) for b in range(a, self.q)]
        L = self.L
        # pieces of the field claims first; hess J and d(grad J)/dx only for (c) and the
        # mean-value form
        extra = set(L.HJ.values()) | set((L.dgx or {}).values()) | set(L.gxJ)
        self.parts = (tuple(i for i in range(len(L.exprs)) if i not in extra),
                      tuple(sorted(extra)))
        self.fn = {a.name: tuple(_compiled(syms, self.tx([L.exprs[i] for i in part]), a.name)
                                 for part in self.parts)
                   + (_compiled(syms, self.tx(region.constraints), a.name),)
                   for a in (_Ball, _Ends)}
        self.syms = syms
        self._layouts = {}

    def tx(self, exprs) -> list:
        """The expressions at ``q = a + x`` when relative, else as they are."""
        return shift_all(self.region.model, exprs) if self.relative else list(exprs)

    def covered(self, lo, hi) -> bool:
        """``-D <= q_j,c - x_c <= D`` on the whole (q, x) box, in exact rationals."""
        if not self.near > 0 or self.relative:
            return False
        D, q = Fraction(self.near), self.q
        return all(Fraction(float(lo[c])) - Fraction(float(hi[q + c % 2])) >= -D
                   and Fraction(float(hi[c])) - Fraction(float(lo[q + c % 2])) <= D
                   for c in range(q))

    def _layout(self, key, build, A):
        """An extra piece layout (``build(model)``) and its arb function in the arithmetic
        ``A`` (both compiled on first use), or None when the model has none."""
        if key not in self._layouts:
            T = build(self.region.model)
            fns = ({a.name: _compiled(self.syms, self.tx(T.exprs), a.name)
                    for a in (_Ball, _Ends)}
                   if T is not None else None)
            self._layouts[key] = (T, fns)
        T, fns = self._layouts[key]
        return (T, fns[A.name]) if T is not None else None

    def critical(self, kappa) -> CriticalCheck:
        """The no_critical_hc4 re-proof at ``kappa`` (:mod:`.navigation_hc4`), built once."""
        if self.__dict__.get("_critical_kappa") != kappa:
            self._critical = CriticalCheck(self.region, kappa, self.relative)
            self._critical_kappa = kappa
        return self._critical

    def third(self, A):
        """The third-derivative layout and its arb function, or None."""
        return self._layout("third", centred.third_layout, A)

    def angular(self, A):
        """The angular layout and its arb function, or None."""
        return self._layout("angular", angular.angular_layout, A)

    def cone(self, A):
        """The cone layout and its arb function, or None."""
        return self._layout("cone", cone.cone_layout, A)

    def _values(self, A, lo, hi, which, full=False):
        box = A.box(lo, hi)
        if which == 1:
            return self.fn[A.name][2](*box)
        V = [None] * len(self.L.exprs)
        for part, fn in zip(self.parts[:2 if full else 1], self.fn[A.name], strict=False):
            for i, val in zip(part, fn(*box), strict=True):
                V[i] = val
        return V

    def outside(self, A, lo, hi, k) -> bool:
        g = self._values(A, lo, hi, 1)
        if k >= len(g):
            return False
        return bool(A.hi(g[k]) <= 0) if k < self.P else bool(A.hi(g[k]) < 0)

    def _onesided(self, A, V, mask):
        tops = {}
        for kk in range(self.P):
            if mask >> kk & 1:
                t = A.hi(V[self.L.beta[kk]])
                if not t > 0:
                    return None
                tops[kk] = A.point(t)

        def sel(k, b):
            return 1.0

        def inv(k, b):
            return 1.0 / tops[k] if k in tops else 1.0 / b

        return sel, inv

    def no_critical(self, A, lo, hi, kappa, u, mask) -> bool:
        V = self._values(A, lo, hi, 0)
        si = self._onesided(A, V, mask)
        if si is None:
            return False
        F = compose.field(self.L, V, kappa, *si)
        s = 0.0
        for c in range(self.q):
            if u[c] != 0.0:
                s = F[c] * float(u[c]) + s
        if not A.lo(s) > 0:
            if mask != 0 or self.relative:  # the mean-value form: d/dx at fixed q
                return False
            # the mean-value form at the box's split point (inside the box)
            c = [float(v) for v in split_point(lo, hi)]
            vc = self._values(A, c, c, 0, full=True)
            V = self._values(A, lo, hi, 0, full=True)
            dz = [A.make(float(a), float(b)) - A.make(m, m) for a, b, m in zip(lo, hi, c,
                                                                                 strict=True)]
            mv = compose.mean_value_dot(self.L, V, vc, kappa, [float(v) for v in u], dz)
            if not A.lo(mv) > 0:
                return False
        for kk in range(self.P):
            if not mask >> kk & 1:
                continue
            d, zero = 0.0, True
            for c in range(self.q):
                if (kk, c) in self.L.gb and u[c] != 0.0:
                    d = V[self.L.gb[(kk, c)]] * float(u[c]) + d
                    zero = False
            if not zero and not A.hi(d) < 0:
                return False
        return True

    def radial(self, A, lo, hi, kappa, signed, mask) -> bool:
        j, sgn = abs(int(signed)) - 1, (1.0 if signed > 0 else -1.0)
        if not 0 <= j < self.region.n_robots:
            return False
        V = self._values(A, lo, hi, 0)
        si = self._onesided(A, V, mask)
        if si is None:
            return False
        R = compose.radial(self.L, V, kappa, *si, j)
        if not A.lo(R * sgn) > 0:
            return False
        for kk, d in compose.radial_shell_dots(self.L, V, j).items():
            if mask >> kk & 1 and not A.hi(d * sgn) < 0:
                return False
        return True

    def saddle(self, A, lo, hi, kappa, eta, mask) -> bool:
        V = self._values(A, lo, hi, 0, full=True)

        def sel(k, b):
            return b if mask >> k & 1 else 1.0

        def inv(k, b):
            return 1.0 if mask >> k & 1 else 1.0 / b

        C = compose.curvature(self.L, V, kappa, sel, inv)
        s = 0.0
        for a, b in self.upper:
            coef = A.make(float(eta[a]), float(eta[a])) * float(eta[b])
            if a != b:
                coef = coef * 2.0
            s = C[(a, b)] * coef + s
        return bool(A.hi(s) < 0)

    def saddle_centred(self, A, lo, hi, kappa, eta, mask) -> bool:
        """Claim (c) in centred form at the box's split point (mask 0, :mod:`..navigation.
        centred`)."""
        t = self.third(A)
        if t is None or mask != 0 or self.relative:  # the centred form: d/dx at fixed q
            return False
        T, fn3 = t
        V = self._values(A, lo, hi, 0, full=True)
        v3 = list(fn3(*A.box(lo, hi)))
        c = [float(v) for v in split_point(lo, hi)]
        vc = self._values(A, c, c, 0, full=True)
        dz = [A.make(float(a), float(b)) - A.make(m, m) for a, b, m in zip(lo, hi, c, strict=True)]

        def const(a):
            return A.make(float(a), float(a))

        Q = centred.saddle_mean_value(self.L, T, V, v3, vc, kappa, [float(e) for e in eta], dz,
                                      const)
        return bool(A.hi(Q) < 0)

    def saddle_radial(self, A, lo, hi, kappa, eta, mask) -> bool:
        """Claim (c) as ``sup P - kappa inf S^2 < 0`` (mask 0, :func:`..navigation.centred.
        saddle_radial`)."""
        t = self.third(A)
        if t is None or mask != 0:
            return False
        T, fn3 = t
        V = self._values(A, lo, hi, 0, full=True)
        v3 = list(fn3(*A.box(lo, hi)))

        def const(a):
            return A.make(float(a), float(a))

        P, S = centred.saddle_radial(self.L, T, V, v3, kappa, [float(e) for e in eta], const)
        s_lo, s_hi = A.lo(S), A.hi(S)
        zero = arb(0)
        lb = s_lo * s_lo if s_lo > zero else (s_hi * s_hi if s_hi < zero else zero)
        return bool(_Ball.hi(A.hi(P) - lb * kappa) < zero)

    def saddle_angular(self, A, lo, hi, kappa, w, mask) -> bool:
        """``sup W W psi < 0`` with ``W = sum_j w_j V_j`` (mask 0, :mod:`..navigation.angular`;
        the vector is ``w`` then zeros)."""
        t = self.angular(A)
        N = self.region.n_robots
        if t is None or mask != 0 or any(float(e) != 0.0 for e in w[N:]):
            return False
        T, fn = t
        v = list(fn(*A.box(lo, hi)))

        def const(a):
            return A.make(float(a), float(a))

        P, S = angular.angular_quad(T, v, kappa, [float(e) for e in w[:N]], const)
        s_lo, s_hi = A.lo(S), A.hi(S)
        zero = arb(0)
        lb = s_lo * s_lo if s_lo > zero else (s_hi * s_hi if s_hi < zero else zero)
        return bool(_Ball.hi(A.hi(P) - lb) < zero)

    def saddle_cone(self, A, lo, hi, kappa, w, mask) -> bool:
        """``sup E_j < 0`` (mask 0, :mod:`..navigation.cone`; the vector is the one-hot robot j
        then zeros)."""
        t = self.cone(A)
        j = cone_robot(w, self.region.n_robots)
        if t is None or mask != 0 or j is None or t[0].plans[j] is None:
            return False
        T, fn = t
        v = list(fn(*A.box(lo, hi)))

        def const(a):
            return A.make(float(a), float(a))

        def top(y):
            return A.point(A.hi(y))

        E = cone.cone_quad(T, j, v, kappa, const, top)
        if _Ball.hi(A.hi(E)) < arb(0):
            return True
        # round 8: the joint bound, in this arithmetic (:mod:`..navigation.cone_tight`)
        up = cone_tight.cone_tight(T, j, v, kappa, self.region.delta, self.cone_arith(A))
        return up is not None and bool(up < 0)

    def cone_arith(self, A) -> cone_tight.ConeArith:
        """:func:`..navigation.cone_tight.cone_tight`'s operations in the arithmetic ``A``."""
        key = "cone_arith_" + A.name
        if key not in self._layouts:
            T = self.cone(A)[0]
            fn = _compiled([cone.R_SYMBOL], list(T.r_exprs), A.name) if T.r_exprs else None

            def r_fun(k, r):
                out = list(fn(r))
                return out[k], out[k + 1]

            def sqrt(y):
                t = A.hi(y)
                return A.point(t.sqrt().upper() if t.is_finite() and t >= 0 else arb("inf"))

            self._layouts[key] = cone_tight.ConeArith(
                make=lambda a, b: A.make(float(a), float(b)), lo=lambda y: _float_down(A.lo(y)),
                hi=lambda y: -_float_down(-A.hi(y)), sqrt=sqrt, r_fun=r_fun)
        return self._layouts[key]

    def witness(self, A, w, kappa) -> str:
        x = [float.fromhex(v) for v in w["x"]]
        qlo = [float.fromhex(v) for v in w["q_lo"]]
        qhi = [float.fromhex(v) for v in w["q_hi"]]
        y = [float.fromhex(v) for v in w["y"]]
        n = self.q
        Y = np.frombuffer(_b64(w["Y"]), dtype="<f8").reshape(n, n)
        P = np.frombuffer(_b64(w["P"]), dtype="<f8").reshape(n, n)
        g = self._values(A, qlo + x, qhi + x, 1)
        for k in range(len(g)):
            if not (A.lo(g[k]) > 0 if k < self.P else A.lo(g[k]) >= 0):
                return f"witness: the box is not certainly in the region (constraint {k})"

        def sel(k, b):
            return 1.0

        def inv(k, b):
            return 1.0 / b

        Vy = self._values(A, y + x, y + x, 0, full=True)
        Fy = compose.field(self.L, Vy, kappa, sel, inv)
        V = self._values(A, qlo + x, qhi + x, 0, full=True)
        F = compose.field(self.L, V, kappa, sel, inv)
        Cd = compose.curvature(self.L, V, kappa, sel, inv)
        C = [[Cd[(min(a, b), max(a, b))] for b in range(n)] for a in range(n)]
        J = V[self.L.J]
        jac = [[(F[a] * V[self.L.gJ[b]] + C[a][b]) / J for b in range(n)] for a in range(n)]
        if not krawczyk_contains(Fy, jac, Y, y, qlo, qhi, A.make, A.lo, A.hi):
            return "witness: Krawczyk's test does not prove a unique critical point in the box"
        if not congruent_gershgorin(C, P, A.make, A.lo):
            return "witness: the Hessian of psi is not proved positive definite on the box"
        return ""


def _float_down(a) -> float:
    """The largest double <= the arb value ``a`` (an exact point: an end; -inf, inf kept)."""
    a = a if isinstance(a, arb) else arb(a)
    if not a.is_finite():
        return -math.inf if a < 0 else math.inf
    f = float(a.mid())
    return f if arb(f) <= a.lower() else math.nextafter(f, -math.inf)


def cone_robot(w, n_robots: int) -> int | None:
    """Robot j of a saddle_cone vector (the one-hot j then zeros), or None when it is not one."""
    w = [float(e) for e in w]
    ones = [k for k in range(n_robots) if w[k] == 1.0]
    if len(ones) != 1 or any(e != 0.0 for k, e in enumerate(w) if k != ones[0]):
        return None
    return ones[0]


def _b64(s) -> bytes:
    try:
        return base64.b64decode(str(s).encode("ascii"), validate=True)
    except ValueError as err:
        raise ArgumentError("witness: a matrix is not base64") from err


def _prepared(obj):
    if hasattr(obj, "model") and hasattr(obj, "workspace"):
        return obj

    if isinstance(obj, Workspace):
        return prepare(obj)
    raise ArgumentError(f"prepared_or_workspace: expected a Prepared or a Workspace, got "
                        f"{type(obj).__name__}")


def _leaf_ok(ch, lo, hi, kappa, code, data) -> bool:
    if code == COVERED:
        return ch.covered(lo, hi)
    if code == NO_CRITICAL_HC4:
        return ch.critical(kappa).prove_one(lo, hi)
    for A in (_Ball, _Ends):
        if code == OUTSIDE:
            ok = ch.outside(A, lo, hi, int(data))
        elif code == NO_CRITICAL:
            ok = ch.no_critical(A, lo, hi, kappa, data[0], int(data[1]))
        elif code == RADIAL:
            ok = ch.radial(A, lo, hi, kappa, int(data[0]), int(data[1]))
        elif code == SADDLE:
            ok = ch.saddle(A, lo, hi, kappa, data[0], int(data[1]))
        elif code == SADDLE_CENTRED:
            ok = ch.saddle_centred(A, lo, hi, kappa, data[0], int(data[1]))
        elif code == SADDLE_RADIAL:
            ok = ch.saddle_radial(A, lo, hi, kappa, data[0], int(data[1]))
        elif code == SADDLE_ANGULAR:
            ok = ch.saddle_angular(A, lo, hi, kappa, data[0], int(data[1]))
        elif code == SADDLE_CONE:
            ok = ch.saddle_cone(A, lo, hi, kappa, data[0], int(data[1]))
        else:
            return False
        if ok:
            return True
    return False


def recheck_navigation(record, prepared_or_workspace, *, max_failures: int | None = None,
                       arith: str = "auto") -> list[str]:
    """Re-prove a navigation record in arb; an empty list means verified.

    Parameters
    ----------
    record : dict
        ``NavigationResult.record`` (or its JSON).
    prepared_or_workspace : Prepared or Workspace
        The deployment the record claims to certify; the region is rebuilt from it.
    max_failures : int, optional
        Stop after this many leaves failed to re-prove (default: check every leaf).
    arith : {"auto", "arb"}
        ``"auto"``: the batched directed-rounding pass first (:mod:`.navigation_fast`), arb
        for the leaves it leaves open; ``"arb"``: arb for every leaf.

    Returns
    -------
    list of str
        One line per problem (at most a few failed leaves are listed, with their count).
    """
    try:
        if record.get("format") != RECORD_FORMAT:
            return [f"format: expected {RECORD_FORMAT!r}, got {record.get('format')!r}"]
        kappa = float.fromhex(record["kappa"])
        delta = float.fromhex(record["delta"])
        verdict = record["verdict"]
    except (AttributeError, KeyError, TypeError, ValueError) as err:
        return [f"record: missing or malformed field ({err})"]
    if not (math.isfinite(kappa) and kappa > 0 and math.isfinite(delta) and delta > 0):
        return ["record: kappa and delta must be finite and > 0"]
    try:
        region = navigation_region(_prepared(prepared_or_workspace), delta=delta)
    except CanavError as err:
        return [f"workspace: {err}"]
    problems = []
    disc = record.get("disc", {})
    try:
        c = [float.fromhex(v) for v in disc["center"]]
        r = float.fromhex(disc["radius"])
    except (KeyError, TypeError, ValueError):
        return ["disc: missing or malformed target disc"]
    if c != list(region.disc_center) or r < region.disc_radius:
        problems.append("disc: the record's target disc is not the workspace's")
    if record.get("pair_keys") != [list(k) for k in region.model.pair_keys]:
        problems.append("pair_keys: the record's obstacle pairs are not the workspace's")
    if problems:
        return problems
    ch = _Checker(region)
    if verdict == "fails":
        w = record.get("witness")
        if not isinstance(w, dict):
            return ["witness: a 'fails' record needs a witness"]
        try:
            msg = ""
            for A in (_Ball, _Ends):
                msg = ch.witness(A, w, kappa)
                if not msg:
                    break
        except (KeyError, TypeError, ValueError) as err:
            return [f"witness: malformed ({err})"]
        return [msg] if msg else []
    if verdict not in ("holds", "inconclusive"):
        return [f"verdict: must be holds, fails or inconclusive, got {verdict!r}"]
    near = record.get("near")
    D = 0.0
    if near is not None:
        try:
            D = float.fromhex(near["half_width"])
            coords = near["coordinates"]
        except (KeyError, TypeError, ValueError) as err:
            return [f"near: missing or malformed field ({err})"]
        if coords != COORDINATES:
            return [f"near: coordinates must be {COORDINATES!r}, got {coords!r}"]
        if not (math.isfinite(D) and D > 0):
            return ["near: half_width must be finite and > 0"]
    ch.near = D  # FAR's covered leaves must lie in NEAR (none may without a NEAR tree)
    problems += _recheck_tree(ch, record.get("tree"), region.root, "tree", verdict, kappa,
                              arith, max_failures)
    if near is not None:
        rch = _Checker(region, relative=True)
        problems += _recheck_tree(rch, near.get("tree"), near_root(region, D), "near.tree",
                                  verdict, kappa, arith, max_failures)
    return problems


def _recheck_tree(ch, tree_d, root, name, verdict, kappa, arith, max_failures) -> list[str]:
    """Re-prove one tree of the record over ``root`` (the region's, or NEAR's over (a, x))."""
    problems = []
    try:
        tree = NavigationTree.from_dict(tree_d)
        tree.leaf_ids()  # the split record is a tree (checked once, before any batch)
    except (ArgumentError, KeyError, TypeError) as err:
        return [f"{name}: {err}"]
    if tree.dim != ch.region.dim:
        return [f"{name}: dimension {tree.dim}, the workspace needs {ch.region.dim}"]
    rlo, rhi = root
    if np.any(tree.root_lo > rlo) or np.any(tree.root_hi < rhi):
        problems.append(f"{name}: the root box does not contain the region's bounding box")
    n_und = int(np.count_nonzero(tree.claims == UNDECIDED))
    if verdict == "holds" and n_und:
        problems.append(f"{name}: a 'holds' record has {n_und} undecided leaves")
    failed = []
    n_failed = 0
    for batch in tree.leaf_batches():  # the leaf boxes a batch at a time (bounded memory)
        n_failed = _recheck_batch(ch, batch, kappa, arith, failed, n_failed, max_failures)
        if max_failures is not None and n_failed >= max_failures:
            problems.append("(stopped at the first failures)")
            break
    problems += [f"{name}: {f}" for f in failed] if name != "tree" else failed
    if n_failed > len(failed):
        problems.append(f"... {n_failed} leaves in all do not re-prove")
    return problems


def _recheck_batch(ch, batch, kappa, arith, failed, n_failed, max_failures=None) -> int:
    """Re-prove the leaves of one :class:`LeafBatch` (the fast pass first when ``arith`` is
    ``"auto"``, arb for the others); appends up to MAX_LISTED failures, returns the count
    (stopping at ``max_failures``)."""
    lo, hi = batch.lo, batch.hi
    fast = (navigation_fast.prove_leaves(ch, batch, lo, hi, kappa) if arith == "auto"
            else np.zeros(len(batch.claims), dtype=bool))
    iv = im = ir = io = 0
    for i, code in enumerate(batch.claims):
        code = int(code)
        if code == OUTSIDE:
            data = batch.constraint[io]
            io += 1
        elif code == NO_CRITICAL or code in SADDLES:
            data = (batch.vectors[iv], batch.masks[im])
            iv += 1
            im += 1
        elif code == RADIAL:
            data = (batch.radial[ir], batch.masks[im])
            ir += 1
            im += 1
        elif code in (NO_CRITICAL_HC4, COVERED):
            data = None
        else:
            continue
        if fast[i]:
            continue
        if not _leaf_ok(ch, lo[i], hi[i], kappa, code, data):
            n_failed += 1
            if len(failed) < MAX_LISTED:
                failed.append(f"leaf {batch.first + i}: claim {code} does not re-prove on box "
                              f"{lo[i].tolist()} .. {hi[i].tolist()}")
            if max_failures is not None and n_failed >= max_failures:
                break
    return n_failed
