"""Figures of a sweep (matplotlib, Agg canvas; each function returns its figure or ``None``).

* :func:`plot_T`: T(delta, epsilon) of eq 32 against delta and epsilon, witness and sound sides
  (drawn by :func:`canav_verify.report.sweeps.plot_sweep_T`);
* :func:`plot_S`: log10 S(delta, epsilon, kappa) of Lemma 6 against kappa, both sides;
* :func:`plot_verdict_map`: when two or more parameters vary, the grid of the first two coloured
  holds / fails / inconclusive / failed point, for the overall verdict and each condition.

Points where a parameter other than the plotted ones varies are shown at that parameter's first
value (one slice of the grid).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from canav_verify.report.sweeps import plot_sweep_S, plot_sweep_T, sweep_table
from canav_verify.sweep.params import SweepParam
from canav_verify.sweep.point import LEMMAS

__all__ = ["plot_T", "plot_S", "plot_verdict_map", "VERDICT_COLORS"]

VERDICT_COLORS = {"holds": "#2ca02c", "fails": "#d62728", "inconclusive": "#f2b134",
                  "failed point": "#8c8c8c"}
_CODES = {"holds": 0, "fails": 1, "inconclusive": 2, "failed point": 3}


def _slice(records, params: Sequence[SweepParam], free: set[str]):
    """Records whose non-free parameters take their first value."""
    fixed = {p.name: p.values[0] for p in params if p.name not in free}
    return [r for r in records if all(r["values"].get(n) == v for n, v in fixed.items())]


def _report_rows(records):
    return [{"delta": r["gains"]["delta"], "epsilon": r["gains"]["epsilon"],
             "kappa": r["gains"]["kappa"], "T": r["certificate"]["brackets"]["T_eq32"],
             "log10_S": r["certificate"]["brackets"]["log10_S"],
             "verdict": r["certificate"]["verdict"]}
            for r in records if r["status"] == "ok" and r.get("certificate")]


def plot_T(records: Sequence[dict], params: Sequence[SweepParam], *,
           kappa: float | None = None) -> Figure | None:
    """log10 T against delta and epsilon; ``None`` unless delta or epsilon varies."""
    names = {p.name for p in params if len(p.values) > 1}
    if not names & {"delta", "epsilon"}:
        return None
    rows = _report_rows(_slice(records, params, {"delta", "epsilon"}))
    if not rows:
        return None
    return plot_sweep_T(sweep_table(rows), kappa=kappa if "kappa" not in names else None)


def plot_S(records: Sequence[dict], params: Sequence[SweepParam], *,
           needed_log10_S: float | None = None) -> Figure | None:
    """log10 S against kappa (one line per delta, epsilon); ``None`` unless kappa varies."""
    if not any(p.name == "kappa" and len(p.values) > 1 for p in params):
        return None
    rows = _report_rows(_slice(records, params, {"delta", "epsilon", "kappa"}))
    if not rows:
        return None
    return plot_sweep_S(sweep_table(rows), needed_log10_S=needed_log10_S)


def _label(p: SweepParam) -> str:
    return {"delta": "δ", "epsilon": "ε", "kappa": "κ", "log10_mu": "log10 μ", "nu": "ν",
            "layout_seed": "layout seed"}[p.name]


def plot_verdict_map(records: Sequence[dict], params: Sequence[SweepParam]) -> Figure | None:
    """Verdict maps over the first two varied parameters; ``None`` with fewer than two."""
    varied = [p for p in params if len(p.values) > 1]
    if len(varied) < 2:
        return None
    px, py = varied[0], varied[1]
    sel = _slice(records, params, {px.name, py.name})
    panels = ("verdict",) + LEMMAS
    grids = {k: np.full((len(py.values), len(px.values)), np.nan) for k in panels}
    ix = {v: i for i, v in enumerate(px.values)}
    iy = {v: i for i, v in enumerate(py.values)}
    for r in sel:
        i, j = iy.get(r["values"][py.name]), ix.get(r["values"][px.name])
        if i is None or j is None:
            continue
        cert = r.get("certificate")
        for k in panels:
            if r["status"] != "ok" or not cert:
                v = "failed point"
            else:
                v = cert["verdict"] if k == "verdict" else cert["verdicts"].get(k)
            grids[k][i, j] = _CODES.get(v, np.nan)
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    cmap = ListedColormap(list(VERDICT_COLORS.values())).with_extremes(bad="white")
    axes = fig.subplots(2, 3)
    for ax, k in zip(axes.flat, panels, strict=True):
        ax.imshow(np.ma.masked_invalid(grids[k]), cmap=cmap, vmin=-0.5, vmax=3.5,
                  origin="lower", aspect="auto", interpolation="nearest")
        ax.set_xticks(range(len(px.values)), [f"{v:.3g}" for v in px.values],
                      fontsize=7, rotation=45 if len(px.values) > 6 else 0)
        ax.set_yticks(range(len(py.values)), [f"{v:.3g}" for v in py.values], fontsize=7)
        ax.set_xlabel(_label(px))
        ax.set_ylabel(_label(py))
        ax.set_title("overall verdict" if k == "verdict" else k, fontsize=10)
    fig.legend(handles=[Patch(color=c, label=n) for n, c in VERDICT_COLORS.items()],
               loc="outside lower center", ncols=4, fontsize=8)
    others = [p for p in params if p not in (px, py) and len(p.values) > 1]
    if others:
        fig.suptitle("slice at " + ", ".join(f"{p.name} = {p.values[0]:.3g}" for p in others),
                     fontsize=9)
    return fig
