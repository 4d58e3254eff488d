"""Structured witness seeds: the configurations the paper's geometry suggests (issue 16).

Random multi-start rarely lands where the extrema of the lemmas' quantities sit: on a boundary
of the region, in a configuration of measure zero. This module lists start points built from the
geometry instead, before any random sample:

* collinear chains: robots on a line through the target (several directions), consecutive
  robots ``d_ij - t`` apart with ``t`` in ``{delta, delta / sqrt 2, delta / 2}`` (Lemma 1's
  ``D(q)`` asks some pair ``r_ij <= d_ij - delta``; eq 18's ``h`` is smallest when the pair
  terms cancel along the line), either as one chain or on both sides of one robot;
* the sweet-spot ring: robots at ``||q_i - x|| = r_s`` and ``r_s +- sqrt(delta / N)``, spread
  in angle (``J`` near ``delta``, where ``||grad J||`` is smallest on F3);
* touching: one robot at ``beta'_ij = epsilon`` (obstacles) or at the workspace boundary, the
  others on the ring;
* along the wall: every robot at the workspace boundary, each touching the next (both walls'
  and the pair's ``beta' = epsilon``: where paper-fig3's ``sup ||grad beta'|| / beta'`` sits).

Seeds are only start points: the witness search keeps those that are certainly feasible and
polishes them (:class:`~canav_verify.bounds.witness.WitnessSearch`); a seed never gives a sound
side. The list is deterministic (no randomness), so certificates stay reproducible.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = ["SeedGeometry", "seed_points"]

_T_FACTORS = (1.0, 1.0 / math.sqrt(2.0), 0.5)
"""``t / delta`` for the chain gaps ``d_ij - t``."""
_INWARD = 1e-9
"""Relative nudge that puts a seed strictly inside a closed boundary (``<=``, ``>=``)."""


@dataclass(frozen=True)
class SeedGeometry:
    """The geometry seeds are built from, in the model's (centred) frame.

    Attributes
    ----------
    n_robots : int
    robot_radii : tuple of float
    d : mapping ``(i, j) -> float``
        Eq 15's pair distances, ``i < j``.
    r_s, delta, epsilon : float
        Sweet-spot radius (eq 5), the regions' parameters (eqs 21-26); ``epsilon`` may be None.
    R : float
        Effective workspace radius ``R'``.
    target : ((float, float), float)
        Target-region disc: centre and radius.
    obstacles : tuple of (cx, cy, r)
    """

    n_robots: int
    robot_radii: tuple
    d: dict
    r_s: float
    delta: float
    epsilon: float | None
    R: float
    target: tuple
    obstacles: tuple = ()

    def __post_init__(self):
        if self.n_robots < 1 or len(self.robot_radii) != self.n_robots:
            raise ArgumentError(f"robot_radii: expected {self.n_robots} radii, got "
                                f"{self.robot_radii!r}")
        if not self.delta > 0:
            raise ArgumentError(f"delta: must be > 0, got {self.delta!r}")

    @classmethod
    def of(cls, prepared, *, delta: float, epsilon: float | None):
        """The geometry of a prepared workspace (its effective model)."""
        s = prepared.model.spec
        reg = prepared.workspace.target.region
        c = prepared.to_centred(reg.center)
        return cls(n_robots=prepared.model.N, robot_radii=tuple(float(r) for r in s.robot_radii),
                   d={k: float(v) for k, v in s.d.items()}, r_s=float(s.r_s),
                   delta=float(delta), epsilon=None if epsilon is None else float(epsilon),
                   R=float(s.R), target=((float(c[0]), float(c[1])), float(reg.radius)),
                   obstacles=tuple((float(a), float(b), float(r)) for a, b, r in s.obstacles))

    def dist(self, i: int, j: int) -> float:
        return self.d[(min(i, j), max(i, j))]


def _directions(n: int) -> np.ndarray:
    a = np.pi * np.arange(n) / n  # a line and its opposite are the same chain reversed
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def _targets(g: SeedGeometry) -> np.ndarray:
    (cx, cy), rho = g.target
    r = rho * (1.0 - _INWARD)
    return np.array([[cx, cy], [cx + r, cy], [cx - r, cy], [cx, cy + r], [cx, cy - r]])


def _chains(g: SeedGeometry, x: np.ndarray, u: np.ndarray) -> list[np.ndarray]:
    """Robot positions (N, 2) on the line ``x + s u``: a chain and a two-sided layout per order."""
    N, out = g.n_robots, []
    if N < 2:
        return out
    for order in itertools.permutations(range(N)):
        if order[0] > order[-1] and N > 2:
            continue  # the reversed order is the same chain
        for ts in itertools.product(_T_FACTORS, repeat=N - 1):
            gaps = [g.dist(a, b) - t * g.delta * (1 + _INWARD)
                    for (a, b), t in zip(itertools.pairwise(order), ts, strict=True)]
            s = np.concatenate([[0.0], np.cumsum(gaps)])
            for shift in (-s[-1] / 2, -s[-1] / 2 + g.r_s):  # centred on x, or shifted by r_s
                pos = np.empty((N, 2))
                pos[list(order)] = x + np.outer(s + shift, u)
                out.append(pos)
            # both sides of order[0]: order[1] behind, the others ahead in a chain
            side = [0.0, -(g.dist(order[0], order[1]) - ts[0] * g.delta * (1 + _INWARD))]
            prev = 0.0
            for k in range(2, N):
                a = order[0] if k == 2 else order[k - 1]
                prev += g.dist(a, order[k]) - ts[k - 1] * g.delta * (1 + _INWARD)
                side.append(prev)
            pos = np.empty((N, 2))
            pos[list(order)] = x + np.outer(np.array(side), u)
            out.append(pos)
    return out


def _ring(g: SeedGeometry, x: np.ndarray, phase: float) -> list[np.ndarray]:
    N, out = g.n_robots, []
    s = math.sqrt(g.delta / N) * (1 + 1e-6)
    for rad in (g.r_s, g.r_s + s, g.r_s - s, g.r_s + math.sqrt(g.delta) * (1 + 1e-6),
                g.r_s - math.sqrt(g.delta) * (1 + 1e-6)):
        if rad <= 0:
            continue
        a = phase + 2 * np.pi * np.arange(N) / N
        out.append(x + rad * np.stack([np.cos(a), np.sin(a)], axis=1))
    return out


def _touching(g: SeedGeometry, x: np.ndarray, phase: float) -> list[np.ndarray]:
    """Robot 0 at ``beta'_0j = epsilon`` of an obstacle (or the boundary), the others on the ring."""
    eps = g.epsilon or 0.0
    base = _ring(g, x, phase)[:1]
    if not base:
        return []
    out = []
    r0 = g.robot_radii[0]
    for cx, cy, r in g.obstacles:
        rad = math.sqrt((r0 + r) ** 2 + eps) * (1 + _INWARD)
        v = x - np.array([cx, cy])
        n = float(np.hypot(*v))
        u = v / n if n > 0 else np.array([math.cos(phase), math.sin(phase)])
        pos = base[0].copy()
        pos[0] = np.array([cx, cy]) + rad * u
        out.append(pos)
    rb = (g.R - r0) ** 2 - eps
    if rb > 0:
        pos = base[0].copy()
        pos[0] = math.sqrt(rb) * (1 - _INWARD) * np.array([math.cos(phase), math.sin(phase)])
        out.append(pos)
    return out


