"""``run_sweep``: certify and/or simulate a workspace over a grid of parameters, resumably.

Layout of ``out_dir``:

* ``sweep.json``: the parameters, the settings and the workspace's name (written first);
* ``points/<key>.json``: one record per finished point (:func:`~canav_verify.sweep.point.run_point`),
  written atomically as soon as the point finishes; ``key`` hashes the workspace, the point's
  values and the settings, so re-running the same sweep skips the points already on disk;
* ``results.csv`` (:mod:`canav_verify.sweep.outputs`) and the figures ``T_sweep.png``,
  ``S_sweep.png``, ``verdict_map.png`` (:mod:`canav_verify.sweep.plots`) where they apply.
"""

from __future__ import annotations

import io
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from canav_verify._io import atomic_write_bytes, atomic_write_text
from canav_verify.errors import ArgumentError
from canav_verify.sweep.executors import EXECUTORS, run_dask, run_local
from canav_verify.sweep.layouts import LayoutSpec, layout_spec_for
from canav_verify.sweep.outputs import result_row, results_csv
from canav_verify.sweep.params import SweepParam, grid, parse_params
from canav_verify.sweep.point import POINT_SCHEMA, PointTask, point_key
from canav_verify.workspace import Workspace

__all__ = ["SweepResult", "run_sweep", "WHAT"]

WHAT = ("certify", "simulate", "both")
SWEEP_SCHEMA = "canav-sweep/1"


@dataclass(frozen=True)
class SweepResult:
    """The outcome of :func:`run_sweep`.

    Attributes
    ----------
    out_dir : Path
    params : tuple of SweepParam
    records : tuple of dict
        One record per grid point, in grid order (first parameter slowest).
    computed : int
        Points computed by this call.
    skipped : int
        Points found finished in ``out_dir/points`` and not recomputed.
    seconds : float
        Wall-clock time of this call.
    files : dict
        Output name -> path (``results.csv``, figures, ``sweep.json``).
    """

    out_dir: Path
    params: tuple[SweepParam, ...]
    records: tuple[dict, ...]
    computed: int
    skipped: int
    seconds: float
    files: dict = field(default_factory=dict)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def n_points(self) -> int:
        return len(self.records)

    @property
    def n_failed(self) -> int:
        """Points whose record has ``status = "failed"``."""
        return sum(r["status"] != "ok" for r in self.records)

    def verdict_counts(self) -> dict[str, int]:
        """Overall verdicts of the certified points (``holds``, ``fails``, ``inconclusive``)."""
        out: dict[str, int] = {}
        for r in self.records:
            if r["status"] == "ok" and r.get("certificate"):
                v = r["certificate"]["verdict"]
                out[v] = out.get(v, 0) + 1
        return out

    def rows(self) -> list[dict]:
        """The rows of ``results.csv`` as dicts (floats, ``None`` for empty cells)."""
        return [result_row(r, self.param_names) for r in self.records]

    def to_dict(self) -> dict:
        return {"out_dir": str(self.out_dir),
                "params": [{"name": p.name, "values": list(p.values), "log": p.log}
                           for p in self.params],
                "computed": self.computed, "skipped": self.skipped, "failed": self.n_failed,
                "verdicts": self.verdict_counts(), "seconds": self.seconds,
                "files": {k: str(v) for k, v in self.files.items()},
                "records": list(self.records)}


def _opt_number(name, v, *, integer=False, lo=0.0, strict=True):
    if v is None:
        return None
    ok_type = int if integer else (int, float)
    if isinstance(v, bool) or not isinstance(v, ok_type) or not math.isfinite(v) \
            or (v <= lo if strict else v < lo):
        rel = ">" if strict else ">="
        kind = "an integer" if integer else "a number"
        raise ArgumentError(f"{name}: must be {kind} {rel} {lo:g}, got {v!r}")
    return int(v) if integer else float(v)


def _load_record(path: Path, key: str) -> dict | None:
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # unreadable or half-written by a foreign tool: recompute
    if not isinstance(rec, dict) or rec.get("schema") != POINT_SCHEMA or rec.get("key") != key:
        return None
    return rec


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _write_outputs(out: Path, records, params, ws, *, plots: bool) -> dict:
    names = [p.name for p in params]
    files = {"results.csv": atomic_write_text(out / "results.csv", results_csv(records, names))}
    if not plots:
        return files
    from canav_verify.sweep.plots import (  # heavy: report package (fpdf, jinja2): plots only
        plot_S,
        plot_T,
        plot_verdict_map,
    )

    sig = ws.target.sigma_max_Phi
    needed = None
    if sig > 0 and not any(p.name == "log10_mu" and len(p.values) > 1 for p in params):
        needed = math.log10(sig) - ws.navigation.log10_mu_value
    figs = {"T_sweep.png": plot_T(records, params, kappa=ws.navigation.kappa),
            "S_sweep.png": plot_S(records, params, needed_log10_S=needed),
            "verdict_map.png": plot_verdict_map(records, params)}
    for name, fig in figs.items():
        if fig is not None:
            files[name] = atomic_write_bytes(out / name, _png(fig))
    return files


