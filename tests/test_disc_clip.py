"""The vertex bound with the wall's disc cut off (bounds.disc_clip, checker.disc_clip; issues
16, 21): it encloses f at 50-digit feasible points, engine and checker agree, false claims are
refused on both checker paths."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.spatial import ConvexHull

from canav_verify.bounds.disc_clip import Disc, clipped_vertices, discs_of
from canav_verify.bounds.vertex import vertex_evaluator, vertex_parts
from canav_verify.checker import fpu_mode
from canav_verify.checker.disc_clip import clip_arb, clip_directed, wall_discs
from canav_verify.checker.vertex import VertexTest

Q = sp.symbols("q0x q0y q1x q1y")
EPS = 4


def _world(rng):
    """A random two-robot world: wall disc (centre, R^2), one obstacle; eq 34's form and the
    region's constraint (the wall and the pair kept, as eq 26)."""
    c = rng.integers(-5, 6, 2).astype(float) / 4  # doubles, as a centred model's
    R2 = sp.Rational(int(rng.integers(900, 1800)), 1)
    o = sp.Matrix(rng.integers(-20, 21, 2).tolist())
    q0, q1, cm = sp.Matrix(Q[:2]), sp.Matrix(Q[2:]), sp.Matrix([sp.Rational(v) for v in c])
    walls = [R2 - (q0 - cm).dot(q0 - cm), R2 - (q1 - cm).dot(q1 - cm)]
    betas = walls + [(q0 - q1).dot(q0 - q1) - 16, (q0 - o).dot(q0 - o) - 36,
                     (q1 - o).dot(q1 - o) - 36]
    G = [sum(sp.diff(b, z) / sp.Max(b, EPS) for b in betas) for z in Q]
    f = sp.sqrt(sum(g**2 for g in G))
    constraint = sp.And(walls[0] >= EPS, walls[1] >= EPS, betas[2] >= EPS)
    return f, constraint, c, float(sp.sqrt(R2 - EPS))


def _boxes(rng, c, rho, n):
    """Boxes around points near the wall (most straddle it), of widths 1 mm to 4 m."""
    a = rng.uniform(0, 2 * np.pi, (n, 2))
    r = rho + rng.uniform(-1.0, 0.5, (n, 2))
    centres = np.stack([c[0] + r[:, 0] * np.cos(a[:, 0]), c[1] + r[:, 0] * np.sin(a[:, 0]),
                        c[0] + r[:, 1] * np.cos(a[:, 1]), c[1] + r[:, 1] * np.sin(a[:, 1])], 1)
    w = rng.choice([1e-3, 0.1, 1.0, 4.0], size=(n, 1)) * rng.uniform(0.3, 1.0, (n, 4))
    return centres - w / 2, centres + w / 2


