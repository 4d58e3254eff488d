"""The NF search near the target in relative coordinates: boxes over ``(a, x)``, ``a_j = q_j - x``.

J depends on the robots through ``q_j - x`` (the sensing terms, eq 14) and ``q_i - q_k = a_i - a_k``
(the pair terms) only; x enters elsewhere only through the obstacle and R' shells ``beta'_k(q)``.
On a box over ``(q, x)`` J therefore sees the box of ``q_j - x``, as wide as q's side plus x's:
on paper-fig3's open boxes (sides 0.64 m in q, 1 m in x, one robot 0.4-5 m from x) the enclosures
of every claim were too wide to close any of 2,000 of them, while the same claims closed 1,463 of
them with x's side shrunk to a point (round 8). A box over ``(a, x)`` gives J exactly its box of
a, and x's side only reaches the shells, which are far from the target there.

So the search is split in two trees (:func:`canav_verify.navigation.prover.prove_navigation`):

* FAR, over ``(q, x)`` as before, whose boxes lying certainly in ``NEAR = {(q, x): |q_j - x|_c <= D
  for every robot j and coordinate c}`` are closed by the leaf claim ``covered`` (code 10,
  :func:`covered`);
* NEAR, over ``(a, x)`` with root ``[-D, D]^(2N)`` times x's side of the region's root box: every
  claim is the same, with every expression of the model compiled at ``q = a + x``
  (:func:`shifted`; the q-derivatives of the pieces are unchanged by the substitution, so the field,
  the curvature and the critical equations are psi's at the point ``(a + x, x)``).

Every point ``(q, x)`` of the region lies in a FAR leaf; when that leaf is ``covered``, ``(q - x, x)``
lies in NEAR's root, hence in a NEAR leaf. A claim whose enclosure uses the box's coordinates as
such, the mean-value forms (claim (b)'s on interior boxes, ``saddle_centred``), differentiates in x
at fixed q: it is not offered in NEAR, and the checker refuses it there.

Symbolic and float helpers only (no bound engine): shared by the prover and the checker; the
prover's evaluators over ``(a, x)`` are :mod:`.relative_evaluators`.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.navigation.critical_hc4 import unit_args_clear
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["COORDINATES", "args_clear", "covered", "is_relative", "near_half_width", "near_root",
           "relative_args_clear", "relative_unit_arguments", "robot_offsets", "shift_all",
           "shifted"]

COORDINATES = "relative: a_j = q_j - x, then x"
# NEAR's half-width D = r_s + PAIR_SHARE d (round 8). paper-fig3 (r_s = 5, d = 8), 2 workers,
# 220 s, loaded machine: D = 9 left FAR open (the cone family is then in FAR); D = 11 closed FAR
# in about 1.05 M boxes and left 4e-7 of the root undecided after 2.44 M boxes in all; D = 14
# closed FAR in 913k and NEAR in 2.61 M more (1 worker). ref-two-robots-certified (r_s = 3,
# d = 4) holds in 110,702 boxes at D = 5, 100,402 at 6, 101,308 at 8 (186,931 in one tree).
PAIR_SHARE = 0.75


def shifted(model):
    """The substitution ``q_j -> q_j + x`` (``xreplace`` map): an expression of ``(q, x)`` becomes
    one of ``(a, x)`` in the same symbols, the first 2N now standing for ``a_j = q_j - x``."""
    return {model.q[2 * j + c]: model.q[2 * j + c] + model.x[c]
            for j in range(model.N) for c in range(2)}


def shift_all(model, exprs) -> list:
    """Each expression of ``exprs`` at ``q = a + x`` (:func:`shifted`)."""
    sub = shifted(model)
    return [sp.sympify(e).xreplace(sub) for e in exprs]


def near_half_width(model) -> float:
    """D for the NEAR box: ``r_s + PAIR_SHARE d`` (d the largest pair range, N >= 2); 0 (no
    split) for one robot, whose J has no pair term (the split then only adds work: paper-fig2
    holds in 2,661 boxes over (q, x), 6,149 over (a, x))."""
    if model.N < 2:
        return 0.0
    s = model.spec
    return float(s.r_s) + PAIR_SHARE * max((float(v) for v in s.d.values()), default=0.0)


def near_root(region, half_width: float) -> tuple[np.ndarray, np.ndarray]:
    """NEAR's root: ``[-D, D]`` for every coordinate of a, x's sides of the region's root."""
    D = float(half_width)
    if not (np.isfinite(D) and D > 0):
        raise ArgumentError(f"half_width: must be finite and > 0, got {half_width!r}")
    lo, hi = (np.array(r, dtype=np.float64) for r in region.root)
    q = region.model.dim
    lo[:q], hi[:q] = -D, D
    return lo, hi


