"""prove_navigation: the NF(kappa, delta) certificate of a prepared workspace.

NF(kappa, delta): for every target position x in the workspace file's target disc, every
critical point of psi(., x) = log J - log(beta')/kappa (equivalently of phi(., x), eq 27) in
the interior of F' with ``J >= delta`` has a negative eigenvalue of hess psi.

The verdict is ``holds`` when every leaf of the branch and bound (:mod:`.search`) is closed by a
claim, ``fails`` when a strict local minimum with ``J >= delta`` is proved (:mod:`.witness`), and
``inconclusive`` otherwise, with the undecided boxes.

For a team the search is split in two trees (:mod:`.relative`): FAR over ``(q, x)``, whose boxes
inside the NEAR box ``|q_j - x|_c <= D`` are closed as ``covered``, and NEAR over ``(a, x)``,
``a_j = q_j - x`` (the record's ``near``); round 8, paper-fig3: 4e-7 of the root box undecided
after 2.44 M boxes (220 s, 2 workers), where one tree over (q, x) left 9.5e-6 after 7.58 M.
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.minimum_witness import critical_points, prove_minimum
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.relative import COORDINATES, near_half_width, near_root
from canav_verify.navigation.relative_evaluators import RelativeEvaluators
from canav_verify.navigation.search import run_search

__all__ = ["NavigationResult", "check_gain", "prove_navigation"]

RECORD_FORMAT = "canav-navigation-record/1"
VERDICTS = ("holds", "fails", "inconclusive")
_STOPPED = {"boxes": "box budget", "seconds": "time budget", "ids": "record's int32 box ids",
            "": "budget"}


@dataclass(frozen=True)
class NavigationResult:
    """Outcome of :func:`prove_navigation`.

    Attributes
    ----------
    verdict : {"holds", "fails", "inconclusive"}
    status : {"converged", "witness", "budget"}
        ``converged``: every box closed; ``witness``: a local minimum was proved; ``budget``:
        boxes or seconds ran out.
    kappa, delta : float
    counts : dict
        Leaves by claim (``outside``, ``no_critical_point``, ``radial``, ``saddle``,
        ``undecided``).
    boxes : int
        Boxes examined.
    seconds : float
    record : dict
        The replayable record (:func:`~canav_verify.checker.navigation_replay.recheck_navigation`).
    witness : dict or None
        The proved local minimum (file frame ``q``, ``x``, ``J``), when ``fails``.
    undecided_volume : float
        Total volume of the undecided boxes over (q, x) (m^(2N+2)); 0 unless inconclusive.
    region_volume : float
        Volume of the root box.
    undecided_boxes : tuple of dict
        Up to 20 undecided boxes (file frame ``lo``/``hi`` per robot and target).
    critical_points : tuple of dict
        Critical points found numerically (file frame), with their Morse index.
    message : str
    floored : int
        Undecided boxes given up at the search's width floor (:mod:`.search`); the others were
        left open when a budget ran out (the message says which).
    trace : tuple of (int, float, float)
        ``(boxes examined, seconds of search, undecided volume fraction)`` after every batch.
    """

    verdict: str
    status: str
    kappa: float
    delta: float
    counts: dict
    boxes: int
    seconds: float
    record: dict = field(repr=False)
    witness: dict | None
    undecided_volume: float
    region_volume: float
    undecided_boxes: tuple = field(repr=False)
    critical_points: tuple = field(repr=False)
    message: str = ""
    floored: int = 0
    trace: tuple = field(default=(), repr=False)

    @property
    def success(self) -> bool:
        """``verdict == "holds"``."""
        return self.verdict == "holds"

    @property
    def boxes_per_second(self) -> float:
        """Boxes examined per second."""
        return self.boxes / self.seconds if self.seconds > 0 else math.inf


def check_gain(value, name: str) -> float:
    """A finite positive float, or :class:`ArgumentError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentError(f"{name}: must be a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ArgumentError(f"{name}: must be finite and > 0, got {value!r}")
    return v


def _check_count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value <= 0:
        raise ArgumentError(f"{name}: must be an integer > 0, got {value!r}")
    return int(value)


def _file_point(prepared, q, x) -> dict:
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    return {"q": prepared.from_centred(q).tolist(),
            "x": prepared.from_centred(np.asarray(x, dtype=float)).tolist()}


def _file_box(prepared, lo, hi) -> dict:
    d = lo.size
    c = np.tile(prepared.center, d // 2)
    return {"lo": (lo + c).reshape(-1, 2).tolist(), "hi": (hi + c).reshape(-1, 2).tolist()}


def prove_navigation(prepared, *, kappa, delta, max_boxes: int = 2_000_000,
                     budget_s: float = 60.0, seed: int = 0, progress=None,
                     workers: int = 1, near: float | None = None) -> NavigationResult:
    """Prove, refute or leave undecided NF(kappa, delta) for a prepared workspace.

    Parameters
    ----------
    prepared : Prepared
        From :func:`canav_verify.pipeline.prepare` (virtual obstacles and R' included).
    kappa : float
        The gain of eq 27 (> 0); certified as the exact double given.
    delta : float
        Critical points with ``J < delta`` are the intended ones (> 0).
    max_boxes : int
        Boxes the branch and bound may examine.
    budget_s : float
        Seconds for the whole run (the numerical search included).
    seed : int
        Seed of the numerical critical-point search (the proof does not depend on it).
    progress : callable, optional
        ``progress(boxes_done, boxes_open)`` after each batch.
    workers : int
        Processes for the branch and bound (:func:`.search.run_search`; the record does not
        depend on it when no budget binds).
    near : float, optional
        The NEAR box's half-width D (m, :mod:`.relative`); default
        :func:`.relative.near_half_width` (``r_s + 0.75 d`` for a team, 0 for one robot); 0:
        one tree over ``(q, x)``.

    Returns
    -------
    NavigationResult
    """
    kappa = check_gain(kappa, "kappa")
    delta = check_gain(delta, "delta")
    max_boxes = _check_count(max_boxes, "max_boxes")
    workers = _check_count(workers, "workers")
    budget_s = check_gain(budget_s, "budget_s")
    if near is not None and near != 0:
        near = check_gain(near, "near")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ArgumentError(f"seed: must be an integer >= 0, got {seed!r}")
    t0 = time.perf_counter()
    region = navigation_region(prepared, delta=delta)
    ev = ClaimEvaluators(region)
    rlo, rhi = region.root
    vol = float(np.prod(rhi - rlo))
    crit = critical_points(ev, kappa, seed=int(seed))
    crit_out = tuple({**_file_point(prepared, c.q, c.x), "J": c.J, "index": c.index,
                      "grad_norm": c.grad_norm} for c in crit)
    base = {"format": RECORD_FORMAT, "kappa": kappa.hex(), "delta": delta.hex(),
            "disc": {"center": [float(v).hex() for v in region.disc_center],
                     "radius": float(region.disc_radius).hex()},
            "n_robots": region.n_robots, "pair_keys": [list(k) for k in region.model.pair_keys]}
    for c in crit:
        if c.index != 0:
            continue
        w = prove_minimum(ev, kappa, c.q, c.x)
        if w is not None:
            wd = {**_file_point(prepared, w.y, w.x), "J": w.J}
            return NavigationResult(
                "fails", "witness", kappa, delta, {}, 0, time.perf_counter() - t0,
                {**base, "verdict": "fails", "tree": None, "witness": w.to_dict()}, wd,
                0.0, vol, (), crit_out,
                "a strict local minimum of phi with J >= delta is proved (Krawczyk + "
                "positive-definite Hessian)")
    D = near_half_width(region.model) if near is None else float(near)
    ev.near = D
    left = budget_s - (time.perf_counter() - t0)
    out = run_search(ev, kappa, max_boxes=max_boxes, budget_s=max(left, 0.0),
                     progress=progress, workers=workers)
    near_out = None
    if D > 0:
        nlo, nhi = near_root(region, D)
        left = budget_s - (time.perf_counter() - t0)
        near_out = run_search(RelativeEvaluators(region), kappa,
                              max_boxes=max(max_boxes - out.boxes, 0),
                              budget_s=max(left, 0.0), progress=progress, workers=workers,
                              root=(nlo, nhi))
    return _result(prepared, region, kappa, delta, base, crit_out, vol, out, near_out, D,
                   time.perf_counter() - t0)


def _combined(out, near_out, vol, near_vol):
    """Counts, boxes, undecided volume, undecided boxes (file frame) and trace of both trees."""
    counts = out.tree.counts()
    if near_out is None:
        return (counts, out.boxes, out.undecided * vol, [out], out.floored, out.trace)
    for k, v in near_out.tree.counts().items():
        counts[k] += v
    f = near_vol / vol  # NEAR's root, pending while FAR is grown (its volume in (q, x) too)
    trace = [(b, s, u + f) for b, s, u in out.trace]
    b0, s0, u0 = (out.boxes, out.trace[-1][1] if out.trace else 0.0, out.undecided)
    trace += [(b0 + b, s0 + s, u0 + u * f) for b, s, u in near_out.trace]
    return (counts, out.boxes + near_out.boxes, out.undecided * vol + near_out.undecided
            * near_vol, [out, near_out], out.floored + near_out.floored, tuple(trace))


def _result(prepared, region, kappa, delta, base, crit_out, vol, out, near_out, D,
            seconds) -> NavigationResult:
    near_vol = 0.0
    if near_out is not None:
        nlo, nhi = near_root(region, D)
        near_vol = float(np.prod(nhi - nlo))
    counts, boxes, und_vol, outs, floored, trace = _combined(out, near_out, vol, near_vol)
    exhausted = any(o.exhausted for o in outs)
    q = region.model.dim
    if not exhausted:
        verdict, status, msg = "holds", "converged", (
            "every box is closed: every critical point with J >= delta is a strict saddle")
        und_vol, und = 0.0, ()
    else:
        verdict, status = "inconclusive", "budget"
        lo = [out.undecided_lo]
        hi = [out.undecided_hi]
        if near_out is not None:  # NEAR's boxes over (a, x) shown by their q-hull a + x
            a_lo, a_hi = near_out.undecided_lo.copy(), near_out.undecided_hi.copy()
            for c in range(q):
                a_lo[:, c] += near_out.undecided_lo[:, q + c % 2]
                a_hi[:, c] += near_out.undecided_hi[:, q + c % 2]
            lo.append(a_lo)
            hi.append(a_hi)
        lo, hi = np.concatenate(lo), np.concatenate(hi)
        vols = np.prod(hi - lo, axis=1)
        order = np.argsort(-vols, kind="stable")[:20]
        und = tuple(_file_box(prepared, lo[i], hi[i]) for i in order)
        why = []
        if floored:
            why.append(f"{floored} given up at the width floor")
        n_open = counts["undecided"] - floored
        if n_open:
            stop = next((o.stopped for o in outs if o.stopped), "")
            why.append(f"{n_open} left open when the {_STOPPED[stop]} ran out")
        msg = (f"{counts['undecided']} undecided boxes ({', '.join(why)}; "
               f"{und_vol / vol:.3g} of the root box's volume)")
    record = {**base, "verdict": verdict, "tree": out.tree.to_dict(), "witness": None}
    if near_out is not None:
        record["near"] = {"coordinates": COORDINATES, "half_width": float(D).hex(),
                          "tree": near_out.tree.to_dict()}
    return NavigationResult(verdict, status, kappa, delta, counts, boxes, seconds, record,
                            None, und_vol, vol, und, crit_out, msg, floored, trace)


