"""The NF search's choice of side to bisect (:func:`canav_verify.navigation.closing.smear_dims`)."""

from __future__ import annotations

import numpy as np
import pytest

from canav_verify.navigation import closing
from canav_verify.navigation.closing import SLIVER, smear_dims
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario


@pytest.fixture(scope="module")
def team():
    ws = load_scenario("ref-two-robots-one-obstacle")
    region = navigation_region(prepare(ws), delta=ws.certification.delta)
    return ClaimEvaluators(region), region, ws.navigation.kappa


def _pinned_box(region):
    """Robot 2 pinned at the leftmost point of its disc (beta' = 0 there), sides 1e-9 x 1e-8."""
    lo, hi = (a.copy() for a in region.root)
    lo[0:2], hi[0:2] = [0.0, 0.0], [0.9, 1.8]
    hi[2] = lo[2] + 1e-9
    lo[3], hi[3] = 0.0, 1e-8
    return lo[None], hi[None]


def test_smear_alone_would_bisect_a_sliver(team, monkeypatch):
    # the pathology the guard removes: the smear at beta' ~ 0 picks a side of width 1e-9
    ev, region, kappa = team
    lo, hi = _pinned_box(region)
    monkeypatch.setattr(closing, "SLIVER", 0.0)
    j = smear_dims(ev, lo, hi, kappa)[0]
    assert (hi - lo)[0, j] < 1e-6


def test_smear_dims_never_bisects_a_sliver(team):
    ev, region, kappa = team
    lo, hi = _pinned_box(region)
    rng = np.random.default_rng(0)
    rlo, rhi = region.root
    a = rng.uniform(rlo, rhi, size=(200, rlo.size))
    b = a + rng.uniform(0, 1, size=a.shape) * (rhi - rlo) * rng.choice([1e-9, 0.1], size=a.shape)
    lo, hi = np.vstack([lo, a]), np.vstack([hi, np.minimum(b, rhi)])
    j = smear_dims(ev, lo, hi, kappa)
    w = hi - lo
    assert np.all(w[np.arange(len(j)), j] >= SLIVER * w.max(axis=1))
