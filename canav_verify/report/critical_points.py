"""The NF section's figure: critical points of phi found, with their Morse index, and the
undecided boxes, for a few target positions (issue 14 item 6).

Drawn from ``certificate.conditions.navigation`` only: its ``critical_points`` (found by the
NF search's seeded multi-start descent and Newton steps on psi, file frame: numerical
witnesses, never a sound side), its ``failure_witness`` (a proved local minimum, when NF
fails) and its ``undecided_boxes`` (boxes of ``(q, x)`` that the budget left open).
"""

from __future__ import annotations

from collections import Counter

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from canav_verify.report.scene import Scene, draw_scene, finish_axes, robot_color

__all__ = ["INDEX_STYLE", "critical_positions", "plot_critical_points"]

INDEX_STYLE = {0: ("v", "crimson", "index 0: local minimum"),
               1: ("o", "darkorange", "index 1: saddle"),
               2: ("s", "purple", "index ≥ 2: saddle")}
"""Marker, colour and legend label of a critical point by its Morse index (of hess psi)."""


def _style(index: int):
    return INDEX_STYLE[min(max(int(index), 0), 2)]


def _x(p) -> tuple[float, float]:
    return (round(float(p[0]), 9), round(float(p[1]), 9))


def critical_positions(nav, limit: int = 3) -> tuple[tuple[float, float], ...]:
    """The target positions with the most critical points found (at most ``limit``), the
    failure witness's first."""
    count = Counter(_x(cp["x"]) for cp in nav.critical_points)
    first = [_x(nav.failure_witness["x"])] if _witness_point(nav) else []
    rest = [x for x, _ in sorted(count.items(), key=lambda kv: (-kv[1], kv[0]))
            if x not in first]
    return tuple((first + rest)[:limit])


def _witness_point(nav):
    w = nav.failure_witness
    return w if isinstance(w, dict) and "q" in w and "x" in w else None


def _undecided(ax, nav, x, n_robots: int) -> bool:
    """Each robot's range of every undecided box whose target range holds ``x``."""
    drawn = False
    for b in nav.undecided_boxes:
        lo, hi = b.get("lo"), b.get("hi")
        if not lo or not hi or len(lo) < n_robots + 1:
            continue
        xl, xh = lo[n_robots], hi[n_robots]
        if not (xl[0] <= x[0] <= xh[0] and xl[1] <= x[1] <= xh[1]):
            continue
        for i in range(n_robots):
            ax.add_patch(Rectangle((lo[i][0], lo[i][1]), hi[i][0] - lo[i][0],
                                   hi[i][1] - lo[i][1], facecolor=(0.2, 0.2, 0.2, 0.12),
                                   edgecolor=robot_color(i), lw=0.8, hatch="////"))
            drawn = True
    return drawn


def plot_critical_points(scene: Scene, nav, *, figsize=(7.3, 3.9)) -> Figure | None:
    """One panel per target position (:func:`critical_positions`): each critical point found
    at that position (one marker per robot, by Morse index, a thin line joining a team's
    robots), the proved local minimum when NF fails (a larger marker), and the undecided boxes.
    ``None`` when there is nothing to draw."""
    xs = critical_positions(nav)
    if not xs:
        return None
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    n = len(scene.robots)
    seen, undecided = set(), False
    witness = _witness_point(nav)
    for k, x in enumerate(xs):
        ax = fig.add_subplot(1, len(xs), k + 1)
        draw_scene(ax, scene, robots=False, labels=False, light=True)
        undecided |= _undecided(ax, nav, x, n)
        points = [cp for cp in nav.critical_points if _x(cp["x"]) == x]
        for cp in points:
            marker, color, _ = _style(cp["index"])
            seen.add(min(max(int(cp["index"]), 0), 2))
            q = cp["q"]
            if len(q) > 1:
                ax.plot([p[0] for p in q], [p[1] for p in q], color=color, lw=0.6, alpha=0.7)
            for i, p in enumerate(q):
                ax.plot([p[0]], [p[1]], marker=marker, ms=6, mfc=color,
                        mec=robot_color(i), mew=1.2, ls="none")
        if witness is not None and _x(witness["x"]) == x:
            for p in witness["q"]:
                ax.plot([p[0]], [p[1]], marker="v", ms=11, mfc="none", mec="crimson", mew=2)
        ax.plot([x[0]], [x[1]], marker="X", color="red", ms=8, ls="none")
        finish_axes(ax, scene)
        ax.set_title(f"x = ({x[0]:.4g}, {x[1]:.4g}): {len(points)} found", fontsize=9)
        if k:
            ax.set_ylabel("")
    handles = [Line2D([], [], marker=INDEX_STYLE[i][0], color=INDEX_STYLE[i][1], ls="none",
                      label=INDEX_STYLE[i][2]) for i in sorted(seen)]
    handles.append(Line2D([], [], marker="X", color="red", ls="none", label="target x"))
    if witness is not None:
        handles.append(Line2D([], [], marker="v", mfc="none", mec="crimson", mew=2, ls="none",
                              ms=10, label="proved local minimum (NF fails)"))
    if undecided:
        handles.append(Patch(facecolor=(0.2, 0.2, 0.2, 0.12), edgecolor="0.3", hatch="////",
                             label="undecided boxes (each robot's range)"))
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=9,
               frameon=False)
    return fig
