"""SearchOptions: one frozen object for the engine's keywords, the same bracket either way."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.region import Region
from canav_verify.errors import ArgumentError

x, y = sp.symbols("x y")
DISC = Region((x, y), (np.array([-1.0, -1.0]), np.array([1.0, 1.0])), x**2 + y**2 <= 1)


@pytest.mark.parametrize("run", [bound_sup, bound_inf])
def test_options_give_the_bracket_of_the_same_keywords(run):
    kw = dict(budget_s=600.0, max_boxes=300, gap=1e-9, seed=3, split="absolute")
    a = run(x + 2 * y, DISC, **kw)
    b = run(x + 2 * y, DISC, options=SearchOptions(**kw))
    assert (a.lower, a.upper, a.boxes, a.status) == (b.lower, b.upper, b.boxes, b.status)
    # the known answer: sup (x + 2y) over the unit disc is sqrt(5), inf is -sqrt(5)
    true = 5 ** 0.5 if run is bound_sup else -(5 ** 0.5)
    assert b.lower <= true <= b.upper


def test_options_are_frozen_and_validated_by_the_engine():
    o = SearchOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.gap = 1.0
    assert o.replace(max_boxes=7).max_boxes == 7 and o.max_boxes == 2_000_000
    assert set(o.keywords()) == {f.name for f in dataclasses.fields(SearchOptions)}
    with pytest.raises(ArgumentError, match="split"):
        bound_sup(x, DISC, options=SearchOptions(split="nowhere"))
