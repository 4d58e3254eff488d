"""The NF branch and bound: a worklist of boxes over ``(q, x)``, closed in vectorized batches.

Boxes are taken depth first in batches of up to :data:`BATCH` (the newest open boxes); each is
closed by a claim (:mod:`.closing`) or bisected at its split point along the side of largest
smear of the field (:func:`.closing.smear_dims`; the side is recorded). The run ends when
no box is left (every leaf closed), or when ``max_boxes`` boxes were examined or ``budget_s``
seconds passed: the boxes still open are then UNDECIDED leaves.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from canav_verify.navigation.closing import OPEN, close_batch, smear_dims
from canav_verify.navigation.record import (
    NO_CRITICAL,
    OUTSIDE,
    RADIAL,
    SADDLES,
    UNDECIDED,
    NavigationTree,
    split_point,
)

__all__ = ["SearchOutcome", "run_search"]

BATCH = 16384


@dataclass(frozen=True)
class SearchOutcome:
    """The tree, the number of boxes examined, whether it ran out of budget, and the open boxes."""

    tree: NavigationTree
    boxes: int
    exhausted: bool
    undecided_lo: np.ndarray
    undecided_hi: np.ndarray


def run_search(ev, kappa, *, max_boxes: int, budget_s: float, progress=None) -> SearchOutcome:
    """Run the branch and bound (see the module docstring)."""
    region = ev.region
    rlo, rhi = region.root
    q = ev.psi.dim
    saddle_width = 0.05 * float(np.max(rhi - rlo))
    stack = [(rlo[None, :].copy(), rhi[None, :].copy(), np.zeros(1, dtype=np.int64))]
    parents, dims = [], []
    n_splits = 0
    leaf_ids, leaf_codes, leaf_con, leaf_vec, leaf_mask, leaf_rad = [], [], [], [], [], []
    boxes = 0
    t0 = time.perf_counter()
    exhausted = False
    while stack:
        if boxes >= max_boxes or time.perf_counter() - t0 > budget_s:
            exhausted = True
            break
        parts = [stack.pop()]
        size = parts[0][0].shape[0]
        while stack and size + stack[-1][0].shape[0] <= BATCH:
            parts.append(stack.pop())
            size += parts[-1][0].shape[0]
        lo, hi, ids = (np.concatenate([p[k] for p in parts]) for k in range(3))
        if lo.shape[0] > BATCH:
            stack.append((lo[BATCH:], hi[BATCH:], ids[BATCH:]))
            lo, hi, ids = lo[:BATCH], hi[:BATCH], ids[:BATCH]
        boxes += lo.shape[0]
        cl = close_batch(ev, lo, hi, kappa, saddle_width=saddle_width)
        done = cl.code != OPEN
        leaf_ids.append(ids[done])
        leaf_codes.append(cl.code[done])
        leaf_con.append(cl.constraint[done])
        leaf_vec.append(cl.vector[done])
        leaf_mask.append(cl.mask[done])
        leaf_rad.append(cl.radial[done])
        op = ~done
        if op.any():
            plo, phi, pid = lo[op], hi[op], ids[op]
            j = smear_dims(ev, plo, phi, kappa)
            k = n_splits + np.arange(pid.size, dtype=np.int64)
            n_splits += pid.size
            parents.append(pid)
            dims.append(j)
            r = np.arange(pid.size)
            mid = split_point(plo[r, j], phi[r, j])
            alo, ahi = plo.copy(), phi.copy()
            ahi[r, j] = mid
            blo, bhi = plo.copy(), phi.copy()
            blo[r, j] = mid
            stack.append((np.concatenate([alo, blo]), np.concatenate([ahi, bhi]),
                          np.concatenate([2 * k + 1, 2 * k + 2])))
        if progress is not None:
            progress(boxes, sum(s[0].shape[0] for s in stack))
    und_lo = np.concatenate([s[0] for s in stack]) if stack else np.zeros((0, region.dim))
    und_hi = np.concatenate([s[1] for s in stack]) if stack else np.zeros((0, region.dim))
    if stack:
        und_ids = np.concatenate([s[2] for s in stack])
        leaf_ids.append(und_ids)
        leaf_codes.append(np.full(und_ids.size, UNDECIDED, dtype=np.uint8))
        for lst, shape, dt in ((leaf_con, (und_ids.size,), np.uint8),
                               (leaf_vec, (und_ids.size, q), np.float64),
                               (leaf_mask, (und_ids.size,), np.int64),
                               (leaf_rad, (und_ids.size,), np.int8)):
            lst.append(np.zeros(shape, dtype=dt))
    ids = np.concatenate(leaf_ids)
    order = np.argsort(ids, kind="stable")
    codes = np.concatenate(leaf_codes)[order]
    con = np.concatenate(leaf_con)[order]
    vec = np.concatenate(leaf_vec)[order]
    msk = np.concatenate(leaf_mask)[order]
    rad = np.concatenate(leaf_rad)[order]
    has_vec = (codes == NO_CRITICAL) | np.isin(codes, SADDLES)
    has_mask = has_vec | (codes == RADIAL)
    tree = NavigationTree(
        dim=region.dim, root_lo=rlo, root_hi=rhi,
        split_parent=np.concatenate(parents) if parents else np.zeros(0, np.int64),
        split_dim=np.concatenate(dims) if dims else np.zeros(0, np.int64),
        claims=codes, constraint=con[codes == OUTSIDE], vectors=vec[has_vec],
        masks=msk[has_mask], radial=rad[codes == RADIAL])
    return SearchOutcome(tree, boxes, exhausted, und_lo, und_hi)