def _feasible_points(rng, lo, hi, c, rho, k=40):
    """Points of the box in both robots' discs (radius rho about c), half of them on the wall
    circle itself (nudged inward), checked exactly."""
    P = rng.uniform(lo, hi, (k, 4))
    for i in (0, 2):
        d = P[k // 2:, i:i + 2] - c
        P[k // 2:, i:i + 2] = c + d / np.linalg.norm(d, axis=1, keepdims=True) * rho * (1 - 1e-12)
    inside = np.all((P >= lo) & (P <= hi), axis=1)
    for i in (0, 2):
        inside &= np.array([(Fraction(p[i]) - Fraction(c[0]))**2
                            + (Fraction(p[i + 1]) - Fraction(c[1]))**2
                            <= Fraction(rho)**2 * (1 - Fraction(1, 10**13)) for p in P],
                           dtype=bool)
    return P[inside]


def test_the_wall_discs_are_found_and_others_are_not():
    f, constraint, c, rho = _world(np.random.default_rng(0))
    d = discs_of(constraint, Q)
    assert [x.dims for x in d] == [(0, 1), (2, 3)] and d[0].centre == tuple(c)
    assert [x.dims for x in wall_discs(constraint, Q)] == [(0, 1), (2, 3)]
    assert abs(float(d[0].radius2) - rho**2) < 1e-9
    x, y = Q[:2]
    for rel in (x**2 + y**2 >= 3, x**2 - y**2 <= 3, x**2 + 2 * y**2 <= 3, x * y + x**2 + y**2 <= 1,
                (x - sp.Rational(1, 3))**2 + y**2 <= 4):  # outside, not a circle, centre 1/3
        assert discs_of(rel, Q) == () and wall_discs(rel, Q) == ()


def test_the_polygon_holds_the_box_part_of_the_disc():
    rng = np.random.default_rng(1)
    c, rho = (0.5, -0.25), 40.0
    lo, hi = _boxes(rng, c, rho, 200)
    disc = Disc((0, 1), c, sp.Rational(rho)**2)
    vlo, vhi, valid = clipped_vertices(lo, hi, disc)
    for i in range(len(lo)):
        pts = _feasible_points(rng, lo[i], hi[i], c, rho)[:, :2]
        if not len(pts):
            continue
        assert valid[i].any()
        V = (vlo[i][valid[i]] + vhi[i][valid[i]]) / 2
        # every feasible point is a convex combination of the vertices: it lies on the inner
        # side of every hull edge (the vertices' hull, with the interval slack)
        if len(V) >= 3:
            h = ConvexHull(V)
            slack = np.abs(vhi[i] - vlo[i]).max() + 1e-9
            assert (h.equations[:, :2] @ pts.T + h.equations[:, 2:]).max() <= slack


@pytest.mark.parametrize("seed", [2, 3])
def test_never_below_f_at_50_digit_feasible_points(seed):
    rng = np.random.default_rng(seed)
    f, constraint, c, rho = _world(rng)
    syms = list(Q)
    engine = vertex_evaluator(syms, vertex_parts(f, syms), discs=discs_of(constraint, syms))
    plain = vertex_evaluator(syms, vertex_parts(f, syms))
    exact = sp.lambdify(Q, f, "mpmath")
    lo, hi = _boxes(rng, c, rho, 40)
    up, up_plain = engine(lo, hi), plain(lo, hi)
    fast = VertexTest(f, syms, 1.0, constraint)
    n_cut = 0
    for i in range(len(lo)):
        pts = _feasible_points(rng, lo[i], hi[i], c, rho)
        if not len(pts):
            continue
        with mpmath.workdps(50):
            worst = max(exact(*[mpmath.mpf(float(t)) for t in p]) for p in pts)
        assert mpmath.mpf(float(up[i])) >= worst, (i, lo[i], hi[i])
        n_cut += up[i] < up_plain[i] * (1 - 1e-3)
        below = float(worst) * (1 - 1e-12)  # a false claim: refused on both checker paths
        t = VertexTest(f, syms, below, constraint)
        if fpu_mode.available():
            assert not t.proves(lo[[i]], hi[[i]])[0]
        assert not t.proves_arb(tuple(lo[i]), tuple(hi[i]))
        if fpu_mode.available():  # the engine's bound, a hair above, re-proves
            above = VertexTest(f, syms, float(up[i]) * (1 + 1e-9), constraint)
            assert above.proves(lo[[i]], hi[[i]])[0]
    assert fast.ok and n_cut >= 5  # the cut matters on boxes across the wall


def test_arb_and_directed_clips_agree():
    rng = np.random.default_rng(4)
    f, constraint, c, rho = _world(rng)
    (disc, _) = wall_discs(constraint, Q)
    lo, hi = _boxes(rng, c, rho, 30)
    if not fpu_mode.available():
        pytest.skip(f"fast arithmetic off: {fpu_mode.reason()}")
    vlo, vhi, valid = clip_directed(lo, hi, disc)
    for i in range(len(lo)):
        pts = clip_arb(tuple(lo[i]), tuple(hi[i]), disc)
        assert len(pts) == int(valid[i].sum())
        for (px, py), a, b in zip(pts, vlo[i][valid[i]], vhi[i][valid[i]], strict=False):
            assert float(px.lo) <= b[0] + 1e-9 and a[0] - 1e-9 <= float(px.hi)
            assert float(py.lo) <= b[1] + 1e-9 and a[1] - 1e-9 <= float(py.hi)
