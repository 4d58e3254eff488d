"""Several forms of one objective: their enclosures intersect (bounds._compile)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds._compile import enclosure_evaluator
from canav_verify.errors import CanavError
from canav_verify.symbolic.functions import UnitX, UnitY

X, Y = sp.symbols("x y", real=True)


def test_forms_disjoint_only_at_a_singular_point_give_the_whole_line_there():
    """UnitX^2 + UnitY^2 and 1 are equal off the origin, where the unit vector of a zero vector
    is 0 by convention: at the origin (a point) the intersection is the whole line (the
    objective has no value there: never a witness); at (3, 4) both give 1; on a box around the
    origin they overlap and the intersection holds 1."""
    E = enclosure_evaluator((X, Y), (UnitX(X, Y) ** 2 + UnitY(X, Y) ** 2, sp.Integer(1)))
    pts = np.array([[0.0, 0.0], [3.0, 4.0]])
    lo, hi = E(pts, pts)
    assert lo[0] == -np.inf and hi[0] == np.inf
    assert lo[1] <= 1.0 <= hi[1] and hi[1] - lo[1] < 1e-12
    lo, hi = E(np.array([[-1.0, -1.0]]), np.array([[1.0, 1.0]]))
    assert lo[0] <= 1.0 <= hi[0]


def test_forms_disjoint_on_a_box_are_an_error():
    """x and x + 1 are not equal: a box of positive width shows it (a point cannot tell a
    wrong form from a singular convention, and gets the whole line)."""
    E = enclosure_evaluator((X, Y), (X, X + 1))
    with pytest.raises(CanavError, match="disjoint"):
        E(np.array([[0.0, 0.0]]), np.array([[0.5, 1.0]]))
    lo, hi = E(np.array([[0.25, 0.0]]), np.array([[0.25, 0.0]]))
    assert lo[0] == -np.inf and hi[0] == np.inf