def run_sweep(ws, params: Sequence[str | SweepParam], *, what: str = "certify",
              executor: str = "local", scheduler: str | None = None,
              workers: int | None = None, out_dir, budget_s: float | None = None,
              max_boxes: int | None = None, gap: float | None = None, runs: int = 1,
              seed: int | None = None, layout: LayoutSpec | None = None,
              retry_failed: bool = False, plots: bool = True,
              progress: Callable[[int, int], None] | None = None) -> SweepResult:
    """Run a sweep over the Cartesian grid of ``params``.

    Parameters
    ----------
    ws : Workspace
        The base workspace; each point sets its values into a copy and re-validates it.
    params : sequence of str or SweepParam
        ``NAME=START:STOP:N[:log]`` (:func:`~canav_verify.sweep.params.parse_param`).
    what : {"certify", "simulate", "both"}
    executor : {"local", "dask"}
        A local process pool (default) or Dask distributed (optional extra).
    scheduler : str, optional
        Dask scheduler address; without it a ``LocalCluster`` on loopback.
    workers : int, optional
        Worker processes (default ``os.cpu_count()``); ignored with ``scheduler``.
    out_dir : path
        Output folder (created); finished points in it are reused.
    budget_s, max_boxes, gap, seed : optional
        Per-point certification budgets and seed (default: the workspace's); ``seed`` also
        seeds the simulation.
    runs : int
        Monte Carlo runs per point (``what`` = ``"simulate"`` or ``"both"``).
    layout : LayoutSpec, optional
        The random layouts of ``layout_seed`` (default
        :func:`~canav_verify.sweep.layouts.layout_spec_for` the workspace).
    retry_failed : bool
        Recompute points recorded as failed instead of skipping them.
    plots : bool
        Write the figures (``results.csv`` is always written).
    progress : callable ``(done, total)``, optional
        Called once at the start (``done`` = points already finished) and after each point.

    Returns
    -------
    SweepResult

    Raises
    ------
    ArgumentError
        A bad argument (the message names it); nothing is computed then.

    Notes
    -----
    The local executor starts its workers with the ``forkserver`` (or ``spawn``) method, which
    re-imports the calling script: in a script, call ``run_sweep`` under
    ``if __name__ == "__main__":``. A point whose computation raises is recorded (``status =
    "failed"``, error type, message and stage) and skipped on resume like any finished point
    (``retry_failed=True`` recomputes it); a point lost by the executor (a worker died) is
    reported as failed but not written, so a re-run computes it.
    """
    t0 = time.perf_counter()
    if not isinstance(ws, Workspace):
        raise ArgumentError(f"ws: must be a Workspace, got {type(ws).__name__}")
    params = parse_params(params)
    if what not in WHAT:
        raise ArgumentError(f"what: must be one of {WHAT}, got {what!r}")
    if executor not in EXECUTORS:
        raise ArgumentError(f"executor: must be one of {EXECUTORS}, got {executor!r}")
    if out_dir is None or str(out_dir) == "":
        raise ArgumentError("out_dir: a folder is required")
    if layout is not None and not isinstance(layout, LayoutSpec):
        raise ArgumentError(f"layout: must be a LayoutSpec, got {type(layout).__name__}")
    if progress is not None and not callable(progress):
        raise ArgumentError(f"progress: must be callable or None, got {progress!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ArgumentError(f"workers: must be an integer >= 1, got {workers!r}")
    ws_dict = ws.to_dict()
    sweeps_layout = any(p.name == "layout_seed" for p in params)
    settings = {
        "what": what,
        "budget_s": _opt_number("budget_s", budget_s),
        "max_boxes": _opt_number("max_boxes", max_boxes, integer=True, lo=1, strict=False),
        "gap": _opt_number("gap", gap),
        "seed": _opt_number("seed", seed, integer=True, lo=0, strict=False),
        "runs": _opt_number("runs", runs, integer=True, lo=1, strict=False)
        if what != "certify" else None,
        "layout": (layout or layout_spec_for(ws_dict)).to_dict() if sweeps_layout else None,
    }
    points = grid(params)
    tasks = [PointTask(ws_dict, v, settings, key=point_key(ws_dict, v, settings))
             for v in points]
    out = Path(out_dir)
    pdir = out / "points"
    pdir.mkdir(parents=True, exist_ok=True)
    manifest = {"schema": SWEEP_SCHEMA, "workspace": ws.name,
                "params": [{"name": p.name, "values": list(p.values), "log": p.log,
                            "text": p.text} for p in params],
                "settings": settings, "points": len(tasks),
                "keys": [t.key for t in tasks]}
    files = {"sweep.json": atomic_write_text(out / "sweep.json",
                                             json.dumps(manifest, indent=1) + "\n")}

    records: list[dict | None] = [None] * len(tasks)
    pending = []
    for i, t in enumerate(tasks):
        rec = _load_record(pdir / f"{t.key}.json", t.key)
        if rec is not None and not (retry_failed and rec["status"] != "ok"):
            records[i] = rec
        else:
            pending.append(i)
    skipped = len(tasks) - len(pending)
    report = progress or (lambda done, total: None)
    done = skipped
    report(done, len(tasks))
    sub = [tasks[i] for i in pending]
    stream = (run_local(sub, workers=workers) if executor == "local"
              else run_dask(sub, scheduler=scheduler, workers=workers))
    computed = 0
    try:
        for j, rec in stream:
            i = pending[j]
            if (rec.get("error") or {}).get("stage") != "executor":
                atomic_write_text(pdir / f"{tasks[i].key}.json",
                                  json.dumps(rec, indent=1, allow_nan=False) + "\n")
            records[i] = rec
            computed += 1
            done += 1
            report(done, len(tasks))
    except BaseException:
        # interrupted: every finished point is on disk; leave a table of what finished
        finished = [r for r in records if r is not None]
        atomic_write_text(out / "results.csv",
                          results_csv(finished, [p.name for p in params]))
        raise
    files.update(_write_outputs(out, records, params, ws, plots=plots))
    return SweepResult(out_dir=out, params=params, records=tuple(records), computed=computed,
                       skipped=skipped, seconds=time.perf_counter() - t0, files=files)
