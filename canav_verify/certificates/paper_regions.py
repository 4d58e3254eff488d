"""The paper's regions as :class:`~canav_verify.bounds.region.Region` objects, exactly as printed.

The paper layer: the engine (:mod:`canav_verify.bounds`) knows generic regions only; the
conditions name their regions by :class:`~canav_verify.certificates.conditions.RegionRef` and
:func:`region_of` builds them here for the engine (the checker builds its own).

Each set is built from the model's expressions (``beta_terms``, ``J``, the robot positions) with
the printed relations, so what the engine bounds over is the paper's set and nothing nicer:

* ``E`` (Lemma 1): every ``q_j`` in the workspace disc, ``||q_j|| <= R``;
* Lemma 1's region: ``E`` with ``D(q)`` non-empty, some pair ``||q_i - q_j|| <= d_ij - delta``;
* ``F`` (eqs 8-9): every ``beta_ij >= 0``; ``F'`` (eq 12): the same for the effective workspace
  (the channel's safe-communication region ``C`` folded into virtual obstacles and ``R'``, so
  ``F' = F`` of the effective model);
* ``B'_ij(epsilon)`` (eq 21): ``0 < beta'_ij < epsilon``;
* ``F_d(delta)`` (eq 22): ``0 <= J < delta`` and ``||q_i - q_j|| >= d_ij`` for every robot pair;
* ``F0``, ``F1``, ``F2`` (eqs 23-25): unions of ``B'_ij`` over robot-obstacle, robot-robot and
  robot-boundary pairs, minus ``F_d``;
* ``F3`` (eq 26): ``F' - (F_d u F0 u F1 u F2 u dF')`` with ``dF' = {beta' = 0}``.

Sets that involve ``J`` depend on the target: they are regions over ``(q, x)`` with ``x`` in the
target-region disc ``||x - c|| <= rho`` (a ``Target``), as the lemmas' "for all x" requires.
Sets that do not involve ``x`` are over ``q`` alone unless a target is given. The root box has
each ``q_i`` in ``[-R', R']^2`` and ``x`` in the bounding box of the target disc, both rounded
one ulp outward so the box contains the exact set.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.bounds.region import Region
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.spec import exact

__all__ = [
    "Target",
    "cond_B_prime",
    "cond_E",
    "cond_F",
    "cond_F0",
    "cond_F1",
    "cond_F2",
    "cond_F3",
    "cond_F_d",
    "cond_boundary_F",
    "cond_lemma1",
    "region_B_prime",
    "region_E",
    "region_F",
    "region_F0",
    "region_F1",
    "region_F2",
    "region_F3",
    "region_F_d",
    "region_F_prime",
    "region_lemma1",
    "region_of",
    "target_of",
]


@dataclass(frozen=True)
class Target:
    """The target-region disc in the model's (centred) frame: ``||x - center|| <= radius``."""

    center: tuple
    radius: float

    def __post_init__(self):
        try:
            cx, cy = (float(v) for v in self.center)
        except (TypeError, ValueError) as err:
            raise ArgumentError(f"center: expected a pair of numbers, got {self.center!r}") from err
        r = float(self.radius)
        if not (np.isfinite(cx) and np.isfinite(cy)):
            raise ArgumentError(f"center: must be finite, got {self.center!r}")
        if not (np.isfinite(r) and r > 0):
            # a disc of radius 0 is never *certainly* satisfied by outward-rounded arithmetic
            raise ArgumentError(f"radius: must be finite and > 0, got {self.radius!r}")
        object.__setattr__(self, "center", (cx, cy))
        object.__setattr__(self, "radius", r)


def _num(value, name):
    return exact(value, name)


def _out(v: float, direction: float) -> float:
    return float(np.nextafter(float(v), direction * np.inf))


def _root(model, target: Target | None):
    R = _out(float(model.spec.R), 1.0)
    lo = [-R] * (2 * model.N)
    hi = [R] * (2 * model.N)
    syms = tuple(model.q)
    if target is not None:
        (cx, cy), r = target.center, target.radius
        lo += [_out(cx - r, -1.0), _out(cy - r, -1.0)]
        hi += [_out(cx + r, 1.0), _out(cy + r, 1.0)]
        syms = (*syms, *model.x)
    return syms, (np.array(lo), np.array(hi))


