"""The checker's own regions, built from the names a certificate records.

Each region is the paper's set written again here from the SymPy model (``beta_terms``, ``J``,
the robot positions), with the relations as printed, and a root box that contains it: the
checker does not reuse the engine's region construction, so a wrong region on the engine side
cannot pass both sides. The constraints are the same SymPy Booleans as the engine's (SymPy
orders the arguments of ``And``), which the relaxed forms of a tree's Lagrange multipliers need
to number the constraint's conjuncts alike.

Names: ``E``, ``E & D(q) != {}``, ``F3(delta, epsilon)`` (reduced form),
``F' & B'[robot<i>-obstacle<o>](eps_s) - F_d`` for the quantities;
``validity:disjoint:B'[<pair>] & B'[<pair>]``, ``validity:Fd:F_d & B'[<pair>]`` and
``validity:lemma5-d-close:<i>,<j>,<o>`` for the valid-workspace assumptions.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass

import sympy as sp

from canav_verify.symbolic.spec import exact

__all__ = ["CheckRegion", "quantity_region", "required_emptiness", "validity_region"]


@dataclass(frozen=True)
class CheckRegion:
    """A root box and a SymPy constraint over named symbols."""

    name: str
    symbols: tuple
    lo: tuple
    hi: tuple
    constraint: object

    @property
    def names(self) -> tuple:
        return tuple(s.name for s in self.symbols)


def _up(v: float) -> float:
    return math.nextafter(float(v), math.inf)


def _down(v: float) -> float:
    return math.nextafter(float(v), -math.inf)


def _target(prepared):
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    return float(c[0]), float(c[1]), float(reg.radius)


def _paper_root(model, target):
    """Each q_i in [-R', R']^2 (one ulp out), x in the target disc's bounding box."""
    R = _up(float(model.spec.R))
    syms, lo, hi = tuple(model.q), [-R] * (2 * model.N), [R] * (2 * model.N)
    if target is not None:
        cx, cy, r = target
        syms = (*syms, *model.x)
        lo += [_down(cx - r), _down(cy - r)]
        hi += [_up(cx + r), _up(cy + r)]
    return syms, tuple(lo), tuple(hi)


def _in_target(model, target):
    cx, cy, r = (sp.Rational(v) for v in target)  # the exact doubles
    xx, xy = model.x
    return (xx - cx) ** 2 + (xy - cy) ** 2 <= r ** 2


def _dist(model, i, j):
    a, b = model.robot(i), model.robot(j)
    return sp.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2)


def _F_d(model, delta):
    """F_d(delta) (eq 22): 0 <= J < delta, every robot pair at least d_ij apart."""
    apart = [_dist(model, i, j) >= model.spec.d[(i, j)] for i, j in model.robot_pairs]
    return sp.And(model.J >= 0, model.J < delta, *apart)


def _paper(model, target, cond, name):
    syms, lo, hi = _paper_root(model, target)
    if target is not None:
        cond = sp.And(cond, _in_target(model, target))
    return CheckRegion(name, syms, lo, hi, cond)


_EPS_IJ = re.compile(r"F' & B'\[robot(\d+)-obstacle(\d+)\]\(eps_s\) - F_d")


def quantity_region(prepared, name: str, *, delta, epsilon, eps_s_upper=None, goal=None):
    """The region a quantity's recorded ``region`` names, or None for an unknown name.

    ``eps_s_upper`` is the recorded upper side of Lemma 5's ``eps_s`` (re-checked in arb by the
    checker): the shell of the ``eps_ij`` regions. ``goal`` is the J-level of F_d (eq 51's goal
    level, issue 17; default ``delta``).
    """
    m = prepared.model
    target = _target(prepared)
    delta, eps = exact(delta, "delta"), exact(epsilon, "epsilon")
    level = delta if goal is None else exact(goal, "goal")  # issue 17: F_d = {J < goal}
    if name == "F'":  # eq 12, x over the target region (eq 51's inf J)
        return _paper(m, target, sp.And(*(b >= 0 for b in m.beta_terms.values())), name)
    if name == "E":  # Lemma 1: every q_j in the workspace disc
        R = m.spec.R
        cond = sp.And(*(sp.sqrt(m.robot(j)[0] ** 2 + m.robot(j)[1] ** 2) <= R
                        for j in range(m.N)))
        return _paper(m, target, cond, name)
    if name == "E & D(q) != {}":  # Lemma 1: E and some pair closer than d_ij - delta
        R = m.spec.R
        in_E = [sp.sqrt(m.robot(j)[0] ** 2 + m.robot(j)[1] ** 2) <= R for j in range(m.N)]
        close = [_dist(m, i, j) <= m.spec.d[(i, j)] - delta for i, j in m.robot_pairs]
        return _paper(m, None, sp.And(sp.And(*in_E), sp.Or(*close)), name)
    if name == "F3(delta, epsilon)":  # eq 26: outside F_d, every beta'_ij >= epsilon
        cond = sp.And(sp.Not(_F_d(m, level)), *(b >= eps for b in m.beta_terms.values()))
        return _paper(m, target, cond, name)
    hit = _EPS_IJ.fullmatch(name)
    if hit is None or eps_s_upper is None or not math.isfinite(eps_s_upper):
        return None
    i, o = int(hit[1]), int(hit[2])
    if not (0 <= i < m.N and 0 <= o < m.spec.n_obstacles):
        return None
    shell = sp.Rational(repr(float(eps_s_upper)))
    b = m.beta_terms[(i, m.N + o)]
    in_F = sp.And(*(v >= 0 for v in m.beta_terms.values()))  # F' (eqs 8-9, 12)
    cond = sp.And(in_F, sp.And(b > 0, b < shell), sp.Not(_F_d(m, level)))
    return _paper(m, target, cond, name)


