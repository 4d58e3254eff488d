"""Figures of the report built from its data: workspace, witnesses, trajectories, SNR map.

Computing and plotting are separate: every function takes data and returns a
``matplotlib.figure.Figure`` on an Agg canvas (no pyplot global state). The phi landscape is in
:mod:`.landscape`, the sweeps in :mod:`.sweeps`; the SNR map is the channel's own figure
(:func:`canav_verify.channel.plot_snr_map`) with the certificate's effective workspace.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from canav_verify.channel import compute_snr_map, plot_snr_map
from canav_verify.report.scene import (
    Scene,
    Witness,
    draw_scene,
    finish_axes,
    plain,
    robot_color,
)

__all__ = ["plot_workspace", "plot_witness", "plot_trajectories_data", "plot_snr", "LEGEND_PT",
           "effective_view"]

LEGEND_PT = 9
"""Legend size (pt): figures are sized so that the PDF draws them at least at their own width
(:data:`canav_verify.report.pdf.FIGURE_WIDTH_MM`), and the HTML at least at 100 %."""


def _figure(figsize) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    fig.get_layout_engine().set(h_pad=0.08, w_pad=0.06)  # room around titles and legends
    FigureCanvasAgg(fig)
    return fig


def plot_workspace(scene: Scene, *, title: str | None = None, figsize=(6.3, 6.8)) -> Figure:
    """The deployment: robots at their starts, obstacles and their model discs, base station,
    target region, effective boundary."""
    fig = _figure(figsize)
    ax = fig.add_subplot()
    h = draw_scene(ax, scene)
    finish_axes(ax, scene)
    ax.set_title(plain(title) if title else
                 f"{plain(scene.name)}: N = {len(scene.robots)} robot(s), "
                 f"M' = {len(scene.model_obstacles)} obstacle disc(s)", fontsize=10, pad=8)
    fig.legend(handles=h, loc="outside lower center", ncol=2, fontsize=LEGEND_PT, frameon=False)
    return fig


def _draw_witness(ax, scene: Scene, w: Witness) -> None:
    for i, p in enumerate(w.q):
        r = scene.robots[i].radius if i < len(scene.robots) else 0.0
        col = robot_color(i)
        ax.add_patch(Circle(p, r, facecolor=col, alpha=0.55, edgecolor=col, lw=1.5))
        ax.plot([p[0]], [p[1]], marker="+", color="black", ms=6)
        name = scene.robots[i].name if i < len(scene.robots) else f"q{i}"
        ax.annotate(plain(name), (p[0], p[1] + r), xytext=(0, 2), textcoords="offset points",
                    ha="center", va="bottom", fontsize=8, color=col,
                    annotation_clip=True).set_in_layout(False)  # a long name: no layout collapse
        if w.x is not None:
            ax.plot([p[0], w.x[0]], [p[1], w.x[1]], color=col, lw=0.6, ls=":")
    if w.x is not None:
        ax.plot([w.x[0]], [w.x[1]], marker="X", color="crimson", ms=9, ls="none")
        ax.add_patch(Circle(w.x, scene.r_s, fill=False, edgecolor="crimson", lw=0.9, ls="-."))


def _zoom_box(scene: Scene, w: Witness) -> tuple[float, float, float]:
    """Centre and half-width of a square around the witness robots (and target)."""
    pts = [np.array(p) for p in w.q]
    rad = [scene.robots[i].radius if i < len(scene.robots) else 0.0 for i in range(len(w.q))]
    if w.x is not None:
        pts.append(np.array(w.x))
        rad.append(scene.r_s)
    lo = np.min([p - r for p, r in zip(pts, rad, strict=True)], axis=0)
    hi = np.max([p + r for p, r in zip(pts, rad, strict=True)], axis=0)
    c = (lo + hi) / 2
    half = max(float(np.max(hi - lo)) / 2 * 1.35, 2.0)
    return float(c[0]), float(c[1]), half


def plot_witness(scene: Scene, w: Witness, *, title: str = "",
                 figsize=(7.3, 4.6)) -> Figure:
    """A witness configuration: whole workspace (left) and a zoom on it (right).

    Robots at ``w.q`` with their discs, the target ``w.x`` (a cross) with its sweet-spot ring.
    """
    fig = _figure(figsize)
    axes = [fig.add_subplot(1, 2, k) for k in (1, 2)]
    for ax in axes:
        h = draw_scene(ax, scene, robots=False, labels=ax is axes[1], light=True)
        _draw_witness(ax, scene, w)
    finish_axes(axes[0], scene)
    cx, cy, half = _zoom_box(scene, w)
    axes[1].set_xlim(cx - half, cx + half)
    axes[1].set_ylim(cy - half, cy + half)
    axes[1].set_aspect("equal")
    axes[1].set_xlabel("x (m)")
    axes[1].grid(True, lw=0.3, alpha=0.4)
    axes[0].set_title("whole workspace", fontsize=9)
    axes[1].set_title("zoom on the witness", fontsize=9)
    h += [Line2D([], [], marker="o", color="0.4", ls="none", alpha=0.6,
                 label="robots at the witness q")]
    if w.x is not None:
        h += [Line2D([], [], marker="X", color="crimson", ls="none",
                     label="target at the witness x"),
              Line2D([], [], color="crimson", lw=0.9, ls="-.", label="r_s ring around x")]
    if title:
        fig.suptitle(plain(title), fontsize=10)
    fig.legend(handles=h, loc="outside lower center", ncol=3, fontsize=LEGEND_PT, frameon=False)
    return fig


def plot_trajectories_data(scene: Scene, traj, *, max_runs: int = 20, title: str = "",
                           figsize=(6.3, 6.8)) -> Figure:
    """Robot and target paths from sampled trajectories (file frame): empty squares at the
    starts, filled ones at the ends (the paper's Figs. 3-5)."""
    fig = _figure(figsize)
    ax = fig.add_subplot()
    h = draw_scene(ax, scene, robots=False, light=True)
    q, x = traj.q, traj.x
    n = min(max_runs, q.shape[0])
    alpha = 1.0 if n == 1 else max(0.25, 1.0 / math.sqrt(n))
    for r in range(n):
        ok = np.all(np.isfinite(q[r]), axis=(1, 2))
        if not ok.any():
            continue
        okx = np.all(np.isfinite(x[r]), axis=1)
        ax.plot(x[r, okx, 0], x[r, okx, 1], color="red", lw=0.9, alpha=alpha)
        for i in range(q.shape[2]):
            col = robot_color(i)
            qi = q[r, ok, i]
            ax.plot(qi[:, 0], qi[:, 1], color=col, lw=1.2, alpha=alpha)
            ax.plot(*qi[0], marker="s", mfc="white", mec=col, ms=6, mew=1.3)
            ax.plot(*qi[-1], marker="s", color=col, ms=6)
    for i, rob in enumerate(scene.robots):
        h.append(Line2D([], [], color=robot_color(i), lw=1.2, label=f"robot {plain(rob.name)}"))
    h += [Line2D([], [], marker="s", mfc="white", mec="0.3", ls="none", label="start"),
          Line2D([], [], marker="s", color="0.3", ls="none", label="end"),
          Line2D([], [], color="red", lw=0.9, label="target path")]
    finish_axes(ax, scene)
    ax.set_title(plain(title or f"{n} of {q.shape[0]} run(s)"), fontsize=10)
    fig.legend(handles=h, loc="outside lower center", ncol=2, fontsize=LEGEND_PT, frameon=False)
    return fig


def effective_view(effective: dict) -> SimpleNamespace:
    """The certificate's ``effective_workspace`` with the attributes the channel's figure
    reads (``center``, ``radius``, ``receiver``, real and virtual discs, ``excluded_real``,
    ``feasible``): the report draws the certified ``R'`` and ``M'``, it does not recompute
    them."""
    def discs(key):
        return tuple(SimpleNamespace(center=tuple(float(c) for c in o["center"]),
                                     radius=float(o["radius"]), name=str(o.get("name") or ""))
                     for o in effective.get(key, ()))
    return SimpleNamespace(
        center=tuple(float(c) for c in effective["center"]), radius=float(effective["radius"]),
        receiver=str(effective.get("receiver", "")), real_obstacles=discs("real_obstacles"),
        virtual_obstacles=discs("virtual_obstacles"),
        excluded_real=tuple(int(k) for k in effective.get("excluded_real", ())),
        feasible=bool(effective.get("feasible", True)))


def plot_snr(ws, effective: dict) -> Figure:
    """The SNR map of ``ws`` with its threshold contour and the certificate's effective
    workspace (the channel's own figure, :func:`~canav_verify.channel.plot_snr_map`).

    Only the SNR at the grid nodes is computed here, by the channel's public
    :func:`~canav_verify.channel.compute_snr_map` (seeded, so deterministic; the certificate does
    not store the grid); ``R'`` and the virtual discs are the certificate's.
    """
    title = (f"SNR map ({ws.channel.receiver}, threshold {ws.channel.threshold_db:g} dB) and "
             "effective workspace")
    return plot_snr_map(compute_snr_map(ws), effective_view(effective), ws, title=title,
                        figsize=(7.0, 6.4))
