"""The deployment as drawn in every figure of the report, in the workspace file's frame.

:class:`Scene` is built from a certificate alone (its echoed ``workspace`` and its
``effective_workspace``), so a report shows exactly the geometry that was certified: the
workspace disc, the effective disc ``R'``, the real obstacles, the ``M'`` discs the model uses
(real and virtual, eq 13), the robots at their starts, the base station and the target region.
:func:`draw_scene` draws it on a matplotlib axes.
"""

from __future__ import annotations

from dataclasses import dataclass

from matplotlib import patheffects
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from canav_verify._mpltext import plain  # noqa: F401 (re-exported: used by report modules)
from canav_verify.errors import ArgumentError
from canav_verify.report._format import fmt_xy

__all__ = ["Disc", "Scene", "Witness", "draw_scene", "robot_color", "finish_axes", "plain"]

_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
           "tab:olive", "tab:cyan")


def robot_color(i: int) -> str:
    """The colour of robot ``i`` in every figure."""
    return _COLORS[i % len(_COLORS)]


@dataclass(frozen=True)
class Disc:
    """A disc ``center``, ``radius`` with an optional ``name`` and ``source``."""

    center: tuple[float, float]
    radius: float
    name: str = ""
    source: str = ""


@dataclass(frozen=True)
class Witness:
    """A configuration from the certificate: robot positions ``q`` and target ``x`` (file frame).

    ``x`` is ``None`` for quantities that do not depend on the target.
    """

    q: tuple[tuple[float, float], ...]
    x: tuple[float, float] | None = None

    @classmethod
    def from_dict(cls, d) -> Witness | None:
        """From a certificate's ``{"q": [[x, y], ...], "x": [x, y] or null}`` (or ``None``)."""
        if d is None:
            return None
        q = tuple((float(p[0]), float(p[1])) for p in d.get("q") or ())
        x = d.get("x")
        return cls(q, None if x is None else (float(x[0]), float(x[1])))

    def text(self, names=()) -> str:
        """``a (x, y), b (x, y); x (x, y)`` with 4 significant digits."""
        parts = [f"{names[i] if i < len(names) else f'q{i}'} {fmt_xy(p)}"
                 for i, p in enumerate(self.q)]
        s = ", ".join(parts)
        if self.x is not None:
            s += f"; x {fmt_xy(self.x)}"
        return s


def _disc(d, name="", source="") -> Disc:
    return Disc((float(d["center"][0]), float(d["center"][1])), float(d["radius"]),
                str(d.get("name", name) or name), str(d.get("source", source) or source))


@dataclass(frozen=True)
class Scene:
    """Geometry of one deployment (file frame, metres).

    Attributes
    ----------
    name : str
    workspace, effective : Disc
        The workspace disc and the effective disc ``R'`` after the channel step.
    real_obstacles : tuple of Disc
    model_obstacles : tuple of Disc
        The ``M'`` discs of the model (real and virtual, eq 13).
    virtual_obstacles : tuple of Disc
    robots : tuple of Disc
        The robots at their starts (name, radius).
    base_station, target_start : (float, float)
    target_region : Disc
    r_s : float
        Sweet-spot radius (eq 5): ``||q_j - x|| = r_s`` is the ring of minima of J.
    """

    name: str
    workspace: Disc
    effective: Disc
    real_obstacles: tuple[Disc, ...]
    model_obstacles: tuple[Disc, ...]
    virtual_obstacles: tuple[Disc, ...]
    robots: tuple[Disc, ...]
    base_station: tuple[float, float]
    target_start: tuple[float, float]
    target_region: Disc
    r_s: float

    @classmethod
    def from_certificate(cls, ws, effective: dict) -> Scene:
        """The scene of a validated workspace and a certificate's ``effective_workspace``."""
        try:
            eff = Disc((float(effective["center"][0]), float(effective["center"][1])),
                       float(effective["radius"]), "R'")
            model_obs = tuple(_disc(o) for o in effective.get("obstacles", ()))
            virtual = tuple(_disc(o, source="virtual")
                            for o in effective.get("virtual_obstacles", ()))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ArgumentError(f"certificate.effective_workspace: malformed ({exc})") from None
        reg = ws.target.region
        return cls(
            name=ws.name or "workspace",
            workspace=Disc(tuple(map(float, ws.workspace.center)), float(ws.workspace.radius)),
            effective=eff,
            real_obstacles=tuple(Disc(tuple(map(float, o.center)), float(o.radius), o.name)
                                 for o in ws.obstacles),
            model_obstacles=model_obs, virtual_obstacles=virtual,
            robots=tuple(Disc(tuple(map(float, r.start)), float(r.radius), r.name)
                         for r in ws.robots),
            base_station=tuple(map(float, ws.base_station.position)),
            target_start=tuple(map(float, ws.target.start)),
            target_region=Disc(tuple(map(float, reg.center)), float(reg.radius)),
            r_s=float(ws.sensing.r_s),
        )

    @property
    def effective_differs(self) -> bool:
        """Whether the effective disc is not the workspace disc."""
        return (abs(self.effective.radius - self.workspace.radius) > 1e-9
                or self.effective.center != self.workspace.center)


