"""Figures of the simulator: trajectories (the paper's Figs. 3-5) and the phi landscape (Fig. 2).

Computing and plotting are separate: the functions take computed results and return a
``matplotlib.figure.Figure`` on an Agg canvas (no pyplot global state). The landscape's values
come from the generated log-space evaluator of a one-robot model of the same effective workspace.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from canav_verify._mpltext import plain
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.logphi import LogPhiEvaluator
from canav_verify.symbolic.model import build_model

__all__ = ["plot_trajectories", "plot_phi_landscape", "phi_landscape"]

_ROBOT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:brown", "tab:pink", "tab:olive")


def _scene(ax, system, handles):
    """Workspace, effective boundary, real and virtual obstacles, SNR contour, base station."""
    ws = system.workspace
    eff = system.prepared.effective
    c, R = ws.workspace.center, ws.workspace.radius
    ax.add_patch(Circle(c, R, fill=False, color="black", lw=1.3))
    handles.append(Line2D([], [], color="black", lw=1.3, label=f"workspace (R = {R:g} m)"))
    Re = float(eff.radius)
    if abs(Re - R) > 1e-9 or tuple(eff.center) != tuple(c):
        ax.add_patch(Circle(eff.center, Re, fill=False, color="black", lw=1.0, ls="--"))
        handles.append(Line2D([], [], color="black", lw=1.0, ls="--",
                              label=f"effective boundary (R' = {Re:.3g} m)"))
    for ob in ws.obstacles:
        ax.add_patch(Circle(ob.center, ob.radius, color="0.45", alpha=0.9, lw=0))
    if ws.obstacles:
        handles.append(Patch(color="0.45", label="obstacles"))
    virtual = [o for o in eff.obstacles if getattr(o, "is_virtual", False)]
    for o in virtual:
        ax.add_patch(Circle(o.center, o.radius, fill=False, color="tab:purple", lw=1.3, ls="--"))
    absorbed = [o for o in eff.obstacles if getattr(o, "source", "real") == "merged"]
    if virtual:
        handles.append(Line2D([], [], color="tab:purple", lw=1.3, ls="--",
                              label="virtual obstacle discs" + (" (incl. merged)" if absorbed
                                                                else "")))
    m = system.snr_map
    if m is not None and getattr(m, "enabled", False):
        vals = np.where(np.isfinite(m.values), m.values, np.nan)
        thr = system.threshold_db
        xx, yy = np.meshgrid(m.x, m.y)
        out = np.hypot(xx - c[0], yy - c[1]) > R
        vals = np.where(out, np.nan, vals)
        with np.errstate(invalid="ignore"):
            if np.nanmin(vals) < thr < np.nanmax(vals):
                ax.contour(m.x, m.y, vals, levels=[thr], colors="tab:red", linewidths=1.4,
                           linestyles=":")
                handles.append(Line2D([], [], color="tab:red", lw=1.4, ls=":",
                                      label=f"SNR = {thr:g} dB (threshold, eq 10)"))
    bs = ws.base_station.position
    ax.plot(*bs, marker="^", color="black", ms=9, ls="none")
    handles.append(Line2D([], [], marker="^", color="black", ls="none", label="base station"))
    reg = ws.target.region
    ax.add_patch(Circle(reg.center, reg.radius, fill=False, color="tab:red", lw=0.8))


def plot_trajectories(result, system, *, max_runs: int = 20, title: str | None = None,
                      figsize=(10.6, 7.4), background=None) -> Figure:
    """Robot and target trajectories of a Monte Carlo result (file frame).

    Empty squares mark the starts and filled ones the final positions (as in the paper's
    Figs. 3-5); the robots' discs are drawn at the end of the first run.

    Parameters
    ----------
    result : MonteCarloResult
        With stored trajectories.
    system : System
    max_runs : int
        Draw at most this many runs (the first ones).
    background : callable, optional
        ``background(fig, ax)`` draws under the scene (e.g. a noise-variance map).
    """
    traj = result.trajectories
    if traj is None:
        raise ArgumentError("result: has no stored trajectories (run with store=True)")
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if background is not None:
        background(fig, ax)
    handles = []
    _scene(ax, system, handles)
    ws = system.workspace
    q, x = traj["q"], traj["x"]
    n_show = min(max_runs, q.shape[0])
    alpha = 1.0 if n_show == 1 else max(0.25, 1.0 / math.sqrt(n_show))
    for r in range(n_show):
        ok = np.all(np.isfinite(q[r]), axis=(1, 2))
        ax.plot(x[r, :, 0], x[r, :, 1], color="tab:red", lw=0.9, alpha=alpha)
        for i in range(ws.n_robots):
            col = _ROBOT_COLORS[i % len(_ROBOT_COLORS)]
            qi = q[r, ok, i]
            ax.plot(qi[:, 0], qi[:, 1], color=col, lw=1.2, alpha=alpha)
            ax.plot(*qi[0], marker="s", mfc="white", mec=col, ms=7, mew=1.5)
            ax.plot(*qi[-1], marker="s", color=col, ms=7)
            if r == 0:
                ax.add_patch(Circle(qi[-1], ws.robots[i].radius, color=col, alpha=0.25, lw=0))
        ax.plot(*x[r, -1], marker="*", color="tab:red", ms=11)
    for i, rob in enumerate(ws.robots):
        handles.append(Line2D([], [], color=_ROBOT_COLORS[i % len(_ROBOT_COLORS)], lw=1.2,
                              label=f"robot {plain(rob.name)}"))
    handles += [
        Line2D([], [], marker="s", mfc="white", mec="0.3", ls="none", label="start"),
        Line2D([], [], marker="s", color="0.3", ls="none", label="end"),
        Line2D([], [], color="tab:red", lw=0.9, marker="*", ms=9, label="target (path, end)"),
    ]
    c, R = ws.workspace.center, ws.workspace.radius
    ax.set_xlim(c[0] - 1.04 * R, c[0] + 1.04 * R)
    ax.set_ylim(c[1] - 1.04 * R, c[1] + 1.04 * R)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    s = result.summary()
    law = result.runs[0].law if result.runs else ""
    name = plain(ws.name or "workspace")
    ax.set_title(plain(title) if title else
                 f"{name}: {n_show} of {s['runs']} run(s), {s['collisions']} collision(s), "
                 f"{s['reached_Fd']} reached F_d\n{law}", fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8.5,
              framealpha=0.9, borderaxespad=0.0)
    return fig


def _single_robot_system(system):
    """A one-robot model of the same effective workspace (robot 0), for the landscape."""
    spec = system.prepared.spec
    one = dataclasses.replace(spec, n_robots=1, robot_radii=spec.robot_radii[:1], d=1)
    return LogPhiEvaluator(build_model(one))


def phi_landscape(system, *, x=None, resolution: int = 181, kappa: float | None = None,
                  center=None, half_width: float | None = None):
    """phi over a square of the plane for one robot (robot 0) and a fixed target (file frame).

    Parameters
    ----------
    system : System
    x : array_like (2,), optional
        Target position (file frame; default the target's start).
    resolution : int
        Grid points per side.
    kappa : float, optional
        Default ``system.kappa``.
    center, half_width : optional
        The square (default: the effective workspace's bounding square).

    Returns
    -------
    X, Y : ndarray (n, n)
        Grid (file frame).
    phi : ndarray (n, n)
        phi (NaN where the robot's centre is outside the free space).
    x_target : ndarray (2,)
    """
    ws = system.workspace
    x_t = np.asarray(ws.target.start if x is None else x, dtype=float)
    ev = _single_robot_system(system)
    eff = system.prepared.effective
    c = np.asarray(eff.center if center is None else center, dtype=float)
    h = float(eff.radius if half_width is None else half_width)
    g = np.linspace(-h, h, resolution)
    X, Y = np.meshgrid(g + c[0], g + c[1])
    pts = system.to_model(np.stack([X.ravel(), Y.ravel()], axis=-1))
    res = ev(pts, system.to_model(x_t), kappa=system.kappa if kappa is None else kappa)
    with np.errstate(invalid="ignore"):
        phi = np.where(res.inside, np.exp(res.log_phi), np.nan).reshape(X.shape)
    return X, Y, phi, x_t


def _top_view(fig, ax, X, Y, phi, x_t, ws, *, title):
    Z = np.ma.masked_invalid(phi)
    cf = ax.contourf(X, Y, Z, levels=np.linspace(0, 1, 21), cmap="viridis")
    ax.contour(X, Y, Z, levels=[0.02, 0.1, 0.3, 0.6], colors="white", linewidths=0.6)
    r_s = ws.sensing.r_s
    ax.add_patch(Circle(x_t, r_s, fill=False, color="tab:red", ls="--", lw=1.2))
    ax.plot(*x_t, marker="*", color="tab:red", ms=11, ls="none")
    for ob in ws.obstacles:
        ax.add_patch(Circle(ob.center, ob.radius, color="0.45", lw=0))
    c, R = ws.workspace.center, ws.workspace.radius
    ax.add_patch(Circle(c, R, fill=False, color="black", lw=1.2))
    ax.set_aspect("equal")
    ax.set_xlim(X.min(), X.max())
    ax.set_ylim(Y.min(), Y.max())
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=10)
    return cf


def plot_phi_landscape(system, *, x=None, resolution: int = 181, kappa: float | None = None,
                       figsize=(15.5, 5.2)) -> Figure:
    """The paper's Fig. 2: phi of a single robot for a fixed target, with its ring of minima.

    Left: the surface over the workspace; middle: its top view (white where the robot's centre
    cannot be: beta' <= 0); right: a zoom on the target with the sweet-spot ring
    ``||q - x|| = r_s`` where ``J = 0`` (the minima).
    """
    ws = system.workspace
    k = system.kappa if kappa is None else kappa
    X, Y, phi, x_t = phi_landscape(system, x=x, resolution=resolution, kappa=k)
    r_s = ws.sensing.r_s
    Xz, Yz, phiz, _ = phi_landscape(system, x=x_t, resolution=resolution, kappa=k,
                                    center=x_t, half_width=max(3.0 * r_s, 1.0))
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    ax3.plot_surface(X, Y, np.ma.masked_invalid(phi), cmap="viridis", rstride=2, cstride=2,
                     linewidth=0, antialiased=True, vmin=0.0, vmax=1.0)
    ax3.set_zlim(0, 1.05)
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("phi")
    ax3.view_init(elev=38, azim=-120)
    ax3.set_title(f"phi (eq 27), one robot (r = {ws.robots[0].radius:g} m), kappa = {k:g}",
                  fontsize=10)
    ax = fig.add_subplot(1, 3, 2)
    _top_view(fig, ax, X, Y, phi, x_t, ws,
              title="top view (white: beta' <= 0; contours 0.02, 0.1, 0.3, 0.6)")
    axz = fig.add_subplot(1, 3, 3)
    cf = _top_view(fig, axz, Xz, Yz, phiz, x_t, ws, title="around the target")
    cb = fig.colorbar(cf, ax=[ax, axz], shrink=0.9)
    cb.set_label("phi")
    axz.legend(handles=[Line2D([], [], color="tab:red", ls="--",
                               label=f"ring of minima ||q - x|| = r_s = {r_s:g} m"),
                        Line2D([], [], marker="*", color="tab:red", ls="none",
                               label=f"target at ({x_t[0]:g}, {x_t[1]:g})")],
               loc="upper left", fontsize=8, framealpha=0.85)
    return fig