# ---- the valid-workspace assumptions ----------------------------------------------------------
def _key_name(model, key) -> str:
    i, j = key
    N, M = model.N, model.spec.n_obstacles
    if j < N:
        return f"robot{i}-robot{j}"
    if j < N + M:
        return f"robot{i}-obstacle{j - N}"
    return f"robot{i}-boundary"


def _shell(model, key, eps):
    b = model.beta_terms[key]
    return sp.And(b > 0, b < eps)


def _disjoint(model, P, Q, epsilon: float):
    """Two shells B'_P, B'_Q (eq 21) over q; the root box reaches every such configuration."""
    R = float(model.spec.R)
    r_max = max(float(r) for r in model.spec.robot_radii)
    o_max = max((float(o[2]) for o in model.spec.obstacles), default=0.0)
    reach = R + o_max + 3 * (2 * r_max + math.sqrt(epsilon)) + 1.0
    eps = exact(epsilon, "epsilon")
    name = f"B'[{_key_name(model, P)}] & B'[{_key_name(model, Q)}]"
    return CheckRegion(name, tuple(model.q), (-reach,) * (2 * model.N), (reach,) * (2 * model.N),
                       sp.And(_shell(model, P, eps), _shell(model, Q, eps)))


def _Fd_shell(model, key, delta: float, epsilon: float, target):
    """F_d(delta) & B'_key(eps), x in the target region; |q_i - x| <= r_s + sqrt(delta)."""
    cx, cy, rho = target
    N = model.N
    # J >= w (|q_i - x| - r_s)^2 with w = 1 (eq 14) or alpha (eq 51; issue 17)
    w = 1.0 if model.spec.receiver == "packet-dropping" else float(model.spec.alpha_value)
    reach = rho + float(model.spec.r_s) + math.sqrt(delta / w) + 1e-9
    lo = (cx - reach, cy - reach) * N + (cx - rho, cy - rho)
    hi = (cx + reach, cy + reach) * N + (cx + rho, cy + rho)
    xx, xy = model.x
    in_target = (xx - cx) ** 2 + (xy - cy) ** 2 <= rho ** 2
    far = [(model.robot(i)[0] - model.robot(j)[0]) ** 2
           + (model.robot(i)[1] - model.robot(j)[1]) ** 2 >= model.spec.d[(i, j)] ** 2
           for i, j in model.robot_pairs]
    F_d = sp.And(model.J < exact(delta, "delta"), *far)  # eq 22
    return CheckRegion(f"F_d & B'[{_key_name(model, key)}]", (*model.q, *model.x), lo, hi,
                       sp.And(F_d, _shell(model, key, exact(epsilon, "epsilon")), in_target))


def _d_close(model, i, j, o, epsilon: float):
    """Robot i in the shell of obstacle o, robot j closer than d_ij, every beta >= 0."""
    key = (i, model.N + o)
    ri, rj = model.spec.robot_radii[i], model.spec.robot_radii[j]
    pair = (min(i, j), max(i, j))
    in_F = [model.beta_terms[k] >= 0 for k in model.beta_terms]
    closer = model.beta_terms[pair] + (ri + rj) ** 2 <= model.spec.d[pair] ** 2
    n = 2 * model.N
    return CheckRegion("near obstacle & closer than d_ij", tuple(model.q), (-1e9,) * n,
                       (1e9,) * n, sp.And(_shell(model, key, exact(epsilon, "epsilon")), closer,
                                          *in_F))


def validity_region(prepared, name: str, *, delta: float, epsilon: float):
    """The region a validity proof or witness names, or None for an unknown name."""
    m = prepared.model
    if name.startswith("validity:lemma5-d-close:"):
        try:
            i, j, o = (int(v) for v in name.rsplit(":", 1)[1].split(","))
        except ValueError:
            return None
        if not (0 <= i < m.N and 0 <= j < m.N and i != j and 0 <= o < m.spec.n_obstacles):
            return None
        return _d_close(m, i, j, o, epsilon)
    if name.startswith("validity:disjoint:"):
        for P, Q in itertools.combinations(list(m.beta_terms), 2):
            r = _disjoint(m, P, Q, epsilon)
            if name == f"validity:disjoint:{r.name}":
                return r
        return None
    if name.startswith("validity:Fd:"):
        for key in (k for k in m.beta_terms if k[1] >= m.N):
            r = _Fd_shell(m, key, delta, epsilon, _target(prepared))
            if name == f"validity:Fd:{r.name}":
                return r
    return None


def required_emptiness(prepared, entry: str, *, delta: float, epsilon: float) -> list[str]:
    """The emptiness proofs a ``holds`` verdict of the validity entry ``entry`` needs, built by
    the checker from the workspace (not read from the certificate): every pair of shells for
    assumption 1 (``B'-disjoint``), every robot-obstacle/boundary shell for assumption 2
    (``F_d-B'-disjoint``); none for the entries decided in closed form."""
    m = prepared.model
    if entry == "B'-disjoint":
        return [f"validity:disjoint:{_disjoint(m, P, Q, epsilon).name}"
                for P, Q in itertools.combinations(list(m.beta_terms), 2)]
    if entry == "F_d-B'-disjoint":
        return [f"validity:Fd:{_Fd_shell(m, key, delta, epsilon, _target(prepared)).name}"
                for key in m.beta_terms if key[1] >= m.N]
    return []
