"""Initial conditions: uniform over the free space, and adversarial ones near collisions.

Every candidate is accepted only if all generated ``beta'_ij`` are positive (it lies in the
interior of F, eqs 8-13). Adversarial starts put a robot inside a narrow set
``B'_ij(epsilon) = {0 < beta'_ij < epsilon}`` (eq 21): next to an obstacle (half of them on the
far side of the obstacle from the target, where spurious minima of navigation functions sit),
next to another robot, or next to the workspace boundary. The clearance is drawn so that
``beta'_ij < epsilon``: for a pair at centre distance ``n`` with ``s = r_i + r_j``,
``beta' = n^2 - s^2 < epsilon`` iff the clearance ``n - s < sqrt(s^2 + epsilon) - s``.
"""

from __future__ import annotations

import math

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.simulate.metrics import MetricAccumulator

__all__ = ["sample_starts", "start_regions"]

_KINDS = ("uniform", "adversarial", "mixed")


def _uniform_disc(rng, n, radius):
    r = radius * np.sqrt(rng.uniform(size=n))
    a = rng.uniform(0, 2 * math.pi, size=n)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)


def _geometry(system):
    eff = system.prepared.effective
    c = np.asarray(eff.center, dtype=float)
    obst = np.array([[o.center[0] - c[0], o.center[1] - c[1], o.radius]
                     for o in eff.obstacles], dtype=float).reshape(-1, 3)
    radii = np.array([r.radius for r in system.workspace.robots], dtype=float)
    return float(eff.radius), obst, radii


def _inside(system, q, x):
    beta = system.aux(q, np.broadcast_to(x, (q.shape[0], 2)))["beta_terms"]
    return np.all(beta > 0, axis=1)


def _fill_uniform(system, rng, q, rows, x, max_rounds=200):
    """Draw every robot of ``q[rows]`` uniformly in its disc until the configuration is in F."""
    R, _, radii = _geometry(system)
    todo = np.asarray(rows)
    for _ in range(max_rounds):
        if todo.size == 0:
            return
        for i in range(radii.size):
            q[todo, 2 * i:2 * i + 2] = _uniform_disc(rng, todo.size, R - radii[i])
        todo = todo[~_inside(system, q[todo], x)]
    raise ArgumentError("starts: could not sample configurations in the free space "
                        "(is the free space almost empty?)")


