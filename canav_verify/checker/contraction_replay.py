"""The checker's replay of contraction records (issue 21), through its own leaf tests.

A contraction replaces a box ``B`` as created by a smaller box ``B'`` (or empties it); the claim
is that ``B - B'`` holds no point that matters: no point of the region at all for an emptiness
tree, no point of the region beyond the claim otherwise. That is exactly a leaf claim on the
removed part, so the replay cuts ``B - B'`` into at most two slabs per dimension (closed boxes
whose union with ``B'`` is ``B``) and re-proves every slab like a leaf of
:mod:`.leaf_replay`: ``OUTSIDE`` for an emptiness tree, ``BOUNDED`` (certainly outside the region,
or the objective within the claim) otherwise. The fast directed-rounding pass decides most
slabs at once. A record with a slab it cannot decide goes to the checker's vectorised HC4 in
directed rounding (:mod:`.directed_hc4`, all such records at once): its own contraction of ``B``
under the region's conjuncts and the cut at the claim (``f >= U`` for a sup, ``f <= L`` for an
inf, none for an emptiness tree) must come out empty or inside ``B'``; failing that, each slab
(bisected up to :data:`SLAB_DEPTH` times) must contract to empty. The records it does not
re-prove go to arb leaf by leaf with the same refinement, and a record whose slabs still do not
re-prove gets the checker's scalar arb HC4 (:mod:`.contract`) before it fails.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.checker import fpu_mode
from canav_verify.checker.contract import check_contractions
from canav_verify.checker.directed_hc4 import DirectedHC4, conjuncts, contract_boxes
from canav_verify.checker.tree_reader import BOUNDED, OUTSIDE
from canav_verify.errors import CanavError

__all__ = ["SLAB_DEPTH", "directed_records", "replay", "slabs"]

SLAB_DEPTH = 3
"""Bisection levels of a slab the directed HC4 could not empty at once."""

_CHUNK = 16
"""Records handed to the arb HC4 at once: the first chunk with a record that does not re-prove
ends the replay (a false claim is refused in about the time of its first bad record)."""


def slabs(pre_lo, pre_hi, lo, hi):
    """The slabs of ``[pre_lo, pre_hi] - [lo, hi]`` per record (a NaN row ``lo``/``hi``: the
    whole box was removed).

    Returns
    -------
    rec, slab_lo, slab_hi : numpy.ndarray
        Record index of each slab and its corners.
    """
    pre_lo, pre_hi = np.asarray(pre_lo, float), np.asarray(pre_hi, float)
    m, d = pre_lo.shape
    gone = np.isnan(lo).all(axis=1) & np.isnan(hi).all(axis=1)
    cur_lo, cur_hi = pre_lo.copy(), pre_hi.copy()
    recs, los, his = [np.flatnonzero(gone)], [pre_lo[gone]], [pre_hi[gone]]
    keep = ~gone
    for j in range(d):
        below = keep & (lo[:, j] > cur_lo[:, j])
        s_lo, s_hi = cur_lo[below].copy(), cur_hi[below].copy()
        s_hi[:, j] = lo[below, j]
        recs.append(np.flatnonzero(below))
        los.append(s_lo)
        his.append(s_hi)
        cur_lo[below, j] = lo[below, j]
        above = keep & (hi[:, j] < cur_hi[:, j])
        s_lo, s_hi = cur_lo[above].copy(), cur_hi[above].copy()
        s_lo[:, j] = hi[above, j]
        recs.append(np.flatnonzero(above))
        los.append(s_lo)
        his.append(s_hi)
        cur_hi[above, j] = hi[above, j]
    return (np.concatenate(recs), np.concatenate(los).reshape(-1, d),
            np.concatenate(his).reshape(-1, d))


@dataclass(frozen=True)
class _Records:
    """The subset of records handed to :func:`.contract.check_contractions`."""

    kind: str
    root_lo: np.ndarray
    root_hi: np.ndarray
    rows: tuple

    def contractions(self):
        return tuple(a.copy() for a in self.rows)


def _problem(tree, forms, region, claim):
    """The directed HC4 and its ranges: the region's conjuncts and the cut at the claim."""
    cons = conjuncts(region.constraint)
    exprs = [e for e, _, _ in cons]
    ranges = [(a, b) for _, a, b in cons]
    if tree.kind != "empty":
        for f in forms:
            exprs.append(sp.sympify(f))
            ranges.append((claim, math.inf) if tree.kind == "sup" else (-math.inf, claim))
    return DirectedHC4(region.symbols, exprs), ranges