def _in_target(model, target: Target):
    (cx, cy), r = target.center, target.radius
    xx, xy = model.x
    c = (sp.Rational(cx), sp.Rational(cy), sp.Rational(r))  # the exact doubles given
    return (xx - c[0]) ** 2 + (xy - c[1]) ** 2 <= c[2] ** 2


def _region(model, target, cond, name, description, *, needs_x=False) -> Region:
    if needs_x and target is None:
        raise ArgumentError(f"target: {name} depends on x (through J); give the target region")
    syms, root = _root(model, target)
    if target is not None:
        cond = sp.And(cond, _in_target(model, target))
    return Region(syms, root, cond, name=name, description=description)


def _dist(model, i, j):
    a, b = model.robot(i), model.robot(j)
    return sp.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2)


def _pairs(model, which: str):
    N, B = model.N, model.spec.boundary_index
    keys = model.pair_keys
    if which == "obstacle":
        return tuple(k for k in keys if N <= k[1] < B)
    if which == "robot":
        return tuple(k for k in keys if k[1] < N)
    if which == "boundary":
        return tuple(k for k in keys if k[1] == B)
    return keys


# ---- conditions (SymPy Booleans) ----------------------------------------------------------
def cond_E(model):
    """``E``: every ``q_j`` in the workspace disc, ``||q_j|| <= R`` (Lemma 1)."""
    R = model.spec.R
    return sp.And(*(sp.sqrt(model.robot(j)[0] ** 2 + model.robot(j)[1] ** 2) <= R
                    for j in range(model.N)))


def cond_lemma1(model, delta):
    """``E`` and ``D(q)`` non-empty: some pair ``||q_i - q_j|| <= d_ij - delta`` (Lemma 1)."""
    delta = _num(delta, "delta")
    close = [_dist(model, i, j) <= model.spec.d[(i, j)] - delta for i, j in model.robot_pairs]
    return sp.And(cond_E(model), sp.Or(*close))


def cond_F(model):
    """``F`` (eqs 8-9): ``beta_ij >= 0`` for every pair (of the model's workspace)."""
    return sp.And(*(b >= 0 for b in model.beta_terms.values()))


def cond_boundary_F(model):
    """``dF' = beta'^-1(0)``: ``beta' = 0``, i.e. some ``beta'_ij = 0``."""
    return sp.Or(*(sp.Eq(b, 0) for b in model.beta_terms.values()))


def cond_B_prime(model, key, epsilon):
    """``B'_ij(epsilon)`` (eq 21): ``0 < beta'_ij < epsilon``."""
    if key not in model.beta_terms:
        raise ArgumentError(f"key: {key!r} is not a pair key of the model")
    eps = _num(epsilon, "epsilon")
    b = model.beta_terms[key]
    return sp.And(b > 0, b < eps)


def cond_F_d(model, delta):
    """``F_d(delta)`` (eq 22): ``0 <= J < delta`` and ``||q_i - q_j|| >= d_ij`` for robot pairs."""
    delta = _num(delta, "delta")
    J = model.J
    apart = [_dist(model, i, j) >= model.spec.d[(i, j)] for i, j in model.robot_pairs]
    return sp.And(J >= 0, J < delta, *apart)


def _union_minus_Fd(model, which, delta, epsilon):
    keys = _pairs(model, which)
    if not keys:
        return sp.false
    return sp.And(sp.Or(*(cond_B_prime(model, k, epsilon) for k in keys)),
                  sp.Not(cond_F_d(model, delta)))


def cond_F0(model, delta, epsilon):
    """``F0`` (eq 23): ``B'_ij(eps)`` over robots ``i`` and obstacles ``j``, minus ``F_d``."""
    return _union_minus_Fd(model, "obstacle", delta, epsilon)


def cond_F1(model, delta, epsilon):
    """``F1`` (eq 24): ``B'_ij(eps)`` over robot pairs, minus ``F_d``."""
    return _union_minus_Fd(model, "robot", delta, epsilon)


