"""Trajectories of the paper's Figs. 3-5 and the phi slice with its ring of minima (Fig. 2).

Shared by the report and ``canav simulate``:

* :func:`ring_workspace` / :func:`ring_phi_slice`: the one phi slice of both. phi (eq 27) over
  the plane for robot 0 with the other robots placed on the sweet-spot ring
  ``||q_j - x|| = r_s`` around the target's start, evenly spaced. There their terms of J (eq 14)
  vanish, so robot 0's own ring of minima shows. With the other robots at their starts (far
  from the target), their terms keep J large and phi close to 1 everywhere: a flat picture.
  With one robot the slice is the paper's Fig. 2 itself.
* :func:`simulated_trajectories` and :func:`plot_report_trajectories`: a few Monte Carlo runs
  from mixed starts with the workspace's ``[simulation]`` settings. They are computed through
  the simulator's public functions, and drawn with the simulator's figure (starts, ends,
  target path, SNR threshold contour, virtual obstacles, R').
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from canav_verify._mpltext import plain
from canav_verify.channel import compute_snr_map
from canav_verify.channel.comm_noise import sigma2_at
from canav_verify.errors import CanavError
from canav_verify.report.landscape import phi_slice, plot_phi_slice
from canav_verify.report.scene import Scene
from canav_verify.simulate.montecarlo import monte_carlo
from canav_verify.simulate.plots import plot_trajectories
from canav_verify.simulate.system import build_system
from canav_verify.workspace import Workspace

__all__ = ["ring_workspace", "ring_phi_slice", "landscape_caption", "simulated_trajectories",
           "plot_report_trajectories"]

_TRIES = 12  # rotations of the ring placement tried (30 degrees apart)


def _clear(p, r, effective: dict) -> bool:
    c = effective["center"]
    if math.dist(p, c) + r >= float(effective["radius"]):
        return False
    return all(math.dist(p, o["center"]) > r + float(o["radius"])
               for o in effective.get("obstacles", ()))


def ring_workspace(ws: Workspace, effective: dict) -> tuple[Workspace, str]:
    """``ws`` with robots ``1..N-1`` moved onto the sweet-spot ring of the target's start.

    Robot ``j`` sits at angle ``a0 + 2 pi j / N`` on the ring (``a0`` from the target towards
    robot 0's start, rotated by 30 degrees until every placed robot is clear of the model's discs
    ``M'`` and inside ``R'``). Returns the workspace and a phrase saying where the other robots
    are (their starts when no placement fits, or with one robot).
    """
    N = ws.n_robots
    if N == 1:
        return ws, "one robot"
    x = np.asarray(ws.target.start, dtype=float)
    r_s = float(ws.sensing.r_s)
    p0 = np.asarray(ws.robots[0].start, dtype=float) - x
    a0 = math.atan2(p0[1], p0[0])
    for k in range(_TRIES):
        a = a0 + k * math.pi / 6
        pts = [x + r_s * np.array([math.cos(a + 2 * math.pi * j / N),
                                   math.sin(a + 2 * math.pi * j / N)]) for j in range(1, N)]
        if not all(_clear(p, ws.robots[j].radius, effective) for j, p in enumerate(pts, 1)):
            continue
        d = ws.to_dict()
        for j, p in enumerate(pts, 1):
            d["robots"][j]["start"] = [float(p[0]), float(p[1])]
        try:
            return Workspace.from_dict(d), "the other robots on the sweet-spot ring of the target"
        except CanavError:
            continue
    return ws, "the other robots at their starts"


def ring_phi_slice(ws: Workspace, effective: dict, *, resolution: int = 161):
    """``(PhiSlice, where)``: :func:`~canav_verify.report.landscape.phi_slice` of
    :func:`ring_workspace`, and where the other robots are."""
    wr, where = ring_workspace(ws, effective)
    sl = phi_slice(wr, effective, resolution=resolution)
    if wr is not ws:
        sl = dataclasses.replace(sl, fixed_label="other robots (on the target's ring)")
    return sl, where


def landscape_caption(ws: Workspace, where: str) -> str:
    """The caption of the ring slice."""
    return (f"φ (eq 27) for robot 0 over the plane ({where}; there their terms of J vanish, so "
            f"robot 0's ring of minima shows instead of a flat φ ≈ 1), the target at its start, "
            f"κ = {ws.navigation.kappa:g}; grey: outside the free space; dashed ring: "
            "||q_0 − x|| = r_s")


def simulated_trajectories(ws: Workspace, *, runs: int = 6, seed: int | None = None):
    """``(MonteCarloResult, System)``: ``runs`` runs from mixed starts with the workspace's
    ``[simulation]`` law, gains and horizon (trajectories stored)."""
    system = build_system(ws)
    res = monte_carlo(system, runs=runs, seed=seed, starts="mixed", store=True)
    return res, system


def plot_report_trajectories(ws: Workspace, *, runs=6, seed: int | None = None):
    """The trajectory figure of :func:`simulated_trajectories` (the paper's Figs. 3-5);
    ``runs``: how many, or an already simulated ``(MonteCarloResult, System)``."""
    res, system = (runs if isinstance(runs, tuple)
                   else simulated_trajectories(ws, runs=runs, seed=seed))
    return plot_trajectories(res, system, figsize=(7.3, 5.1))  # legible at the PDF's width


def plot_noise_variance(ws: Workspace, trajectories, *, resolution: int = 121):
    """eq 51's noise variance ``sigma^2(q)`` (log10, the full channel model: the seeded SNR map)
    over the workspace with the robots' trajectories (``trajectories``: ``(MonteCarloResult,
    System)`` of :func:`simulated_trajectories`)."""
    res, system = trajectories
    snr_map = compute_snr_map(ws)
    c, R = ws.workspace.center, ws.workspace.radius
    gx = np.linspace(c[0] - R, c[0] + R, resolution)
    gy = np.linspace(c[1] - R, c[1] + R, resolution)
    X, Y = np.meshgrid(gx, gy)
    with np.errstate(all="ignore"):
        s2 = sigma2_at(ws, X, Y, snr_map=snr_map)
        v = np.log10(np.where(s2 > 0, s2, np.nan))
    v[np.hypot(X - c[0], Y - c[1]) > R] = np.nan

    def background(fig, ax):
        im = ax.pcolormesh(gx, gy, v, cmap="magma", shading="nearest", zorder=0)
        fig.colorbar(im, ax=ax, shrink=0.8, label="log10 σ² (eq 51)")

    return plot_trajectories(res, system, figsize=(7.3, 5.6), background=background,
                             title=f"{ws.name}: noise variance σ²(q) and {len(res.runs)} runs")


def phi_landscape_figure(ws: Workspace, effective: dict):
    """The simulator's ``phi_landscape.png`` (the paper's Fig. 2): :func:`ring_phi_slice` drawn
    over the certificate-style scene (passed to :func:`canav_verify.simulate.run.write_outputs`
    by the command line)."""
    sl, where = ring_phi_slice(ws, effective)
    fig = plot_phi_slice(sl, Scene.from_certificate(ws, effective))
    fig.suptitle(f"{plain(ws.name or 'workspace')}: φ for robot 0, {where}", fontsize=10)
    return fig
