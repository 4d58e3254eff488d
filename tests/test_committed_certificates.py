"""The committed certificates of the bundled scenarios are current and pass the checker.

Regenerate them with ``python -m canav_verify.certificates.bundled``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from canav_verify.certificates.bundled import (
    BUDGET_OVERRIDES,
    BUNDLED_BUDGET,
    SKIPPED,
    bundled_names,
)
from canav_verify.checker import check_certificate
from canav_verify.scenarios import load_scenario

ROOT = Path(__file__).resolve().parents[1] / "certificates"
HINT = "regenerate with: python -m canav_verify.certificates.bundled"


def _load(name):
    path = ROOT / name / "certificate.json"
    assert path.exists(), f"{path} is missing; {HINT}"
    return json.loads(path.read_text())


@pytest.mark.parametrize("name", bundled_names())
def test_committed_certificate_is_current(name):
    cert = _load(name)
    assert cert["workspace"] == load_scenario(name).to_dict(), f"stale certificate; {HINT}"
    budgets = cert["provenance"]["budgets"]
    expect = {**BUNDLED_BUDGET, **BUDGET_OVERRIDES.get(name, {})}
    assert budgets["max_boxes"] == expect["max_boxes"], HINT


SLOW_CHECKS = {"paper-fig2", "paper-fig2-moving", "paper-fig4", "paper-fig5", "ref-three-robots",
               "ref-two-robots-certified", "ref-two-robots-one-obstacle"}
"""Checked in the slow suite only: about 120 s (paper-fig2 and -fig2-moving, with their
navigation-function records), 21 s and 20 s on 2 cores; paper-fig4 (eq 51) about 90 s;
ref-two-robots-certified (8.2 M boxes of NF record) about 20 s; ref-two-robots-one-obstacle (its
split NF record of 1.39 M boxes, round 8) about 20 s. The other scenarios are the fast
representatives: paper-fig3 for teams (a split NF record that holds), the one-robot ones for a
navigation-function record that holds, ref-one-robot-certified-moving for the moving target."""


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_CHECKS
                                  else n for n in bundled_names()])
def test_committed_certificate_passes_the_checker(name):
    rep = check_certificate(_load(name))
    assert rep.ok, [(i.name, i.message) for i in rep.failures]


def test_skipped_scenarios_have_no_certificate():
    for name in SKIPPED:
        assert not (ROOT / name / "certificate.json").exists()


def test_the_certified_reference_scenario_holds():
    # ref-one-robot-certified was built so that every condition is provable: if it stops being
    # certified, the engine lost precision (or a condition became harder).
    cert = _load("ref-one-robot-certified")
    assert cert["certified"] is True and cert["verdict"] == "holds"


@pytest.mark.slow
def test_regeneration_reproduces_the_committed_brackets(tmp_path):
    from canav_verify.certificates.bundled import regenerate

    name = "ref-two-robots-one-obstacle"
    regenerate(tmp_path, [name], echo=lambda *a: None)
    new = json.loads((tmp_path / name / "certificate.json").read_text())
    old = _load(name)
    for q in old["quantities"]:
        for side in ("lower", "upper", "boxes", "status"):
            assert new["quantities"][q][side] == old["quantities"][q][side], (q, side)
    assert _timeless(new["conditions"]) == _timeless(old["conditions"])


def _timeless(d):
    """``d`` without its timings (every ``seconds`` field, e.g. the off-saddle refinement's):
    metadata, which the checker does not re-check either."""
    if isinstance(d, dict):
        return {k: _timeless(v) for k, v in d.items() if k != "seconds"}
    if isinstance(d, list):
        return [_timeless(v) for v in d]
    return d
