"""Figures of the report for N = 1, 2, 3 robots and 0, 1, 2 obstacles; the phi slice's minima."""

from __future__ import annotations

import numpy as np
import pytest
from test_report_support import variant

from canav_verify.report import build_report, render_figures
from canav_verify.report.landscape import phi_slice

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("n_robots, n_obstacles", [(1, 0), (2, 0), (2, 1), (3, 2)])
def test_every_figure_renders(n_robots, n_obstacles):
    report = build_report(variant(n_robots, n_obstacles))
    figs = render_figures(report, dpi=30, landscape_resolution=21)
    assert {"workspace", "landscape"} <= set(figs) and "snr" not in figs
    assert [k for k in figs if k.startswith("finding-")] == [
        f"finding-{f.index}" for f in report.findings if f.witness is not None]
    for f in figs.values():
        assert not f.error
        assert f.png.startswith(PNG)
        assert f.svg.startswith("<svg") and f.svg.rstrip().endswith("</svg>")
        assert "<!--" not in f.svg and 'width="100%"' in f.svg


def _ws(cert):
    from canav_verify.workspace import Workspace

    return Workspace.from_dict(cert["workspace"])


def test_phi_slice_of_one_robot_has_its_minima_on_the_sweet_spot_ring():
    cert = variant(1, 0, with_findings=False)
    ws = _ws(cert)
    sl = phi_slice(ws, cert["effective_workspace"], resolution=121)
    X, Y = np.meshgrid(sl.xs, sl.ys)
    finite = np.isfinite(sl.phi)
    assert np.all((sl.phi[finite] >= 0) & (sl.phi[finite] <= 1))
    # N = 1: J = (||q - x|| - r_s)^2 vanishes on the ring, so phi = 0 there (eq 27)
    i = np.nanargmin(sl.phi)
    dist = np.hypot(X.flat[i] - sl.target[0], Y.flat[i] - sl.target[1])
    h = sl.xs[1] - sl.xs[0]
    assert abs(dist - ws.sensing.r_s) <= h
    # outside the disc the robot cannot be (beta' of the boundary < 0): NaN there
    R, r = ws.workspace.radius, ws.robots[0].radius
    outside = np.hypot(X - ws.workspace.center[0], Y - ws.workspace.center[1]) > R - r + 1e-9
    assert np.all(np.isnan(sl.phi[outside])) and finite[~outside].mean() > 0.95


def test_phi_slice_keeps_the_other_robots_at_their_starts():
    cert = variant(3, 1, with_findings=False)
    ws = _ws(cert)
    sl = phi_slice(ws, cert["effective_workspace"], resolution=41)
    assert sl.fixed == tuple(tuple(r.start) for r in ws.robots[1:])
    X, Y = np.meshgrid(sl.xs, sl.ys)
    for (cx, cy), rob in zip(sl.fixed, ws.robots[1:], strict=True):
        near = np.hypot(X - cx, Y - cy) < rob.radius + ws.robots[0].radius  # collision: NaN
        assert near.any() and np.all(np.isnan(sl.phi[near]))


def test_channel_figure_and_effective_boundary_with_virtual_obstacles():
    from canav_verify.channel import effective_workspace
    from canav_verify.workspace import Workspace

    cert = variant(1, 1, with_findings=False)
    ws = cert["workspace"]
    ws["obstacles"][0]["attenuation_db_per_m"] = 3.0  # its shadow cuts the boundary: R' < R
    ws["channel"].update({"enabled": True, "grid_resolution_m": 1.0, "threshold_db": 17.0,
                          "transmit_power_dbm": 20.0, "noise_floor_dbm": -100.0})
    eff = effective_workspace(Workspace.from_dict(ws))
    cert["effective_workspace"] = eff.to_dict()
    # and a virtual obstacle disc, as a fading hole would give
    cert["effective_workspace"]["virtual_obstacles"] = [
        {"name": "hole", "center": [5.0, -8.0], "radius": 1.2, "source": "virtual"}]
    report = build_report(cert)
    assert report.scene.effective_differs and len(report.scene.virtual_obstacles) == 1
    figs = render_figures(report, svg=False, dpi=30, landscape_resolution=21)
    assert "snr" in figs and not figs["snr"].error and figs["snr"].png.startswith(PNG)
    assert figs["workspace"].png.startswith(PNG)


def test_the_surface_zooms_on_a_narrow_well_and_keeps_a_broad_landscape_whole():
    from canav_verify.report.landscape import surface_window

    g = np.linspace(-20.0, 20.0, 161)
    X, Y = np.meshgrid(g, g)
    r = np.hypot(X - 4.0, Y)
    well = 1.0 - np.exp(-((r - 3.0) / 0.5) ** 2)  # flat except a ring of radius 3 m at (4, 0)
    rows, cols, zoom = surface_window(well, float(well.min()), float(well.max()))
    assert zoom
    low = well < well.min() + 0.98 * (well.max() - well.min())
    assert low[rows, cols].sum() == low.sum()  # every low cell is inside the window
    assert g[cols.start] < 4.0 - 3.0 < 4.0 + 3.0 < g[cols.stop - 1]
    assert cols.stop - cols.start < 0.6 * g.size
    broad = r / r.max()  # varies everywhere: the whole grid
    assert surface_window(broad, 0.0, 1.0) == (slice(0, 161), slice(0, 161), False)
