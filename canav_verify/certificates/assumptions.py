"""The "valid workspace" assumptions (Section III-A) and Lemma 5's workspace assumptions.

Each assumption is decided as printed, by a sound method: an exact closed form (mpmath
intervals), an emptiness proof of the branch-and-bound engine (with its replayable tree), or a
witness configuration that the interval evaluator confirms lies in the set that should be empty.

As printed, assumption 1 asks the sets ``B'_ij(eps) = {q | 0 < beta'_ij(q) < eps}`` (eq 21) to be
pairwise disjoint. Two of these sets that involve different robots constrain different
coordinates, so they intersect whenever each is non-empty: for ``N >= 2`` the assumption cannot
hold for any ``eps > 0`` (two robots can be near the boundary at the same time). The paper reads
it as "the probability of more than one simultaneous collision is negligible"; canav-verify
reports the printed statement's verdict with its witness and says so in a finding.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import sympy as sp
from mpmath import iv

from canav_verify.bounds.engine import prove_empty
from canav_verify.bounds.region import Region
from canav_verify.certificates.formulas import _workprec, down, enclose, up
from canav_verify.certificates.verdicts import FAILS, HOLDS, INCONCLUSIVE, combine
from canav_verify.symbolic.spec import exact

__all__ = ["ValidityResult", "check_validity", "emptiness_regions", "witness_region"]


@dataclass(frozen=True)
class ValidityResult:
    """The decided assumptions.

    Attributes
    ----------
    entries : dict
        Name -> dict with ``statement``, ``verdict``, ``method``, ``detail``, ``witness``
        (model-frame point as a mapping over the region's symbols, or None) and
        ``witness_region`` (the name :func:`witness_region` rebuilds the witness's region from).
    proofs : dict
        Name -> proof tree (``ProofTree``) of each emptiness proof.
    verdict : str
        Conjunction of the entries' verdicts.
    """

    entries: dict
    proofs: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return combine(e["verdict"] for e in self.entries.values())


def _key_name(model, key) -> str:
    i, j = key
    N, M = model.N, model.spec.n_obstacles
    if j < N:
        return f"robot{i}-robot{j}"
    if j < N + M:
        return f"robot{i}-obstacle{j - N}"
    return f"robot{i}-boundary"


def _robots_of(model, key) -> set:
    i, j = key
    return {i, j} if j < model.N else {i}


def _point_in_shell(model, key, q: np.ndarray, eps: float, direction: float) -> None:
    """Place the robots of ``key`` so that ``beta'_key = eps / 2`` (in place, model frame)."""
    i, j = key
    N, M = model.N, model.spec.n_obstacles
    ri = float(model.spec.robot_radii[i])
    e = np.array([math.cos(direction), math.sin(direction)])
    if j < N:
        rj = float(model.spec.robot_radii[j])
        q[2 * j : 2 * j + 2] = q[2 * i : 2 * i + 2] + math.sqrt((ri + rj) ** 2 + eps / 2) * e
    elif j < N + M:
        cx, cy, ro = (float(v) for v in model.spec.obstacles[j - N])
        q[2 * i : 2 * i + 2] = np.array([cx, cy]) + math.sqrt((ri + ro) ** 2 + eps / 2) * e
    else:
        R = float(model.spec.R)
        q[2 * i : 2 * i + 2] = math.sqrt((R - ri) ** 2 - eps / 2) * e


def _shell(model, key, eps):
    b = model.beta_terms[key]
    return sp.And(b > 0, b < eps)


def _q_root(model, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """A box that contains every configuration of two overlapping shells (see module doc)."""
    R = float(model.spec.R)
    r_max = max(float(r) for r in model.spec.robot_radii)
    o_max = max((float(o[2]) for o in model.spec.obstacles), default=0.0)
    reach = R + o_max + 3 * (2 * r_max + math.sqrt(eps)) + 1.0
    lo = np.full(2 * model.N, -reach)
    return lo, -lo


def _shared_pairs(model):
    keys = list(model.beta_terms)
    return [(P, Q) for P, Q in itertools.combinations(keys, 2)
            if _robots_of(model, P) & _robots_of(model, Q)]


def _disjoint_region(model, P, Q, eps_sym, eps: float, region_cls):
    name = f"B'[{_key_name(model, P)}] & B'[{_key_name(model, Q)}]"
    return region_cls(model.q, _q_root(model, eps),
                      sp.And(_shell(model, P, eps_sym), _shell(model, Q, eps_sym)), name=name)


def _Fd_region(model, key, delta_sym, eps_sym, delta: float, target, region_cls):
    cx, cy, rho = target
    N = model.N
    # J >= w (|q_i - x| - r_s)^2 with w = 1 (eq 14) or alpha (eq 51; issue 17)
    w = 1.0 if model.spec.receiver == "packet-dropping" else float(model.spec.alpha_value)
    reach = rho + float(model.spec.r_s) + math.sqrt(delta / w) + 1e-9
    lo = np.concatenate([np.tile([cx - reach, cy - reach], N), [cx - rho, cy - rho]])
    hi = np.concatenate([np.tile([cx + reach, cy + reach], N), [cx + rho, cy + rho]])
    xx, xy = model.x
    in_target = (xx - cx) ** 2 + (xy - cy) ** 2 <= rho**2
    pair_far = []
    for i, j in model.robot_pairs:
        a, b = model.robot(i), model.robot(j)
        pair_far.append((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 >= model.spec.d[(i, j)] ** 2)
    F_d = sp.And(model.J < delta_sym, *pair_far)  # eq 22
    return region_cls((*model.q, *model.x), (lo, hi),
                      sp.And(F_d, _shell(model, key, eps_sym), in_target),
                      name=f"F_d & B'[{_key_name(model, key)}]")


def emptiness_regions(prepared, *, delta: float, epsilon: float) -> dict:
    """Every region that :func:`check_validity` tries to prove empty, by proof name.

    The checker rebuilds them from here to replay the emptiness trees.
    """
    model = prepared.model
    eps_sym, delta_sym = exact(epsilon, "epsilon"), exact(delta, "delta")
    out = {}
    for P, Q in _shared_pairs(model):
        r = _disjoint_region(model, P, Q, eps_sym, epsilon, Region)
        out[f"validity:disjoint:{r.name}"] = r
    target = _target(prepared)
    for key in (k for k in model.beta_terms if k[1] >= model.N):
        r = _Fd_region(model, key, delta_sym, eps_sym, delta, target, Region)
        out[f"validity:Fd:{r.name}"] = r
    return out


def _target(prepared):
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    return (float(c[0]), float(c[1]), float(reg.radius))


def _assumption1(model, eps_sym, eps: float, budget_s: float, seed: int, region_cls, regions):
    """B'_ij(eps) pairwise disjoint (eq 21, assumption 1)."""
    keys = list(model.beta_terms)
    witnesses, proved, undecided, proofs = [], [], [], {}
    # Shells that involve different robots intersect: build the witness directly.
    unshared = []
    for P, Q in itertools.combinations(keys, 2):
        if _robots_of(model, P) & _robots_of(model, Q):
            continue
        unshared.append((P, Q))
        q = np.zeros(2 * model.N)
        for k, key in enumerate((P, Q)):
            _point_in_shell(model, key, q, eps, direction=0.3 + 2.1 * k)
        region = _disjoint_region(model, P, Q, eps_sym, eps, region_cls)
        if bool(region.feasible(q[None, :])[0]):
            witnesses.append((P, Q, dict(zip(region.names, q, strict=True)),
                              f"validity:disjoint:{region.name}"))
            break
    if not witnesses:  # no witness built and no proof tried: those pairs stay undecided
        undecided += [_disjoint_region(model, P, Q, eps_sym, eps, region_cls).name
                      for P, Q in unshared]
    shared = _shared_pairs(model)
    per = budget_s / max(len(shared), 1)
    for P, Q in shared:
        region = regions[f"validity:disjoint:{_disjoint_region(model, P, Q, eps_sym, eps, region_cls).name}"]
        res = prove_empty(region, budget_s=per, seed=seed)
        if res.empty is True:
            proved.append(region.name)
            proofs[f"validity:disjoint:{region.name}"] = (res, region)
        elif res.empty is False:
            witnesses.append((P, Q, dict(res.witness), f"validity:disjoint:{region.name}"))
        else:
            undecided.append(region.name)
    where = None
    if witnesses:
        P, Q, q, where = witnesses[0]
        verdict = FAILS
        detail = (f"B'[{_key_name(model, P)}] and B'[{_key_name(model, Q)}] intersect (witness); "
                  f"{len(proved)} pair(s) of shells proved disjoint, {len(undecided)} undecided")
        witness = q
    else:
        verdict = HOLDS if not undecided else INCONCLUSIVE
        detail = f"{len(proved)} pair(s) of shells proved disjoint, {len(undecided)} undecided"
        witness = None
    entry = {
        "statement": "the sets B'_ij(eps) of eq 21 are pairwise disjoint for "
                     "1 <= i < j <= N + M' + 1 (valid workspace, assumption 1)",
        "verdict": verdict, "method": "witness + interval branch and bound (emptiness)",
        "detail": detail, "witness": witness, "witness_region": where,
    }
    return entry, proofs


def _assumption2(model, budget_s, seed, regions):
    """F_d(delta) disjoint from B'_ij(eps) for robot-obstacle and robot-boundary pairs."""
    names = [n for n in regions if n.startswith("validity:Fd:")]
    proofs, witnesses, undecided, proved = {}, [], [], []
    per = budget_s / max(len(names), 1)
    for name in names:
        region = regions[name]
        res = prove_empty(region, budget_s=per, seed=seed)
        if res.empty is True:
            proved.append(name)
            proofs[name] = (res, region)
        elif res.empty is False:
            witnesses.append((dict(res.witness), name))
        else:
            undecided.append(name)
    verdict = FAILS if witnesses else HOLDS if not undecided else INCONCLUSIVE
    entry = {
        "statement": "F_d(delta) and B'_ij(eps) are disjoint for 1 <= i <= N, "
                     "N + 1 <= j <= N + M' + 1, for every x in the target region "
                     "(valid workspace, assumption 2)",
        "verdict": verdict, "method": "interval branch and bound (emptiness)",
        "detail": f"{len(proved)} proved empty, {len(witnesses)} with a witness, "
                  f"{len(undecided)} undecided (root box: |q_i - x| <= r_s + sqrt(delta), "
                  "implied by J < delta)",
        "witness": witnesses[0][0] if witnesses else None,
        "witness_region": witnesses[0][1] if witnesses else None,
    }
    return entry, proofs


def check_validity(prepared, *, delta: float, epsilon: float, budget_s: float, seed: int = 0):
    """Decide every valid-workspace assumption for a prepared workspace.

    Parameters
    ----------
    prepared : canav_verify.pipeline.Prepared
    delta, epsilon : float
        The regions' parameters (eqs 21-22).
    budget_s : float
        Time for all emptiness proofs together.
    seed : int
    """
    model = prepared.model
    spec = model.spec
    eps_sym = exact(epsilon, "epsilon")
    target = _target(prepared)
    regions = emptiness_regions(prepared, delta=delta, epsilon=epsilon)
    entries, proofs = {}, {}

    R = float(spec.R)
    r_s = float(spec.r_s)
    entries["r_s<R'"] = {
        "statement": "r_s < R' (feasible problem, Lemma 1)",
        "verdict": HOLDS if r_s < R else FAILS, "method": "exact",
        "detail": f"r_s = {r_s:g}, R' = {R:g}", "witness": None,
    }
    bad = [k for k in model.robot_pairs
           if not (spec.robot_radii[k[0]] + spec.robot_radii[k[1]] < spec.d[k] < 2 * spec.r_s)]
    entries["d_ij-range"] = {
        "statement": "r_i + r_j < d_ij < 2 r_s for every robot pair (eq 15)",
        "verdict": FAILS if bad else HOLDS, "method": "exact",
        "detail": f"violated for {bad}" if bad else f"{len(model.robot_pairs)} pair(s)",
        "witness": None,
    }
    obstacles = [(float(o[0]), float(o[1]), float(o[2])) for o in spec.obstacles]
    # Lemma 5: ||q_j - x|| > r_s + max_i (r_i + r_j) for every obstacle j and every x.
    slack = None
    if obstacles:
        with _workprec():
            vals = []
            for ox, oy, ro in obstacles:
                d = iv.sqrt((enclose(ox) - target[0]) ** 2 + (enclose(oy) - target[1]) ** 2)
                r_max = max(Fraction(int(r.p), int(r.q)) for r in spec.robot_radii)
                vals.append(d - target[2] - (enclose(r_s) + enclose(r_max) + ro))
            slack = (min(down(v) for v in vals), min(up(v) for v in vals))
        v5 = HOLDS if slack[0] > 0 else FAILS if slack[1] <= 0 else INCONCLUSIVE
        detail5 = f"smallest slack in [{slack[0]:.6g}, {slack[1]:.6g}] m"
    else:
        v5, detail5 = HOLDS, "no obstacles: vacuous"
    entries["lemma5-target-distance"] = {
        "statement": "||q_j - x|| > r_s + max_i (r_i + r_j) for every obstacle j (real and "
                     "virtual) and every x in the target region (Lemma 5)",
        "verdict": v5, "method": "exact (interval closed form)", "detail": detail5,
        "witness": None,
    }
    entries["point-target"] = _point_target(obstacles, target)
    e1, p1 = _assumption1(model, eps_sym, epsilon, budget_s * 0.5, seed, Region, regions)
    entries["B'-disjoint"] = e1
    proofs.update(p1)
    e2, p2 = _assumption2(model, budget_s * 0.5, seed, regions)
    entries["F_d-B'-disjoint"] = e2
    proofs.update(p2)
    if model.N >= 2 and obstacles:
        entries["lemma5-d-close"] = _lemma5_d_close(model, eps_sym, epsilon, Region)
    return ValidityResult(entries, proofs)


def _point_target(obstacles, target) -> dict:
    cx, cy, rho = target
    gaps = [math.hypot(ox - cx, oy - cy) - rho - ro for ox, oy, ro in obstacles]
    ok = all(g > 1e-9 * max(1.0, abs(cx) + abs(cy)) for g in gaps)
    return {
        "statement": "the point target cannot collide: the target region is disjoint from every "
                     "obstacle (real and virtual) (valid workspace, assumption 3; the paper "
                     "calls the probability of a collision with the target negligible)",
        "verdict": HOLDS if ok else FAILS, "method": "exact (closed form, with a 1e-9 margin)",
        "detail": f"smallest gap {min(gaps):.6g} m" if gaps else "no obstacles",
        "witness": None,
    }


def _lemma5_d_close(model, eps_sym, eps: float, region_cls) -> dict:
    """Lemma 5: "if the i-th robot is near one of the obstacles, then ||q_i - q_j|| > d_ij"."""
    N, M = model.N, model.spec.n_obstacles
    for i, j in itertools.permutations(range(N), 2):
        for o in range(M):
            cx, cy, ro = (float(v) for v in model.spec.obstacles[o])
            ri, rj = float(model.spec.robot_radii[i]), float(model.spec.robot_radii[j])
            dij = float(model.spec.d[(min(i, j), max(i, j))])
            region = _lemma5_region(model, i, j, o, eps_sym, region_cls)
            others = [k for k in range(N) if k not in (i, j)]
            for ang in np.linspace(0, 2 * np.pi, 16, endpoint=False):
                # robot i in the shell of obstacle o, robot j beside it (tangentially) closer
                # than d_ij, the other robots further along the same tangent
                q = np.zeros(2 * N)
                e = np.array([math.cos(ang), math.sin(ang)])
                q[2 * i: 2 * i + 2] = np.array([cx, cy]) + math.sqrt((ri + ro) ** 2 + eps / 2) * e
                t = np.array([-e[1], e[0]])
                q[2 * j: 2 * j + 2] = q[2 * i: 2 * i + 2] + (ri + rj + dij) / 2 * t
                for n, k in enumerate(others):
                    q[2 * k: 2 * k + 2] = q[2 * i: 2 * i + 2] + (n + 2) * (dij + 2 * ri + 2) * t
                if bool(region.feasible(q[None, :])[0]):
                    return {
                        "statement": "if robot i is near an obstacle (in B'_ij(eps)) then "
                                     "||q_i - q_j|| > d_ij for every other robot j (Lemma 5)",
                        "verdict": FAILS, "method": "witness (interval-checked) in F'",
                        "detail": f"robot{i} in B'[robot{i}-obstacle{o}] with robot{j} at "
                                  f"{(ri + rj + dij) / 2:g} < d_ij = {dij:g}, no collision",
                        "witness": dict(zip(region.names, q, strict=True)),
                        "witness_region": f"validity:lemma5-d-close:{i},{j},{o}",
                    }
    return {
        "statement": "if robot i is near an obstacle (in B'_ij(eps)) then ||q_i - q_j|| > d_ij "
                     "for every other robot j (Lemma 5)",
        "verdict": INCONCLUSIVE, "method": "witness search",
        "detail": "no witness found by the construction; no emptiness proof attempted",
        "witness": None,
    }


def _lemma5_region(model, i: int, j: int, o: int, eps_sym, region_cls):
    """Robot i in the shell of obstacle o, robot j closer than d_ij, every beta >= 0."""
    N = model.N
    key = (i, N + o)
    ri, rj = model.spec.robot_radii[i], model.spec.robot_radii[j]
    pair = (min(i, j), max(i, j))
    in_F = [model.beta_terms[k] >= 0 for k in model.beta_terms]
    closer = model.beta_terms[pair] + (ri + rj) ** 2 <= model.spec.d[pair] ** 2
    lo = np.full(2 * N, -1e9)
    return region_cls(model.q, (lo, -lo), sp.And(_shell(model, key, eps_sym), closer, *in_F),
                      name="near obstacle & closer than d_ij")


def witness_region(prepared, name: str, *, delta: float, epsilon: float):
    """The region a validity witness must lie in, rebuilt from its recorded name (or None).

    The names are the ``witness_region`` of the entries: ``validity:disjoint:<shells>``,
    ``validity:Fd:<shell>`` and ``validity:lemma5-d-close:i,j,o``.
    """
    model = prepared.model
    eps_sym = exact(epsilon, "epsilon")
    if name.startswith("validity:lemma5-d-close:"):
        try:
            i, j, o = (int(v) for v in name.rsplit(":", 1)[1].split(","))
        except ValueError:
            return None
        N, M = model.N, model.spec.n_obstacles
        if not (0 <= i < N and 0 <= j < N and i != j and 0 <= o < M):
            return None
        return _lemma5_region(model, i, j, o, eps_sym, Region)
    if name.startswith("validity:disjoint:"):
        for P, Q in itertools.combinations(list(model.beta_terms), 2):
            r = _disjoint_region(model, P, Q, eps_sym, epsilon, Region)
            if name == f"validity:disjoint:{r.name}":
                return r
        return None
    return emptiness_regions(prepared, delta=delta, epsilon=epsilon).get(name)