def directed_records(tree, forms, region, claim, r) -> np.ndarray:
    """Which of the records ``r`` the directed HC4 re-proves (a boolean array over ``r``).

    Each box as created, ``B``, is contracted under the region's conjuncts and the cut at the
    claim: a result that is empty, or inside the recorded ``B'`` (a record that kept a box),
    proves that every point of ``B`` that matters lies in ``B'``. For the others every slab of
    ``B - B'`` (``B`` itself for an emptied record) is contracted, bisected up to
    :data:`SLAB_DEPTH` levels, and must come out empty.
    """
    r = np.asarray(r, dtype=np.int64)
    ok = np.zeros(r.size, dtype=bool)
    if tree.kind != "empty" and claim == (math.inf if tree.kind == "sup" else -math.inf):
        return ~ok  # a trivial claim
    if not r.size or (tree.kind != "empty" and math.isnan(claim)):
        return ok
    try:
        return _directed(tree, forms, region, claim, r)
    except (CanavError, NotImplementedError):
        return ok  # a node the checker's DAG cannot take, a malformed box: arb decides


def _directed(tree, forms, region, claim, r) -> np.ndarray:
    _, pre_lo, pre_hi, lo, hi = (a[r] for a in tree.contractions)
    hc4, ranges = _problem(tree, forms, region, claim)
    gone = np.isnan(lo).all(axis=1)
    first = contract_boxes(hc4, ranges, pre_lo, pre_hi, np.where(gone[:, None], pre_lo, lo),
                           np.where(gone[:, None], pre_hi, hi))
    ok = first.empty | (first.inside & ~gone)
    rest = np.flatnonzero(~ok)
    if not rest.size:
        return ok
    rec, p_lo, p_hi = slabs(pre_lo[rest], pre_hi[rest], lo[rest], hi[rest])
    rec = rest[rec]
    root = np.asarray(tree.root_hi, float) - np.asarray(tree.root_lo, float)
    scale = np.where(root > 0, root, 1.0)
    for depth in range(SLAB_DEPTH + 1):
        keep = ~contract_boxes(hc4, ranges, p_lo, p_hi).empty
        rec, p_lo, p_hi = rec[keep], p_lo[keep], p_hi[keep]
        if not rec.size or depth == SLAB_DEPTH:
            break
        j = np.argmax((p_hi - p_lo) / scale, axis=1)
        rows = np.arange(rec.size)
        a, b = p_lo[rows, j], p_hi[rows, j]
        m = a + (b - a) / 2.0
        split = (a < m) & (m < b)
        lo2, hi1 = p_lo.copy(), p_hi.copy()
        hi1[rows, j] = np.where(split, m, b)
        lo2[rows, j] = np.where(split, m, a)
        rec = np.concatenate([rec, rec[split]])
        p_lo = np.concatenate([p_lo, lo2[split]])
        p_hi = np.concatenate([hi1, p_hi[split]])
    ok[rest] = True
    ok[np.unique(rec)] = False
    return ok


def replay(leaves, tree, forms, region, claim, arith, refine_depth, prec, counts) -> str:
    """Re-prove every contraction record of ``tree``; the first failure named, or ``""``."""
    ids, pre_lo, pre_hi, lo, hi = tree.contractions
    rec, s_lo, s_hi = slabs(pre_lo, pre_hi, lo, hi)
    code = OUTSIDE if tree.kind == "empty" else BOUNDED
    codes = np.full(rec.size, code, dtype=np.int64)
    fast = leaves.fast(s_lo, s_hi, codes) if arith == "auto" else np.zeros(rec.size, bool)
    counts["fast"] += int(fast.sum())
    if arith == "auto" and fpu_mode.available():
        t = time.perf_counter()
        todo = np.unique(rec[~fast])
        done = todo[directed_records(tree, forms, region, claim, todo)]
        fast |= np.isin(rec, done)
        counts["hc4_directed"] += int(done.size)
        counts["hc4_directed_s"] += time.perf_counter() - t
    open_ = np.zeros(ids.size, dtype=bool)
    pending: list[int] = []

    def hc4(r) -> str:
        """The checker's arb HC4 on the records ``r`` whose slabs did not re-prove."""
        r = np.asarray(r, dtype=np.int64)
        sub = _Records(tree.kind, np.asarray(tree.root_lo), np.asarray(tree.root_hi),
                       (ids[r], pre_lo[r], pre_hi[r], lo[r], hi[r]))
        t = time.perf_counter()
        res = check_contractions(sub, None if tree.kind == "empty" else forms,
                                 region.constraint, region.symbols, claim, prec=prec)
        counts["hc4_arb"] += int(r.size)
        counts["hc4_arb_s"] += time.perf_counter() - t
        return "" if res.ok else f"contraction: {res.message}"

    for n in np.flatnonzero(~fast):
        r = int(rec[n])
        if open_[r]:
            continue
        a, b = tuple(s_lo[n].tolist()), tuple(s_hi[n].tolist())
        if not (leaves.prove(a, b, code, refine_depth) or leaves.prove(a, b, code, 0)):
            open_[r] = True
            pending.append(r)
            if len(pending) == _CHUNK:  # a false record ends the replay at its chunk
                msg = hc4(sorted(pending))
                if msg:
                    return msg
                pending = []
    if pending:
        msg = hc4(sorted(pending))
        if msg:
            return msg
    counts["contractions"] += int(ids.size)
    return ""
