"""prove_navigation: the NF(kappa, delta) certificate of a prepared workspace.

NF(kappa, delta): for every target position x in the workspace file's target disc, every
critical point of psi(., x) = log J - log(beta')/kappa (equivalently of phi(., x), eq 27) in
the interior of F' with ``J >= delta`` has a negative eigenvalue of hess psi.

The verdict is ``holds`` when every leaf of the branch and bound (:mod:`.search`) is closed by a
claim, ``fails`` when a strict local minimum with ``J >= delta`` is proved (:mod:`.witness`), and
``inconclusive`` otherwise, with the undecided boxes.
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
                     workers: int = 1) -> NavigationResult:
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

    Returns
    -------
    NavigationResult
    """
    kappa = check_gain(kappa, "kappa")
    delta = check_gain(delta, "delta")
    max_boxes = _check_count(max_boxes, "max_boxes")
    workers = _check_count(workers, "workers")
    budget_s = check_gain(budget_s, "budget_s")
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
    left = budget_s - (time.perf_counter() - t0)
    out = run_search(ev, kappa, max_boxes=max_boxes, budget_s=max(left, 0.0),
                     progress=progress, workers=workers)
    counts = out.tree.counts()
    seconds = time.perf_counter() - t0
    if not out.exhausted:
        verdict, status, msg = "holds", "converged", (
            "every box is closed: every critical point with J >= delta is a strict saddle")
        und_vol, und = 0.0, ()
    else:
        verdict, status = "inconclusive", "budget"
        und_vol = out.undecided * vol
        vols = np.prod(out.undecided_hi - out.undecided_lo, axis=1)
        order = np.argsort(-vols, kind="stable")[:20]
        und = tuple(_file_box(prepared, out.undecided_lo[i], out.undecided_hi[i])
                    for i in order)
        why = []
        if out.floored:
            why.append(f"{out.floored} given up at the width floor")
        n_open = counts["undecided"] - out.floored
        if n_open:
            why.append(f"{n_open} left open when the {_STOPPED[out.stopped]} ran out")
        msg = (f"{counts['undecided']} undecided boxes ({', '.join(why)}; "
               f"{und_vol / vol:.3g} of the root box's volume)")
    record = {**base, "verdict": verdict, "tree": out.tree.to_dict(), "witness": None}
    return NavigationResult(verdict, status, kappa, delta, counts, out.boxes, seconds, record,
                            None, und_vol, vol, und, crit_out, msg, out.floored, out.trace)