def sample_starts(system, n: int, *, rng, kind: str = "uniform", epsilon: float | None = None,
                  x=None):
    """Sample ``n`` initial configurations in the interior of F (model frame).

    Parameters
    ----------
    system : System
    n : int
    rng : numpy.random.Generator
    kind : {"uniform", "adversarial", "mixed"}
        ``"mixed"``: half uniform, half adversarial.
    epsilon : float, optional
        Width of the narrow sets of eq 21 (default ``certification.epsilon``).
    x : array_like (2,), optional
        Target position used to aim "behind obstacle" starts (model frame; default the target's
        start).

    Returns
    -------
    q : ndarray (n, 2N)
    labels : list of str
        How each start was drawn.
    """
    if kind not in _KINDS:
        raise ArgumentError(f"kind: must be one of {_KINDS}, got {kind!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ArgumentError(f"n: must be an integer >= 0, got {n!r}")
    ws = system.workspace
    eps = float(ws.certification.epsilon if epsilon is None else epsilon)
    if not (math.isfinite(eps) and eps > 0):
        raise ArgumentError(f"epsilon: must be > 0, got {epsilon!r}")
    x = system.to_model(ws.target.start) if x is None else np.asarray(x, dtype=float)
    R, obst, radii = _geometry(system)
    N = radii.size
    q = np.zeros((n, 2 * N))
    n_adv = {"uniform": 0, "adversarial": n, "mixed": n // 2}[kind]
    labels = ["uniform"] * (n - n_adv)
    _fill_uniform(system, rng, q, np.arange(n - n_adv), x)
    options = [("obstacle", m) for m in range(len(obst))] + [("boundary", None)]
    if N > 1:
        options.append(("robot", None))
    for row in range(n - n_adv, n):
        labels.append(_adversarial(system, rng, q, row, x, eps, options, R, obst, radii))
    return q, labels


def _adversarial(system, rng, q, row, x, eps, options, R, obst, radii):
    N = radii.size
    for _ in range(500):
        what, m = options[int(rng.integers(len(options)))]
        i = int(rng.integers(N))
        fixed = [i]
        if what == "obstacle":
            cx, cy, rho = obst[m]
            s = radii[i] + rho
            gap = rng.uniform(0, 1) * (math.sqrt(s * s + eps) - s)
            behind = rng.uniform() < 0.5
            if behind:  # the far side of the obstacle from the target, +- 60 degrees
                a0 = math.atan2(cy - x[1], cx - x[0])
                a = a0 + rng.uniform(-math.pi / 3, math.pi / 3)
            else:
                a = rng.uniform(0, 2 * math.pi)
            p = np.array([cx, cy]) + (s + gap) * np.array([math.cos(a), math.sin(a)])
            label = f"near obstacle[{m}]" + (" (behind, from the target)" if behind else "")
            q[row, 2 * i:2 * i + 2] = p
        elif what == "boundary":
            s = R - radii[i]
            # beta' = s^2 - n^2 < eps  iff  n > sqrt(s^2 - eps)
            n_lo = math.sqrt(max(s * s - eps, 0.0))
            nrm = rng.uniform(n_lo, s)
            a = rng.uniform(0, 2 * math.pi)
            q[row, 2 * i:2 * i + 2] = nrm * np.array([math.cos(a), math.sin(a)])
            label = "near boundary"
        else:
            j = int(rng.integers(N - 1))
            j = j + 1 if j >= i else j
            s = radii[i] + radii[j]
            gap = rng.uniform(0, 1) * (math.sqrt(s * s + eps) - s)
            p = _uniform_disc(rng, 1, R - radii[i])[0]
            a = rng.uniform(0, 2 * math.pi)
            q[row, 2 * i:2 * i + 2] = p
            q[row, 2 * j:2 * j + 2] = p + (s + gap) * np.array([math.cos(a), math.sin(a)])
            fixed.append(j)
            label = "near robot pair"
        # the other robots uniformly, a few tries for this placement
        for _ in range(50):
            for k in range(N):
                if k not in fixed:
                    q[row, 2 * k:2 * k + 2] = _uniform_disc(rng, 1, R - radii[k])[0]
            if _inside(system, q[row:row + 1], x)[0]:
                return label
    raise ArgumentError("starts: could not place adversarial starts in the free space")


def start_regions(system, q, x, *, delta: float, epsilon: float) -> list[str]:
    """The region of eqs 22-26 each configuration lies in (``"F_d"``, ``"F_0"``, ...).

    ``F_0``/``F_1``/``F_2`` (robot-obstacle, robot-robot, robot-boundary narrow sets, eqs
    23-25) take precedence in that order; ``"F_3"`` is the rest of F outside F_d.
    """
    out = system.aux(q, np.broadcast_to(x, (q.shape[0], 2)))
    J, beta = out["J"], out["beta_terms"]

    g = MetricAccumulator(system, q.shape[0], delta=delta).fd_margin(J, beta)
    N = system.n_robots
    B = system.pair_keys[-1][1]
    kinds = np.array(["F_1" if j < N else ("F_2" if j == B else "F_0")
                      for _, j in system.pair_keys])
    labels = []
    for r in range(q.shape[0]):
        if g[r] > 0:
            labels.append("F_d")
            continue
        near = set(kinds[(beta[r] > 0) & (beta[r] < epsilon)])
        labels.append(next((k for k in ("F_0", "F_1", "F_2") if k in near), "F_3"))
    return labels