def draw_scene(ax, scene: Scene, *, robots: bool = True, labels: bool = True,
               light: bool = False) -> list:
    """Draw ``scene`` on ``ax``; returns legend handles.

    Parameters
    ----------
    robots : bool
        Draw the robots at their starts.
    labels : bool
        Write the names of the obstacles and robots.
    light : bool
        Fainter obstacles (for figures that draw something else on top).
    """
    h = []
    W = scene.workspace
    ax.add_patch(Circle(W.center, W.radius, fill=False, color="black", lw=1.3))
    h.append(Line2D([], [], color="black", lw=1.3, label=f"workspace R = {W.radius:g} m"))
    if scene.effective_differs:
        E = scene.effective
        ax.add_patch(Circle(E.center, E.radius, fill=False, color="deepskyblue", lw=2.0))
        h.append(Line2D([], [], color="deepskyblue", lw=2.0,
                        label=f"effective workspace R' = {E.radius:.4g} m"))
    alpha = 0.45 if light else 0.85
    for o in scene.real_obstacles:
        ax.add_patch(Circle(o.center, o.radius, facecolor=(0.45, 0.45, 0.45, alpha),
                            edgecolor="black", lw=0.6))
        if labels and o.name:
            _label_under(ax, o, scene)
    if scene.real_obstacles:
        h.append(Patch(facecolor=(0.45, 0.45, 0.45, alpha), edgecolor="black",
                       label="real obstacles"))
    for o in scene.model_obstacles:
        ax.add_patch(Circle(o.center, o.radius, fill=False, edgecolor="black", lw=0.9,
                            ls=(0, (4, 2))))
    if scene.model_obstacles:
        h.append(Line2D([], [], color="black", lw=0.9, ls=(0, (4, 2)),
                        label=f"model discs, M' = {len(scene.model_obstacles)} (eq 13)"))
    for o in scene.virtual_obstacles:
        ax.add_patch(Circle(o.center, o.radius, fill=False, edgecolor="magenta", lw=1.3))
    if scene.virtual_obstacles:
        h.append(Line2D([], [], color="magenta", lw=1.3,
                        label=f"virtual obstacles ({len(scene.virtual_obstacles)})"))
    reg = scene.target_region
    ax.add_patch(Circle(reg.center, reg.radius, facecolor=(1, 0, 0, 0.12), edgecolor="red",
                        lw=1.0, ls=":"))
    ax.add_patch(Circle(scene.target_start, scene.r_s, fill=False, edgecolor="red", lw=1.1,
                        ls="--"))
    ax.plot([scene.target_start[0]], [scene.target_start[1]], marker="*", color="red", ms=11,
            ls="none")
    h += [Line2D([], [], marker="*", color="red", ls="none", ms=9,
                 label="target start, target region"),
          Line2D([], [], color="red", lw=1.1, ls="--",
                 label=f"ring ||q - x|| = r_s = {scene.r_s:g} m (minima of J)")]
    ax.plot([scene.base_station[0]], [scene.base_station[1]], marker="^", color="black",
            markerfacecolor="gold", ms=10, ls="none")
    h.append(Line2D([], [], marker="^", color="black", markerfacecolor="gold", ls="none",
                    ms=8, label="base station"))
    if robots:
        for i, r in enumerate(scene.robots):
            col = robot_color(i)
            ax.add_patch(Circle(r.center, r.radius, facecolor=col, alpha=0.35, edgecolor=col,
                                lw=1.4))
            if labels:
                ax.annotate(plain(r.name), (r.center[0], r.center[1] + r.radius),
                            xytext=(0, 2), textcoords="offset points", ha="center",
                            va="bottom", fontsize=8, color=col,
                            annotation_clip=True).set_in_layout(False)
        h.append(Patch(facecolor="0.6", alpha=0.5, edgecolor="0.3", label="robots at start"))
    return h


def _label_under(ax, o: Disc, scene: Scene) -> None:
    """An obstacle's name in dark text under its disc (above it when the target's ring is
    below), with a white halo: never white text spilling past a small disc."""
    below = (o.center[0], o.center[1] - o.radius)
    tx, ty = scene.target_start
    under_ring = (abs(below[0] - tx) < scene.r_s + o.radius
                  and 0 < ty - (below[1] - 2 * scene.r_s) < 3 * scene.r_s)
    y, va, dy = ((o.center[1] + o.radius, "bottom", 2) if under_ring else (below[1], "top", -2))
    ax.annotate(plain(o.name), (o.center[0], y), xytext=(0, dy), textcoords="offset points",
                ha="center", va=va, fontsize=8, color="0.1", annotation_clip=True,
                path_effects=[patheffects.withStroke(linewidth=2.2, foreground="white")]
                ).set_in_layout(False)  # names never squeeze the axes


def finish_axes(ax, scene: Scene, *, pad: float = 0.04) -> None:
    """Equal aspect, limits on the workspace disc, axis labels."""
    cx, cy = scene.workspace.center
    R = scene.workspace.radius * (1 + pad)
    ax.set_xlim(cx - R, cx + R)
    ax.set_ylim(cy - R, cy + R)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.4)