def _along_wall(g: SeedGeometry, phase: float) -> list[np.ndarray]:
    """Robot i on the circle ``beta'_iB = epsilon``, robot i + 1 at ``beta'_i,i+1 = epsilon``
    from it along the circle (law of cosines), from angle ``phase`` on."""
    eps = g.epsilon or 0.0
    rho = [(g.R - r) ** 2 - eps for r in g.robot_radii]
    if min(rho) <= 0:
        return []
    rho = [math.sqrt(v) * (1 - _INWARD) for v in rho]
    angles = [phase]
    for i in range(g.n_robots - 1):
        c2 = ((g.robot_radii[i] + g.robot_radii[i + 1]) ** 2 + eps) * (1 + _INWARD)
        cos_a = (rho[i] ** 2 + rho[i + 1] ** 2 - c2) / (2 * rho[i] * rho[i + 1])
        if not -1 <= cos_a <= 1:
            return []
        angles.append(angles[-1] + math.acos(cos_a))
    a = np.array(angles)
    return [np.array(rho)[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)]


def _circles(g: SeedGeometry, i: int) -> list[tuple[np.ndarray, float, float]]:
    """Robot i's constraint circles ``beta'_ij = epsilon``: ``(centre, radius, side)``, side
    ``-1`` for the boundary (inside is feasible), ``+1`` for an obstacle."""
    eps = g.epsilon or 0.0
    r0 = g.robot_radii[i]
    out = []
    if (g.R - r0) ** 2 - eps > 0:
        out.append((np.zeros(2), math.sqrt((g.R - r0) ** 2 - eps), -1.0))
    out += [(np.array([cx, cy]), math.sqrt((r0 + r) ** 2 + eps), 1.0)
            for cx, cy, r in g.obstacles]
    return out