def covered(lo, hi, n_q: int, half_width: float) -> np.ndarray:
    """Per (q, x) box (rows): ``-D <= q_j,c - x_c <= D`` certainly on the box, for every robot j and
    coordinate c (each difference of the ends rounded to nearest, then moved one ulp outward)."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    D = float(half_width)
    ok = np.full(lo.shape[0], D > 0)
    with np.errstate(invalid="ignore"):
        for c in range(n_q):
            m = n_q + c % 2
            down = np.nextafter(lo[:, c] - hi[:, m], -np.inf)
            up = np.nextafter(hi[:, c] - lo[:, m], np.inf)
            ok &= (down >= -D) & (up <= D)
    return ok


def is_relative(ev) -> bool:
    """Whether the evaluators ``ev`` read boxes over ``(a, x)``."""
    return bool(getattr(ev, "relative", False))


def robot_offsets(ev, lo, hi, j: int) -> tuple[np.ndarray, np.ndarray]:
    """The box of ``a_j = q_j - x`` per box (floats: a filter for where claims are tried)."""
    q = lo.shape[1] - 2
    if is_relative(ev):
        return lo[:, 2 * j:2 * j + 2] + 0.0, hi[:, 2 * j:2 * j + 2] + 0.0
    return lo[:, 2 * j:2 * j + 2] - hi[:, q:q + 2], hi[:, 2 * j:2 * j + 2] - lo[:, q:q + 2]


def relative_unit_arguments(region) -> tuple | None:
    """:func:`.critical_hc4.unit_arguments` at ``q = a + x``: per unit-vector argument of J's
    gradient, its coordinates as ``(i, k)`` (``z_i - z_k``) or ``(i, None)`` (``z_i``); None when
    some argument is of another form."""
    syms = list(region.symbols[:-1])
    out = set()
    for g in shift_all(region.model, region.model.grad_q_J_engine):
        for u in g.atoms(UnitX, UnitY):
            pair = []
            for a in u.args:
                a = sp.expand(a)
                if a in syms:
                    pair.append((syms.index(a), None))
                    continue
                terms = sp.Add.make_args(a)
                pos = [t for t in terms if t in syms]
                neg = [-t for t in terms if -t in syms]
                if len(terms) != 2 or len(pos) != 1 or len(neg) != 1:
                    return None
                pair.append((syms.index(pos[0]), syms.index(neg[0])))
            out.add(tuple(pair))
    return tuple(sorted(out, key=str))


def args_clear(ev, lo, hi) -> np.ndarray:
    """Per box: every unit-vector argument of J's gradient has a coordinate whose box excludes 0
    (exact comparisons of the ends): :func:`.critical_hc4.unit_args_clear`, or its twin over
    ``(a, x)`` for relative evaluators (the claim no_critical_hc4 is offered only there)."""
    region = ev.region
    if not is_relative(ev):
        return unit_args_clear(lo, hi, region)
    return relative_args_clear(lo, hi, region)


def relative_args_clear(lo, hi, region) -> np.ndarray:
    """:func:`args_clear` for boxes over ``(a, x)`` (all False when an argument has another
    form)."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    args = relative_unit_arguments(region)
    ok = np.full(lo.shape[0], args is not None)
    for vec in args or ():
        clear = np.zeros(lo.shape[0], dtype=bool)
        for i, k in vec:
            if k is None:
                clear |= (lo[:, i] > 0) | (hi[:, i] < 0)
            else:
                clear |= (lo[:, i] > hi[:, k]) | (hi[:, i] < lo[:, k])
        ok &= clear
    return ok
