"""Every bundled scenario simulates (few runs, short horizon), and the paper scenarios reach
J < delta from mixed starts in >= 95% of runs with their default law, without collisions."""

from __future__ import annotations

import math

import pytest

from canav_verify.scenarios import list_scenarios, load_scenario
from canav_verify.simulate import monte_carlo

PAPER = ("paper-fig2", "paper-fig3", "paper-fig4", "paper-fig5")


@pytest.mark.parametrize("name", list_scenarios())
def test_every_bundled_scenario_simulates(name):
    res = monte_carlo(load_scenario(name), runs=2, starts="mixed", seed=1, t_final=1.0,
                      store=False)
    for r in res.runs:
        assert r.outcome in ("completed", "integration-failed") and not r.collision
        assert math.isfinite(r.final_J) and min(r.min_clearance.values()) > 0


def test_paper_fig4_simulates_with_the_adaptive_integrator():
    # the communication-noise receiver (erfc in J) through solve_ivp
    res = monte_carlo(load_scenario("paper-fig4"), runs=1, starts="mixed", seed=1,
                      t_final=0.5, integrator="adaptive", store=False)
    r = res.runs[0]
    assert r.outcome == "completed" and r.integrator == "adaptive"
    assert math.dist(r.final_q[0], r.q0[0]) > 0.05  # the robots moved


def _acceptance(name, runs):
    ws = load_scenario(name)
    res = monte_carlo(ws, runs=runs, starts="mixed", seed=0, store=False)
    s = res.summary()
    assert s["collisions"] == 0
    assert s["ended_in_J_below_delta"] >= math.ceil(0.95 * runs), res.advice()


def test_paper_fig2_reaches_J_below_delta_from_mixed_starts():
    _acceptance("paper-fig2", 10)


@pytest.mark.slow
@pytest.mark.parametrize("name", PAPER)
def test_paper_scenarios_reach_J_below_delta_from_mixed_starts(name):
    _acceptance(name, 40)