def cond_F2(model, delta, epsilon):
    """``F2`` (eq 25): ``B'_{i,N+M'+1}(eps)`` (robot-boundary), minus ``F_d``."""
    return _union_minus_Fd(model, "boundary", delta, epsilon)


def cond_F3(model, delta, epsilon, *, form: str = "printed"):
    """``F3`` (eq 26): ``F' - (F_d u F0 u F1 u F2 u dF')``.

    ``form="reduced"`` gives the same set as ``not F_d and beta'_ij >= epsilon for every pair``:
    outside ``F_d``, removing ``F0``, ``F1`` and ``F2`` removes every ``B'_ij(eps)`` (the three
    unions cover all pairs), and ``beta'_ij >= 0``, ``beta'_ij != 0``, ``not (0 < beta'_ij <
    eps)`` together say ``beta'_ij >= eps``. It is cheaper to evaluate and never less decisive
    on a box (tested against the printed form).
    """
    if form == "reduced":
        return sp.And(sp.Not(cond_F_d(model, delta)),
                      *(b >= _num(epsilon, "epsilon") for b in model.beta_terms.values()))
    if form != "printed":
        raise ArgumentError(f"form: must be 'printed' or 'reduced', got {form!r}")
    removed = sp.Or(cond_F_d(model, delta), cond_F0(model, delta, epsilon),
                    cond_F1(model, delta, epsilon), cond_F2(model, delta, epsilon),
                    cond_boundary_F(model))
    return sp.And(cond_F(model), sp.Not(removed))


# ---- regions --------------------------------------------------------------------------------
def region_E(model, *, target: Target | None = None) -> Region:
    """``E`` of Lemma 1 (over ``q``, or ``(q, x)`` with a target)."""
    return _region(model, target, cond_E(model), "E", "Lemma 1: every q_j in the workspace disc")


def region_lemma1(model, delta, *, target: Target | None = None) -> Region:
    """Lemma 1's region: ``E`` with ``D(q)`` non-empty (eq 18's inf is over it)."""
    return _region(model, target, cond_lemma1(model, delta), "E & D(q) != {}",
                   f"Lemma 1: q in E, some pair with ||q_i - q_j|| <= d_ij - delta "
                   f"(delta = {_num(delta, 'delta')})")


def region_F(model, *, target: Target | None = None, name: str = "F") -> Region:
    """``F`` (eqs 8-9) of the model's workspace."""
    return _region(model, target, cond_F(model), name, "eqs 8-9: beta_ij >= 0 for every pair")


def region_F_prime(model, *, target: Target | None = None) -> Region:
    """``F'`` (eq 12) = ``F`` of the effective workspace (pass the effective model)."""
    return _region(model, target, cond_F(model), "F'",
                   "eq 12: beta'_ij >= 0 for every pair of the effective workspace "
                   "(real and virtual obstacles, R')")


def region_B_prime(model, key, epsilon, *, target: Target | None = None) -> Region:
    """``B'_ij(epsilon)`` (eq 21) for the pair ``key``."""
    return _region(model, target, cond_B_prime(model, key, epsilon), f"B'_{key}(epsilon)",
                   f"eq 21: 0 < beta'_{key} < epsilon (epsilon = {_num(epsilon, 'epsilon')})")


def region_F_d(model, delta, target: Target) -> Region:
    """``F_d(delta)`` (eq 22), ``x`` over the target region."""
    return _region(model, target, cond_F_d(model, delta), "F_d(delta)",
                   f"eq 22: 0 <= J < delta, ||q_i - q_j|| >= d_ij (delta = "
                   f"{_num(delta, 'delta')}), x in the target region", needs_x=True)


def region_F0(model, delta, epsilon, target: Target) -> Region:
    """``F0(delta, epsilon)`` (eq 23)."""
    return _region(model, target, cond_F0(model, delta, epsilon), "F0(delta, epsilon)",
                   "eq 23: robot-obstacle B'_ij(epsilon) minus F_d(delta), x in the target "
                   "region", needs_x=True)


