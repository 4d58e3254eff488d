"""One point of a sweep: the pure function both executors run.

:func:`run_point` takes a :class:`PointTask` (plain, picklable data: the workspace dict, the
point's values and the settings) and returns a JSON-ready record; it never raises for a
problem of the point itself (an invalid layout, an infeasible workspace, an error in a stage):
the record then has ``status = "failed"`` and ``error = {"type", "message", "stage"}``.
"""

from __future__ import annotations

import copy
import hashlib
import json
import time
from dataclasses import dataclass, field

from canav_verify.bounds.bracket import float_from_json
from canav_verify.certificates.certify import certify
from canav_verify.simulate import run_simulation
from canav_verify.sweep.layouts import LayoutSpec, layout_spec_for, random_obstacles
from canav_verify.workspace import Workspace

__all__ = ["PointTask", "point_key", "apply_values", "run_point", "certificate_summary",
           "bracket_floats", "POINT_SCHEMA", "LEMMAS"]

POINT_SCHEMA = "canav-sweep-point/1"
LEMMAS = ("lemma1", "lemma4", "lemma5", "lemma6", "validity")


@dataclass(frozen=True)
class PointTask:
    """The inputs of one point.

    Attributes
    ----------
    ws_dict : dict
        ``Workspace.to_dict()`` of the swept workspace.
    values : dict
        ``{parameter name: value}`` of this point.
    settings : dict
        ``what`` (``"certify"``, ``"simulate"``, ``"both"``), ``budget_s``, ``max_boxes``,
        ``gap``, ``seed``, ``runs`` and ``layout`` (a :class:`LayoutSpec` dict or ``None``).
    """

    ws_dict: dict
    values: dict
    settings: dict
    key: str = field(default="", compare=False)


def point_key(ws_dict: dict, values: dict, settings: dict) -> str:
    """A hash of the workspace, the point's values and the settings (16 hex digits)."""
    blob = json.dumps({"workspace": ws_dict, "values": values, "settings": settings},
                      sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:16]


def apply_values(ws_dict: dict, values: dict, layout: dict | None = None):
    """The workspace of a point: ``ws_dict`` with the point's values set, validated.

    Returns
    -------
    (Workspace, list or None)
        The workspace and, for a ``layout_seed`` point, its obstacles.

    Raises
    ------
    WorkspaceError
        The values or the random layout give an invalid workspace.
    """
    d = copy.deepcopy(ws_dict)
    obstacles = None
    for name, v in values.items():
        if name in ("delta", "epsilon"):
            d["certification"][name] = float(v)
        elif name == "kappa":
            d["navigation"]["kappa"] = float(v)
        elif name == "log10_mu":
            d["navigation"].pop("mu", None)
            d["navigation"]["log10_mu"] = float(v)
        elif name == "nu":
            d.setdefault("objective", {})["nu"] = float(v)
        elif name == "layout_seed":
            spec = LayoutSpec(**layout) if layout else layout_spec_for(ws_dict)
            obstacles = random_obstacles(ws_dict, int(v), spec)
            d["obstacles"] = obstacles
        else:  # parse_param rejects these first
            raise KeyError(name)
    return Workspace.from_dict(d), obstacles


def _bracket(d) -> dict:
    return {"lower": d["lower"], "upper": d["upper"]}


def certificate_summary(cert: dict) -> dict:
    """The verdicts and the L, T, S, eps_s brackets of a certificate dict (JSON types)."""
    C = cert["conditions"]
    return {
        "verdict": cert["verdict"],
        "certified": bool(cert["certified"]),
        "verdicts": {k: C[k]["verdict"] for k in LEMMAS},
        "brackets": {
            "L": _bracket(C["lemma1"]["L_active"]),
            "T_eq32": _bracket(C["lemma4"]["T_eq32"]),
            "T_eq33": _bracket(C["lemma4"]["T_eq33"]),
            "T_eq36": _bracket(C["lemma4"]["T_eq36"]),
            "log10_S": _bracket(C["lemma6"]["log10_S"]),
            "eps_s": _bracket(C["lemma5"]["eps_s"]),
        },
        "findings": sorted({f["kind"] for f in cert.get("findings", [])}),
    }


def _gains(ws) -> dict:
    return {"delta": ws.certification.delta, "epsilon": ws.certification.epsilon,
            "kappa": ws.navigation.kappa, "log10_mu": ws.navigation.log10_mu_value,
            "nu": ws.objective.nu}


def run_point(task: PointTask) -> dict:
    """Compute one point; the record is JSON-ready (brackets keep ``"inf"`` strings).

    Returns
    -------
    dict
        ``schema``, ``key``, ``values``, ``status`` (``"ok"`` or ``"failed"``), ``error``,
        ``gains`` (the point's delta, epsilon, kappa, log10_mu, nu), ``layout`` (obstacles of a
        ``layout_seed`` point), ``certificate`` (:func:`certificate_summary`), ``simulation``
        (the Monte Carlo summary), ``seconds`` (wall clock) and ``cpu_seconds`` (this
        process's CPU time: less than ``seconds`` when the cores are shared).
    """
    s = task.settings
    t0, c0 = time.perf_counter(), time.process_time()
    rec = {"schema": POINT_SCHEMA, "key": task.key, "values": dict(task.values),
           "status": "ok", "error": None, "gains": None, "layout": None,
           "certificate": None, "simulation": None, "seconds": 0.0, "cpu_seconds": 0.0}
    stage = "workspace"
    try:
        ws, obstacles = apply_values(task.ws_dict, task.values, s.get("layout"))
        rec["gains"], rec["layout"] = _gains(ws), obstacles
        if s["what"] in ("certify", "both"):
            stage = "certify"
            cert = certify(ws, budget_s=s.get("budget_s"), max_boxes=s.get("max_boxes"),
                           gap=s.get("gap"), seed=s.get("seed"))
            rec["certificate"] = certificate_summary(cert.to_dict())
        if s["what"] in ("simulate", "both"):
            stage = "simulate"
            sim = run_simulation(ws, runs=int(s.get("runs") or 1), seed=s.get("seed"))
            rec["simulation"] = sim.summary()
    except Exception as exc:  # a failing point is a result, it must not stop the sweep
        rec["status"] = "failed"
        rec["error"] = {"type": type(exc).__name__, "message": str(exc), "stage": stage}
    rec["seconds"] = time.perf_counter() - t0
    rec["cpu_seconds"] = time.process_time() - c0
    return rec


def bracket_floats(b: dict | None) -> tuple[float, float]:
    """``(lower, upper)`` as floats from a JSON bracket (NaN pair when absent)."""
    if not b:
        return (float("nan"), float("nan"))
    return (float_from_json(b["lower"]), float_from_json(b["upper"]))
