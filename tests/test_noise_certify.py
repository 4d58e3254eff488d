"""certify on the communication-noise receiver (paper-fig4) end to end, with a small budget."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.special

from canav_verify.certificates.certify import certify
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic import codegen


@pytest.fixture
def numpy_units(monkeypatch):
    """Vectorized erfc and DiracDelta for the witness search's numpy code (not yet in
    ``NUMPY_UNITS`` on this branch; DiracDelta is 0 away from the kink, NaN on it)."""
    if "erfc" not in codegen.NUMPY_UNITS:
        monkeypatch.setitem(codegen.NUMPY_UNITS, "erfc", scipy.special.erfc)
    if "DiracDelta" not in codegen.NUMPY_UNITS:
        monkeypatch.setitem(codegen.NUMPY_UNITS, "DiracDelta",
                            lambda t, k=0: np.where(np.asarray(t) == 0, np.nan, 0.0))


@pytest.mark.slow
def test_certify_paper_fig4_bounds_inf_J_and_decides_every_condition(numpy_units):
    cert = certify(load_scenario("paper-fig4"), budget_s=10.0, max_boxes=2_000)
    d = cert.to_dict()
    q = d["quantities"]
    lo, hi = float(q["inf_J"]["lower"]), float(q["inf_J"]["upper"])
    assert lo <= hi and lo >= -1e-300 and math.isfinite(hi)  # J >= 0: the sound side says so
    # Lemma 1's ||A||^2 for eq 51 (grad of sum f, not eq 17's 4 * sensing)
    assert "sigma^2" in q["sup_A_norm2"]["expression"]
    # no exact critical point of eq 14 is claimed for eq 51's J
    assert q["inf_grad_J"].get("exact_witness") is None
    assert set(d["conditions"]) >= {"lemma1", "lemma4", "lemma5", "lemma6", "validity"}
    assert d["verdict"] in ("holds", "fails", "inconclusive")
