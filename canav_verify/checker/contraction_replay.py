"""The checker's replay of contraction records (issue 21), through its own leaf tests.

A contraction replaces a box ``B`` as created by a smaller box ``B'`` (or empties it); the claim
is that ``B - B'`` holds no point that matters: no point of the region at all for an emptiness
tree, no point of the region beyond the claim otherwise. That is exactly a leaf claim on the
removed part, so the replay cuts ``B - B'`` into at most two slabs per dimension (closed boxes
whose union with ``B'`` is ``B``) and re-proves every slab like a leaf of
:mod:`.leaf_replay`: ``OUTSIDE`` for an emptiness tree, ``BOUNDED`` (certainly outside the region,
or the objective within the claim) otherwise. The fast directed-rounding pass decides most
slabs at once; the rest go to arb leaf by leaf with the same refinement; a record whose slabs
still do not re-prove gets the checker's arb HC4 (:mod:`.contract`) before it fails. No backward
(inverse) operation is trusted on the fast path: only forward enclosures of the slabs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from canav_verify.checker.contract import check_contractions
from canav_verify.checker.tree_reader import BOUNDED, OUTSIDE

__all__ = ["replay", "slabs"]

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


def replay(leaves, tree, forms, region, claim, arith, refine_depth, prec, counts) -> str:
    """Re-prove every contraction record of ``tree``; the first failure named, or ``""``."""
    ids, pre_lo, pre_hi, lo, hi = tree.contractions
    rec, s_lo, s_hi = slabs(pre_lo, pre_hi, lo, hi)
    code = OUTSIDE if tree.kind == "empty" else BOUNDED
    codes = np.full(rec.size, code, dtype=np.int64)
    fast = leaves.fast(s_lo, s_hi, codes) if arith == "auto" else np.zeros(rec.size, bool)
    counts["fast"] += int(fast.sum())
    open_ = np.zeros(ids.size, dtype=bool)
    pending: list[int] = []

    def hc4(r) -> str:
        """The checker's arb HC4 on the records ``r`` whose slabs did not re-prove."""
        r = np.asarray(r, dtype=np.int64)
        sub = _Records(tree.kind, np.asarray(tree.root_lo), np.asarray(tree.root_hi),
                       (ids[r], pre_lo[r], pre_hi[r], lo[r], hi[r]))
        res = check_contractions(sub, None if tree.kind == "empty" else forms,
                                 region.constraint, region.symbols, claim, prec=prec)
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
