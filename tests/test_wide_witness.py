"""The wider witness search of inf_eps_ij (certificates.wide_witness) on a known interior
minimum: it finds it, proves the value it records, and refuses a sound side it contradicts."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import sympy as sp

from canav_verify.bounds.bracket import Bracket
from canav_verify.bounds.region import Region
from canav_verify.certificates.wide_witness import widened
from canav_verify.errors import CanavError

x, y = sp.symbols("x y", real=True)
F = (x - sp.Rational(3, 10)) ** 2 + (y + sp.Rational(1, 5)) ** 2 + 1  # inf 1 at (0.3, -0.2)
SPEC = SimpleNamespace(name="inf_eps_ij:robot0-obstacle0",
                       region=Region((x, y), ([-1, -1], [1, 1]), x**2 + y**2 <= 1, name="disc"))


def _b(lower, upper):
    return Bracket("inf", "disc", lower, upper, None, "interval-bnb", 10, 0.0, "budget",
                   "box budget 10")


def test_it_finds_the_interior_minimum_and_converges():
    out = widened(_b(0.9995, 3.0), SPEC, F, seed=0, gap=1e-3)
    assert 1.0 <= out.upper <= 1.0 + 1e-9  # an outward-rounded value at a point: >= the inf
    assert out.witness["x"] == pytest.approx(0.3, abs=1e-4)
    assert out.status == "converged"
    assert widened(_b(0.5, 3.0), SPEC, F, seed=0, gap=1e-3).status == "budget"


def test_a_contradicted_sound_side_is_an_internal_error():
    with pytest.raises(CanavError, match="below the sound side"):
        widened(_b(1.5, 3.0), SPEC, F, seed=0, gap=1e-3)