def _corners(g: SeedGeometry) -> list[np.ndarray]:
    """Every robot at a corner of its region, where two of its circles ``beta'_ij = epsilon``
    cross (the boundary and an obstacle, or two obstacles), the robots at distinct corners
    (issue 16: paper-fig5's sup ||grad beta'||/beta' has both robots at the corners of the
    boundary and the small obstacle near it, 25.548; the other seeds reached 25.341)."""
    per = []
    for i in range(g.n_robots):
        pts = []
        for (c1, r1, s1), (c2, r2, s2) in itertools.combinations(_circles(g, i), 2):
            v = c2 - c1
            dist = float(np.hypot(*v))
            if not abs(r1 - r2) < dist < r1 + r2:
                continue
            a = (r1**2 - r2**2 + dist**2) / (2 * dist)
            h = math.sqrt(max(r1**2 - a**2, 0.0))
            u = v / dist
            for sign in (1.0, -1.0):
                p = c1 + a * u + sign * h * np.array([-u[1], u[0]])
                inward = sum(s * (p - c) / r for c, r, s in ((c1, r1, s1), (c2, r2, s2)))
                pts.append(p + _INWARD * max(1.0, float(np.hypot(*p))) * inward)
        per.append(pts)
    if any(not p for p in per):
        return []
    out = []
    for pick in itertools.product(*(range(len(p)) for p in per)):
        if len(set(pick)) == len(pick) or g.n_robots == 1:
            out.append(np.array([per[i][k] for i, k in enumerate(pick)]))
        if len(out) >= _MAX_CORNERS:
            break
    return out


_MAX_CORNERS = 512
"""At most this many corner layouts (:func:`_corners`)."""


def seed_points(g: SeedGeometry, names, *, n_directions: int = 8) -> np.ndarray:
    """Seeds as an array of shape ``(k, len(names))`` in the order of ``names``.

    Parameters
    ----------
    g : SeedGeometry
    names : sequence of str
        The region's dimensions: ``q<i>x``, ``q<i>y`` for the robots, and optionally ``xx``,
        ``xy`` for the target.
    n_directions : int
        Directions of the chains and angles of the rings (in ``[0, pi)`` resp. ``[0, 2 pi)``).

    Returns
    -------
    numpy.ndarray
        Start points, not necessarily feasible (the witness search keeps the feasible ones).
    """
    names = list(names)
    if n_directions < 1:
        raise ArgumentError(f"n_directions: must be >= 1, got {n_directions!r}")
    want = {f"q{i}{c}" for i in range(g.n_robots) for c in "xy"}
    if not want <= set(names):
        raise ArgumentError(f"names: expected every robot coordinate {sorted(want)}, got {names}")
    configs = []  # (positions (N, 2), target (2,))
    corners = _corners(g)
    for x in _targets(g):
        configs += [(p, x) for p in corners]
        for k, u in enumerate(_directions(n_directions)):
            configs += [(p, x) for p in _chains(g, x, u)]
            phase = 2 * np.pi * k / n_directions
            configs += [(p, x) for p in _ring(g, x, phase) + _touching(g, x, phase)
                        + _along_wall(g, phase)]
    out = np.empty((len(configs), len(names)))
    for row, (pos, x) in enumerate(configs):
        for col, n in enumerate(names):
            if n == "xx":
                out[row, col] = x[0]
            elif n == "xy":
                out[row, col] = x[1]
            else:
                out[row, col] = pos[int(n[1:-1]), 0 if n.endswith("x") else 1]
    return out
