"""The simulation cross-check as the report shows it, from the simulator's results or files.

Accepted inputs (one, or a list of them, merged in order):

* a :class:`~canav_verify.simulate.MonteCarloResult` (``run_simulation``) or its ``to_dict()``,
  the content of ``simulation.json``, optionally with ``"trajectories"`` (``t``, ``q``, ``x`` in
  the file's frame, as in ``trajectories.npz``);
* a :class:`~canav_verify.simulate.CrossCheck` (``cross_check``) or its ``to_dict()``: claims,
  contradicting runs and the empirical kappa threshold of spurious minima.

:func:`load_simulation` reads the folder ``canav simulate --out`` writes.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.report._format import fmt_point

__all__ = ["Trajectories", "CrossCheckView", "SimulationView", "simulation_view",
           "load_simulation"]

_SUMMARY_LABELS = (
    ("runs", "runs"), ("collisions", "collisions"), ("stuck", "stuck outside F_d"),
    ("reached_Fd", "reached F_d(δ)"), ("integration_failed", "integration failed"),
    ("connectivity_lost", "connectivity lost (eq 10)"),
    ("time_to_Fd_median", "median time to F_d (s)"), ("time_to_Fd_max", "max time to F_d (s)"),
    ("fraction_in_Fd_mean", "mean fraction of time in F_d"),
    ("min_clearance", "smallest clearance (m)"), ("min_snr_db", "smallest SNR (dB)"),
    ("final_J_median", "median final J"), ("ended_in_J_below_delta", "ended with J < δ"),
)


def _ro(a) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Trajectories:
    """Sampled trajectories (file frame, read-only arrays).

    Attributes
    ----------
    t : ndarray (T,)
    q : ndarray (runs, T, N, 2)
        NaN after a run ended.
    x : ndarray (runs, T, 2)
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray

    @classmethod
    def from_mapping(cls, m) -> Trajectories:
        try:
            t, q, x = _ro(m["t"]), _ro(m["q"]), _ro(m["x"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ArgumentError(f"simulation.trajectories: needs arrays t, q, x ({exc})") from None
        if q.ndim != 4 or q.shape[-1] != 2 or x.ndim != 3 or q.shape[:2] != x.shape[:2]:
            raise ArgumentError(f"simulation.trajectories: q must be (runs, T, N, 2) and x "
                                f"(runs, T, 2), got {q.shape} and {x.shape}")
        return cls(t, q, x)


@dataclass(frozen=True)
class CrossCheckView:
    """A cross-check of certified gains by simulation.

    Attributes
    ----------
    gains : tuple of (str, str)
    claims : tuple of (str, str)
        Claim -> ``certified`` / ``assumed`` / ``not certified``.
    consistent : bool
        No claimed statement refuted by a run.
    contradictions : tuple of dict
        Runs that contradict (or do not confirm) a claim.
    regions : tuple of (str, int)
        How many starts fell in F_d, F_0, ... F_3.
    threshold : dict or None
        ``kappa_found``, ``kappa_clear`` (the empirical threshold), ``certified_T``,
        ``conservatism``, ``note``.
    """

    gains: tuple
    claims: tuple
    consistent: bool
    contradictions: tuple
    regions: tuple
    threshold: dict | None

    @classmethod
    def from_dict(cls, d: Mapping) -> CrossCheckView:
        thr = d.get("kappa_threshold")
        if thr is not None:
            thr = {k: thr.get(k) for k in ("kappa_found", "kappa_clear", "certified_T",
                                            "conservatism", "note")}
        keep = ("kind", "claim", "claim_status", "strength", "run", "start_region", "detail")
        return cls(
            gains=tuple((k, fmt_point(v) if isinstance(v, float) else str(v))
                        for k, v in (d.get("gains") or {}).items()),
            claims=tuple((k, str(v)) for k, v in (d.get("claims") or {}).items()),
            consistent=bool(d.get("consistent", True)),
            contradictions=tuple({k: c.get(k) for k in keep}
                                 for c in d.get("contradictions") or ()),
            regions=tuple((k, int(v)) for k, v in (d.get("start_regions") or {}).items()),
            threshold=thr)


@dataclass(frozen=True)
class SimulationView:
    """What the report shows of the simulations.

    Attributes
    ----------
    settings : tuple of (str, str)
    summary : tuple of (str, str)
        Labelled aggregate figures.
    counts : tuple of (str, int)
        ``runs``, ``reached_Fd``, ``stuck``, ``collisions`` as numbers (when known).
    runs : tuple of dict
        Per run: index, outcome, reached F_d, time to F_d, final J, stuck, smallest clearance.
    n_runs : int
    kappa : float or None
        kappa of the simulated law.
    trajectories : Trajectories or None
    cross_check : CrossCheckView or None
    result : MonteCarloResult or None
        The in-process result, when given (its trajectory figure is the simulator's own).
    """

    settings: tuple
    summary: tuple
    counts: tuple
    runs: tuple
    n_runs: int
    kappa: float | None
    trajectories: Trajectories | None = None
    cross_check: CrossCheckView | None = None
    result: Any = field(default=None, repr=False, compare=False)

    def count(self, key: str) -> int | None:
        """One of :attr:`counts` (None when unknown)."""
        return dict(self.counts).get(key)


def _run_row(r: Mapping) -> dict:
    clear = r.get("min_clearance") or {}
    vals = [v for v in clear.values() if isinstance(v, (int, float))]
    return {"index": r.get("index"), "outcome": r.get("outcome", ""),
            "reached_Fd": bool(r.get("reached_Fd")), "time_to_Fd": r.get("time_to_Fd"),
            "final_J": r.get("final_J"), "stuck": r.get("stuck_kind") or
            ("yes" if r.get("stuck") else "no"), "min_clearance": min(vals) if vals else None,
            "collision_pair": r.get("collision_pair")}


def _settings(s: Mapping) -> tuple:
    opts = s.get("options") or {}
    law = opts.get("law")
    relation = law.get("relation") if isinstance(law, Mapping) else None
    law = (law.get("label") or law.get("kind")) if isinstance(law, Mapping) else law
    items = [("workspace", s.get("workspace")), ("seed", s.get("seed")),
             ("integrator", s.get("integrator")), ("starts", s.get("starts")),
             ("κ", s.get("kappa")), ("law", law), ("law and the paper", relation),
             ("t_final (s)", opts.get("t_final")),
             ("dt (s)", opts.get("dt")), ("estimate", opts.get("estimate")),
             ("receiver", s.get("receiver"))]
    return tuple((k, fmt_point(v) if isinstance(v, float) else str(v))
                 for k, v in items if v is not None)


def _summary(s: Mapping) -> tuple:
    out = []
    for key, label in _SUMMARY_LABELS:
        v = s.get(key)
        if v is None:
            continue
        out.append((label, fmt_point(v) if isinstance(v, float) else str(v)))
    return tuple(out)


def _normalize(item) -> tuple[dict, Any, Any]:
    """(plain dict, MonteCarloResult or None, trajectories mapping or None)."""
    if isinstance(item, Mapping):
        d = dict(item)
        return d, None, d.get("trajectories")
    to_dict = getattr(item, "to_dict", None)
    if to_dict is None:
        raise ArgumentError(f"simulation: expected a MonteCarloResult, a CrossCheck or a dict, "
                            f"got {type(item).__name__}")
    mc = getattr(item, "monte_carlo", None)  # a CrossCheck carries its Monte Carlo batch
    result = item if hasattr(item, "trajectories") else mc
    traj = getattr(result, "trajectories", None) if result is not None else None
    return to_dict(), result, traj


def simulation_view(simulation) -> SimulationView:
    """Merge one simulation input, or a list of them, into a :class:`SimulationView`."""
    items = (list(simulation) if isinstance(simulation, Sequence)
             and not isinstance(simulation, (str, bytes, Mapping)) else [simulation])
    if not items:
        raise ArgumentError("simulation: an empty list")
    settings, summary, counts, runs, n, kappa = (), (), (), (), 0, None
    traj, cc, result = None, None, None
    for item in items:
        d, res, tr = _normalize(item)
        if "claims" in d or "kappa_threshold" in d:
            cc = cc or CrossCheckView.from_dict(d)
            if "gains" in d and kappa is None:
                kappa = (d.get("gains") or {}).get("kappa")
        if "settings" in d and not settings:
            settings = _settings(d["settings"])
            kappa = d["settings"].get("kappa", kappa)
        if "summary" in d and not summary:
            summary = _summary(d["summary"])
            n = int(d["summary"].get("runs") or 0)
            counts = tuple((k, int(d["summary"][k])) for k in ("runs", "reached_Fd", "stuck",
                                                               "collisions")
                           if isinstance(d["summary"].get(k), int))
        if d.get("runs") and not runs and isinstance(d["runs"], list):
            runs = tuple(_run_row(r) for r in d["runs"])
        if tr is not None and traj is None:
            traj = Trajectories.from_mapping(tr)
            result = res
    if not (summary or cc):
        raise ArgumentError("simulation: has neither a 'summary' nor cross-check 'claims'")
    kappa = float(kappa) if isinstance(kappa, (int, float)) and math.isfinite(kappa) else None
    return SimulationView(settings, summary, counts, runs, n or len(runs), kappa, traj, cc,
                          result)


def load_simulation(folder) -> dict:
    """Read ``simulation.json`` and, when present, ``trajectories.npz`` from ``folder``.

    Returns
    -------
    dict
        The JSON content with ``"trajectories"`` added (arrays), ready for ``render_report``.
    """
    folder = Path(folder)
    path = folder / "simulation.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ArgumentError(f"folder: cannot read {path} ({exc})") from None
    npz = folder / "trajectories.npz"
    if npz.exists():
        with np.load(npz, allow_pickle=False) as z:
            data["trajectories"] = {k: np.array(z[k]) for k in ("t", "q", "x")}
    return data
