"""The shared phi ring slice (not flat for several robots) and the report's trajectory figure."""

from __future__ import annotations

import math

import numpy as np

from canav_verify.pipeline import prepare
from canav_verify.report.landscape import phi_slice
from canav_verify.report.trajectories import (
    plot_report_trajectories,
    ring_phi_slice,
    ring_workspace,
)
from canav_verify.scenarios import load_scenario


def test_ring_slice_shows_the_ring_where_the_starts_slice_is_flat():
    ws = load_scenario("ref-three-robots")
    eff = prepare(ws).effective.to_dict()
    wr, where = ring_workspace(ws, eff)
    assert "ring" in where
    x = ws.target.start
    for rob in wr.robots[1:]:
        assert math.isclose(math.dist(rob.start, x), ws.sensing.r_s, rel_tol=1e-12)
    ring, _ = ring_phi_slice(ws, eff, resolution=61)
    flat = phi_slice(ws, eff, resolution=61)
    rv = ring.phi[np.isfinite(ring.phi)]
    fv = flat.phi[np.isfinite(flat.phi)]
    # robot 0's minima on its ring: phi reaches well below the flat slice's smallest value
    assert rv.min() < 0.2 and rv.max() > 0.9
    assert rv.min() < fv.min() - 0.3
    assert ring.fixed_label != flat.fixed_label


def test_one_robot_slice_is_the_workspace_itself():
    ws = load_scenario("paper-fig2")
    eff = prepare(ws).effective.to_dict()
    wr, where = ring_workspace(ws, eff)
    assert wr is ws and where == "one robot"


def test_report_trajectory_figure_is_drawn_from_simulated_runs():
    ws = load_scenario("paper-fig2")
    fig = plot_report_trajectories(ws, runs=2)
    ax = fig.axes[0]
    assert "2 of 2 run(s)" in ax.get_title()
    assert len(ax.lines) >= 2 * 2  # a robot path and a target path per run, and markers