def region_F1(model, delta, epsilon, target: Target) -> Region:
    """``F1(delta, epsilon)`` (eq 24)."""
    return _region(model, target, cond_F1(model, delta, epsilon), "F1(delta, epsilon)",
                   "eq 24: robot-robot B'_ij(epsilon) minus F_d(delta), x in the target region",
                   needs_x=True)


def region_F2(model, delta, epsilon, target: Target) -> Region:
    """``F2(delta, epsilon)`` (eq 25)."""
    return _region(model, target, cond_F2(model, delta, epsilon), "F2(delta, epsilon)",
                   "eq 25: robot-boundary B'_ij(epsilon) minus F_d(delta), x in the target "
                   "region", needs_x=True)


def region_F3(model, delta, epsilon, target: Target, *, form: str = "printed") -> Region:
    """``F3(delta, epsilon)`` (eq 26), ``x`` over the target region.

    ``form="printed"`` composes the printed sets literally; ``"reduced"`` is the same set
    written as ``not F_d and every beta'_ij >= epsilon`` (see :func:`cond_F3`).
    """
    return _region(model, target, cond_F3(model, delta, epsilon, form=form),
                   "F3(delta, epsilon)",
                   "eq 26: F' minus (F_d u F0 u F1 u F2 u dF'), x in the target region",
                   needs_x=True)


# ---- the regions the conditions name (RegionRef.name) ----------------------------------------
_EPS_IJ = re.compile(r"F' & B'\[robot(\d+)-obstacle(\d+)\]\(eps_s\) - F_d")


def target_of(prepared) -> Target:
    """The target-region disc of a prepared workspace, in the model's frame."""
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    return Target((float(c[0]), float(c[1])), float(reg.radius))


def region_of(prepared, ref, *, delta, epsilon, eps_s_upper=None, goal=None) -> Region:
    """The region a condition's quantity is bounded over, from its ``RegionRef`` name.

    Parameters
    ----------
    prepared : canav_verify.pipeline.Prepared
    ref : RegionRef or str
    delta, epsilon : exact numbers
        The regions' parameters (eqs 21-26).
    eps_s_upper : float, optional
        The upper end of Lemma 5's ``eps_s`` bracket (the shell of the ``eps_ij`` regions).
    goal : float, optional
        The J-level of F_d (eq 22's ``delta``); eq 51's goal level (issue 17,
        ``conditions.noise_goal.goal_level``). Lemma 1's ``D(q)`` keeps ``delta``.
    """
    name = getattr(ref, "name", ref)
    m = prepared.model
    target = target_of(prepared)
    level = delta if goal is None else exact(goal, "goal")  # issue 17: F_d = {J < goal}
    if name == "F'":  # eq 12, x over the target region (eq 51's inf J)
        return region_F_prime(m, target=target)
    if name == "E":  # E (Lemma 1: every q_j in the workspace disc), x over the target region
        return region_E(m, target=target)
    if name == "E & D(q) != {}":  # Lemma 1, over q only (h does not depend on x)
        return region_lemma1(m, delta)
    if name == "F3(delta, epsilon)":
        # the reduced form: outside F_d every B'_ij(eps) is removed, so on F3 every
        # beta'_ij >= eps, and F_d (eq 22) itself is removed
        return region_F3(m, level, epsilon, target, form="reduced")
    hit = _EPS_IJ.fullmatch(name)
    if hit is None:
        raise ArgumentError(f"ref: no paper region is named {name!r}")
    if eps_s_upper is None:
        raise ArgumentError(f"eps_s_upper: needed for {name!r}")
    i, o = int(hit[1]), int(hit[2])
    if not (0 <= i < m.N and 0 <= o < m.spec.n_obstacles):
        raise ArgumentError(f"ref: {name!r} names a robot or obstacle the model does not have")
    eps = sp.Rational(repr(float(eps_s_upper)))
    cond = sp.And(cond_F(m), cond_B_prime(m, (i, m.N + o), eps), sp.Not(cond_F_d(m, level)))
    return _region(m, target, cond, name, "Lemma 5: B'_ij(eps_s) - F_d(delta) within F', x in "
                   "the target region", needs_x=True)
