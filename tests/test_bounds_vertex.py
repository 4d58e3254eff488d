"""The vertex enclosure of a norm of affine vectors times factors (bounds.vertex)."""

import itertools
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.bounds.vertex import vertex_evaluator, vertex_parts
from canav_verify.certificates import certify as certify_module
from canav_verify.errors import ArgumentError

x, y = sp.symbols("x y")
Q = sp.symbols("q0x q0y q1x q1y")
EPS = sp.Integer(4)


def _eq34_form():
    """``||sum_k grad beta_k / Max(beta_k, eps)||`` of two robots: a wall, a pair, an obstacle."""
    q0, q1 = sp.Matrix(Q[:2]), sp.Matrix(Q[2:])
    o = sp.Matrix([18, 22])
    betas = [sp.Integer(1681) - q0.dot(q0), sp.Integer(1681) - q1.dot(q1),
             (q0 - q1).dot(q0 - q1) - 16, (q0 - o).dot(q0 - o) - 36, (q1 - o).dot(q1 - o) - 36]
    G = [sum(sp.diff(b, z) / sp.Max(b, EPS) for b in betas) for z in Q]
    return sp.sqrt(sum(g**2 for g in G))


def test_known_answer_on_a_rotated_norm():
    # ||(x - y, x + y)|| = sqrt(2) ||(x, y)||: on [0, 1]^2 the max is 2 at (1, 1); the natural
    # extension takes each component at its own worst point: sqrt(1 + 4)
    f = sp.sqrt((x - y)**2 + (x + y)**2)
    parts = vertex_parts(f, [x, y])
    assert parts is not None and parts.dims == (0, 1)
    lo, hi = np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]])
    up = vertex_evaluator([x, y], parts)(lo, hi)[0]
    assert 2.0 <= up <= 2.0 + 1e-12
    natural = _compile.interval_evaluator([x, y], [f])(lo, hi)[1][0, 0]
    assert natural >= np.sqrt(5.0) - 1e-12


def test_the_parts_are_the_form():
    f = _eq34_form()
    p = vertex_parts(f, Q)
    assert p is not None and p.dims == (0, 1, 2, 3) and len(p.coeffs) == 4
    rebuilt = sum(sum(a * u for a, u in zip(row, p.factors, strict=True))**2 for row in p.coeffs)
    assert sp.simplify(rebuilt - f.base) == 0


@pytest.mark.parametrize("form", [x + y, sp.sqrt(x**2 + y), sp.sqrt((x**2 / sp.Max(y, 1))**2),
                                  sp.sqrt((x * y)**2)])
def test_other_shapes_are_not_taken(form):
    assert vertex_parts(form, [x, y]) is None


def test_active_is_checked():
    p = vertex_parts(sp.sqrt(x**2 + y**2), [x, y])
    with pytest.raises(ArgumentError, match="active"):
        vertex_evaluator([x, y], p, active=9)


@pytest.mark.parametrize("active", [0, 3, 5])
def test_never_below_the_form_at_50_digits(active):
    f = _eq34_form()
    upper = vertex_evaluator(Q, vertex_parts(f, Q), active=active)
    exact = sp.lambdify(Q, f, "mpmath")
    rng = np.random.default_rng(7)
    # boxes around points near the wall (beta = eps), the pair's contact and anywhere
    centres = np.vstack([
        np.hstack([40.9 * np.c_[np.cos(a), np.sin(a)], 40.9 * np.c_[np.cos(a + 0.12),
                                                                      np.sin(a + 0.12)]])
        for a in rng.uniform(0, 2 * np.pi, (12, 1))] + [rng.uniform(-35, 35, (12, 4))])
    widths = rng.choice([1e-3, 0.05, 1.0, 6.0], size=(len(centres), 1)) \
        * rng.uniform(0.5, 1.0, (len(centres), 4))
    lo, hi = centres - widths / 2, centres + widths / 2
    up = upper(lo, hi)
    with mpmath.workdps(50):
        for i in range(len(lo)):
            pts = [np.array(v) for v in itertools.product(*zip(lo[i], hi[i], strict=True))]
            pts += list(rng.uniform(lo[i], hi[i], (30, 4)))
            worst = max(exact(*[mpmath.mpf(float(t)) for t in pt]) for pt in pts)
            assert mpmath.mpf(float(up[i])) >= worst, (i, lo[i], hi[i])


def test_a_one_term_component_is_folded_by_sympy_and_certify_drops_vertex():
    # one robot, one wall: SymPy writes (2 q / M)^2 as 4 q^2 / M^2, no square of a sum
    M = sp.Max(2, 361 - Q[0]**2 - Q[1]**2)
    f = sp.sqrt((-2 * Q[0] / M)**2 + (-2 * Q[1] / M)**2)
    assert vertex_parts(f, Q[:2]) is None
    spec = SimpleNamespace(kind="sup", region=SimpleNamespace(symbols=Q[:2]))
    assert not certify_module._vertex_fits(f, spec)
    assert certify_module._vertex_fits((f, _eq34_form()), SimpleNamespace(
        kind="sup", region=SimpleNamespace(symbols=Q)))
    assert not certify_module._vertex_fits(_eq34_form(), SimpleNamespace(
        kind="inf", region=SimpleNamespace(symbols=Q)))
