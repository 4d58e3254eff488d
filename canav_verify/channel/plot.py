"""Figure of the SNR map and the effective workspace (like the paper's Figs. 3 and 5).

Computing and plotting are separate (python-control style): :func:`plot_snr_map` takes a computed
:class:`~canav_verify.channel.snrmap.SnrMap` (and optionally the
:class:`~canav_verify.channel.effective.EffectiveWorkspace`) and returns its figure. It uses the
object-oriented matplotlib API with the Agg canvas, so it never touches pyplot's global state.
"""

from __future__ import annotations

import numpy as np

from canav_verify._mpltext import plain
from canav_verify.channel.snrmap import UNDECIDED, UNSAFE, SnrMap

__all__ = ["plot_snr_map"]


def plot_snr_map(snr_map: SnrMap, effective=None, ws=None, *, title: str | None = None,
                 show_unsafe: bool | None = None, figsize=(8.6, 7.0)):
    """Plot the SNR map, its threshold contour, the unsafe cells and the obstacle discs.

    Parameters
    ----------
    snr_map : SnrMap
    effective : EffectiveWorkspace, optional
        Adds the virtual discs and the effective boundary ``R'``.
    ws : Workspace, optional
        Adds the robots' starts, the target region and the base station's label.
    title : str, optional
        Drawn literally (names are data: ``$`` does not start mathtext).
    show_unsafe : bool, optional
        Overlay the unsafe and undecided cells and the threshold contour; by default unless
        ``effective`` is for a communication-noise receiver (which has no threshold, eq 51).
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
    """
    # matplotlib is imported here, not at module import (it takes ~0.5 s; the checker and
    # certify load this package but never plot)
    from matplotlib import patheffects  # heavy: matplotlib, only for plots
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # heavy: matplotlib, only for plots
    from matplotlib.colors import ListedColormap  # heavy: matplotlib, only for plots
    from matplotlib.figure import Figure  # heavy: matplotlib, only for plots
    from matplotlib.lines import Line2D  # heavy: matplotlib, only for plots
    from matplotlib.patches import Circle, Patch  # heavy: matplotlib, only for plots

    outline = [patheffects.Stroke(linewidth=2.2, foreground="black"), patheffects.Normal()]
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x, y = snr_map.x, snr_map.y
    cx, cy = snr_map.center
    R = snr_map.radius
    thr = snr_map.threshold_db
    extent = (x[0], x[-1], y[0], y[-1])
    handles = []
    if show_unsafe is None:
        show_unsafe = effective is None or effective.receiver != "communication-noise"
    if snr_map.enabled:
        vals = np.where(np.isfinite(snr_map.values), snr_map.values, np.nan)
        im = ax.imshow(vals, origin="lower", extent=extent, cmap="viridis",
                       vmin=thr - 25.0, vmax=thr + 45.0, interpolation="nearest")
        cb = fig.colorbar(im, ax=ax, shrink=0.85, pad=0.01)
        cb.set_label("SNR at the nodes (dB)")
        if show_unsafe:
            cb.ax.axhline(thr, color="white", lw=1.5, ls="--")
    if snr_map.enabled and show_unsafe:
        state = snr_map.cell_state
        over = np.zeros(state.shape)
        over[state == UNSAFE] = 1
        over[state == UNDECIDED] = 2
        cmap = ListedColormap([(0, 0, 0, 0), (0.85, 0.1, 0.1, 0.55), (1.0, 0.6, 0.0, 0.6)])
        ax.imshow(over, origin="lower", extent=extent, cmap=cmap, vmin=0, vmax=2,
                  interpolation="nearest")
        handles += [Patch(color=(0.85, 0.1, 0.1, 0.55), label="unsafe cells (SNR < threshold)"),
                    Patch(color=(1.0, 0.6, 0.0, 0.6), label="undecided cells (count as unsafe)")]
        with np.errstate(invalid="ignore"):
            if np.nanmin(vals) < thr < np.nanmax(vals):
                cs = ax.contour(x, y, vals, levels=[thr], colors="white", linewidths=1.0,
                                linestyles="--")
                cs.set(path_effects=outline)
                handles.append(Line2D([], [], color="white", ls="--", path_effects=outline,
                                      label=f"threshold {thr:g} dB at the nodes (eq 10)"))
    if not snr_map.enabled:
        ax.set_facecolor((0.93, 0.96, 1.0))
        ax.text(cx, cy + 0.9 * R, "channel disabled: perfect link", ha="center", va="top")
    ax.add_patch(Circle((cx, cy), R, fill=False, color="black", lw=1.2))
    handles.append(Line2D([], [], color="black", lw=1.2, label=f"workspace R = {R:g} m"))
    real = effective.real_obstacles if effective is not None else ()
    if effective is None and ws is not None:
        real = ws.obstacles
    excluded = set(effective.excluded_real) if effective is not None else set()
    for k, o in enumerate(real):
        out = k in excluded
        ax.add_patch(Circle(o.center, o.radius, facecolor=(0.45, 0.45, 0.45, 0.4 if out else 0.85),
                            edgecolor="black", lw=0.8, hatch="///" if out else None))
        name = getattr(o, "name", "")
        if name:
            # report (issue 19): the name under the disc, dark on a white halo (no spill)
            ax.annotate(plain(name), (o.center[0], o.center[1] - o.radius), xytext=(0, -2),
                        textcoords="offset points", ha="center", va="top", fontsize=8,
                        color="0.1",
                        path_effects=[patheffects.withStroke(linewidth=2.2, foreground="white")])
    if len(real) > len(excluded):
        handles.append(Patch(facecolor=(0.45, 0.45, 0.45, 0.85), edgecolor="black",
                             label="real obstacles"))
    if excluded:
        handles.append(Patch(facecolor=(0.45, 0.45, 0.45, 0.4), edgecolor="black", hatch="///",
                             label="real obstacles beyond R' (dropped)"))
    if effective is not None:
        for o in effective.virtual_obstacles:
            ax.add_patch(Circle(o.center, o.radius, fill=False, edgecolor="magenta", lw=1.3))
        if effective.virtual_obstacles:
            handles.append(Line2D([], [], color="magenta", lw=1.3, marker="o", ls="none",
                                  markerfacecolor="none", markersize=9,
                                  label=f"virtual obstacle discs ({len(effective.virtual_obstacles)})"))
        if effective.radius < R:
            ax.add_patch(Circle(effective.center, effective.radius, fill=False,
                                edgecolor="deepskyblue", lw=2.2))
        handles.append(Line2D([], [], color="deepskyblue", lw=2.2,
                              label=f"effective workspace R' = {effective.radius:.4g} m"))
    bx, by = snr_map.channel.base
    ax.plot([bx], [by], marker="^", color="black", markerfacecolor="yellow", markersize=11,
            ls="none")
    handles.append(Line2D([], [], marker="^", color="black", markerfacecolor="yellow",
                          markersize=9, ls="none", label="base station"))
    if ws is not None:
        for rob in ws.robots:
            ax.add_patch(Circle(rob.start, rob.radius, fill=False, edgecolor="white", lw=1.5))
            ax.annotate(plain(rob.name), (rob.start[0], rob.start[1] + rob.radius + 0.8),
                        ha="center", fontsize=8, color="white")
        reg = ws.target.region
        ax.add_patch(Circle(reg.center, reg.radius, fill=False, edgecolor="red", lw=1.5,
                            ls=":"))
        ax.plot([ws.target.start[0]], [ws.target.start[1]], marker="*", color="red",
                markersize=12, ls="none")
        handles += [Line2D([], [], marker="o", color="white", markeredgecolor="black",
                           ls="none", markerfacecolor="none", label="robot starts"),
                    Line2D([], [], marker="*", color="red", ls="none", markersize=10,
                           label="target and its region")]
    pad = 0.04 * R
    ax.set_xlim(cx - R - pad, cx + R + pad)
    ax.set_ylim(cy - R - pad, cy + R + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is None:
        title = "SNR map, unsafe cells and effective workspace"
        if effective is not None and not effective.feasible:
            title += " (INFEASIBLE)"
    ax.set_title(plain(title, limit=120), fontsize=11)
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=9, frameon=False)
    return fig
