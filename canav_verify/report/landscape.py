"""The phi landscape of a single-robot slice (like the paper's Fig. 2).

phi (eq 27) over the plane for robot 0, the other robots fixed at their starts and the target at
its start, from the log-space evaluator generated from the SymPy model
(:class:`~canav_verify.symbolic.logphi.LogPhiEvaluator`) of the certificate's effective workspace.
phi is NaN outside the free space. The dashed ring ``||q_0 - x|| = r_s`` is where robot 0's term
of J (eq 14) vanishes: the ring of minima of the paper's Fig. 2. With other robots far from the
target their terms keep J large and phi close to 1, so the colour scale spans the values present.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator, ScalarFormatter

from canav_verify.pipeline import model_spec_for
from canav_verify.report.scene import Scene, draw_scene, finish_axes, robot_color
from canav_verify.symbolic.logphi import LogPhiEvaluator
from canav_verify.symbolic.model import build_model

__all__ = ["PhiSlice", "phi_slice", "plot_phi_slice", "surface_window"]


@dataclass(frozen=True)
class PhiSlice:
    """phi for robot 0 over a grid (file frame).

    Attributes
    ----------
    xs, ys : ndarray (n,)
        Grid coordinates.
    phi : ndarray (n, n)
        phi at ``(xs[j], ys[i])`` in ``phi[i, j]``; NaN outside the free space.
    kappa : float
    target : (float, float)
    fixed : tuple of (float, float)
        The other robots' positions.
    """

    xs: np.ndarray
    ys: np.ndarray
    phi: np.ndarray
    kappa: float
    target: tuple[float, float]
    fixed: tuple
    fixed_label: str = "other robots (fixed at start)"


def _effective(effective: dict):
    return SimpleNamespace(
        center=tuple(float(c) for c in effective["center"]), radius=float(effective["radius"]),
        obstacles=tuple(SimpleNamespace(center=tuple(float(c) for c in o["center"]),
                                        radius=float(o["radius"]))
                        for o in effective.get("obstacles", ())))


@lru_cache(maxsize=8)
def _evaluator(spec):
    """The log-space phi evaluator of a (frozen, hashable) ModelSpec, compiled once."""
    return LogPhiEvaluator(build_model(spec))


def phi_slice(ws, effective: dict, *, resolution: int = 161) -> PhiSlice:
    """Evaluate phi for robot 0 over the effective disc, the others at their starts.

    Parameters
    ----------
    ws : Workspace
    effective : dict
        The certificate's ``effective_workspace`` (the model's ``R'`` and ``M'`` discs).
    resolution : int
        Grid points per axis.
    """
    eff = _effective(effective)
    ev = _evaluator(model_spec_for(ws, eff))
    c = np.asarray(eff.center, dtype=float)
    R = eff.radius
    g = np.linspace(-R, R, int(resolution))
    X, Y = np.meshgrid(g, g)
    starts = np.array([r.start for r in ws.robots], dtype=float) - c
    q = np.tile(starts.reshape(1, -1), (X.size, 1))
    q[:, 0], q[:, 1] = X.ravel(), Y.ravel()
    x = np.asarray(ws.target.start, dtype=float) - c
    res = ev(q, x, kappa=float(ws.navigation.kappa))
    with np.errstate(invalid="ignore", over="ignore", under="ignore"):
        phi = np.where(res.inside, np.exp(res.log_phi), np.nan).reshape(X.shape)
    fixed = tuple(tuple(map(float, r.start)) for r in ws.robots[1:])
    return PhiSlice(g + c[0], g + c[1], phi, float(ws.navigation.kappa),
                    tuple(map(float, ws.target.start)), fixed)


def surface_window(phi: np.ndarray, vmin: float, vmax: float) -> tuple[slice, slice, bool]:
    """Rows and columns of the grid that the 3-D surface shows, and whether that is a zoom.

    At a large kappa phi is flat (close to its maximum) except in a narrow well around the ring;
    a surface of the whole disc then draws the well's walls as vertical "curtains" in front of
    the plateau. The window is the bounding box of the cells below 98% of the range, padded by a
    quarter of its size; the whole grid when that covers more than 60% of either axis.
    """
    n_y, n_x = phi.shape
    with np.errstate(invalid="ignore"):
        low = np.isfinite(phi) & (phi < vmin + 0.98 * (vmax - vmin))
    if not low.any():
        return slice(0, n_y), slice(0, n_x), False
    rows, cols = np.flatnonzero(low.any(axis=1)), np.flatnonzero(low.any(axis=0))
    (r0, r1), (c0, c1) = (rows[0], rows[-1] + 1), (cols[0], cols[-1] + 1)
    pad = max(3, (max(r1 - r0, c1 - c0) + 3) // 4)
    r0, r1, c0, c1 = max(0, r0 - pad), min(n_y, r1 + pad), max(0, c0 - pad), min(n_x, c1 + pad)
    if r1 - r0 > 0.6 * n_y or c1 - c0 > 0.6 * n_x:
        return slice(0, n_y), slice(0, n_x), False
    return slice(r0, r1), slice(c0, c1), True


def plot_phi_slice(sl: PhiSlice, scene: Scene, *, figsize=(7.3, 4.9)) -> Figure:
    """Surface (left) and top view (right) of a :class:`PhiSlice`.

    The colour scale spans the values present (phi lies in [0, 1]; with other robots away from
    the target it stays close to 1 and a [0, 1] scale would hide the landscape). The surface
    zooms on the well when phi is flat elsewhere (:func:`surface_window`).
    """
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    Z = np.ma.masked_invalid(sl.phi)
    finite = sl.phi[np.isfinite(sl.phi)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if vmax - vmin < 1e-12:
        vmin, vmax = vmin - 0.5e-12, vmax + 0.5e-12
    X, Y = np.meshgrid(sl.xs, sl.ys)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    rows, cols, zoom = surface_window(sl.phi, vmin, vmax)
    step = max(1, max(rows.stop - rows.start, cols.stop - cols.start) // 60)
    win = (slice(rows.start, rows.stop, step), slice(cols.start, cols.stop, step))
    ax3.plot_surface(X[win], Y[win], Z[win], cmap="viridis",
                     vmin=vmin, vmax=vmax, linewidth=0, antialiased=False, rasterized=True)
    ax3.set_zlim(vmin, vmax)
    ax3.set_xlabel("x (m)", fontsize=9)
    ax3.set_ylabel("y (m)", fontsize=9)
    ax3.set_zlabel("φ", fontsize=10, labelpad=2)
    ax3.set_box_aspect(None, zoom=0.8)  # room for the z-axis label inside the figure
    ax3.tick_params(labelsize=7, pad=0)
    ax3.zaxis.set_major_formatter(ScalarFormatter(useOffset=False))
    ax3.view_init(elev=38, azim=-120)
    ax3.set_title("φ(q, x) for robot 0 (eq 27)" + (", near the target" if zoom else ""),
                  fontsize=9)
    ax = fig.add_subplot(1, 2, 2)
    levels = MaxNLocator(nbins=20).tick_values(vmin, vmax)
    cf = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
    cf.set_rasterized(True)
    cb = fig.colorbar(cf, ax=ax, shrink=0.9, ticks=MaxNLocator(nbins=8),
                      format=ScalarFormatter(useOffset=False))
    cb.set_label("φ", fontsize=9)
    cb.ax.tick_params(labelsize=7)
    h = draw_scene(ax, scene, robots=False, labels=False, light=True)
    for i, p in enumerate(sl.fixed, start=1):
        r = scene.robots[i]
        ax.add_patch(Circle(p, r.radius, facecolor=robot_color(i), edgecolor="white", lw=0.8))
    if sl.fixed:
        h.append(Line2D([], [], marker="o", color="0.3", ls="none", label=sl.fixed_label))
    finish_axes(ax, scene)
    ax.set_facecolor("0.85")
    ax.set_title(f"top view: κ = {sl.kappa:g}, target at ({sl.target[0]:g}, {sl.target[1]:g})",
                 fontsize=9)
    fig.legend(handles=h, loc="outside lower center", ncol=2, fontsize=9, frameon=False)
    return fig
