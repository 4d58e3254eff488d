"""Coarsen a proof tree against its final claim before it goes into a certificate.

The branch and bound splits boxes while its incumbent is still weak; many subtrees would have
been unnecessary had the final sound side been known. :func:`coarsen` re-evaluates every box of
a tree against the final claim (vectorized interval arithmetic, the engine's own evaluators) and
replaces each maximal subtree whose root box already proves the claim (certainly outside the
region, or the objective's enclosure within the claim) by one leaf. The result describes a
partition of the same root box with the same claim and far fewer leaves, so the checker's scalar
arb replay is correspondingly faster. Coarsening is an optimisation only: whatever it produces is
re-proved leaf by leaf by the checker, so it cannot make a false claim pass.
"""

from __future__ import annotations

import math

import numpy as np

from canav_verify.bounds import _compile
from canav_verify.bounds.proof import BOUNDED, OUTSIDE, ProofTree

__all__ = ["coarsen"]

_CHUNK = 65_536


def _provable(tree: ProofTree, region, f_expr, claim: float):
    """Per box id: (proves the claim, is certainly outside)."""
    lo, hi = tree.box_arrays()
    n = lo.shape[0]
    outside = np.zeros(n, dtype=bool)
    proves = np.zeros(n, dtype=bool)
    E = None if tree.kind == "empty" else _compile.interval_evaluator(region.symbols, [f_expr])
    live = np.flatnonzero(~np.isnan(lo[:, 0]))  # emptied boxes (contractions) keep their leaf
    for a in range(0, live.size, _CHUNK):
        idx = live[a:a + _CHUNK]
        _, out = region.classify(lo[idx], hi[idx])
        outside[idx] = out
        if E is not None and math.isfinite(claim):
            LO, HI = E(lo[idx], hi[idx])
            with np.errstate(invalid="ignore"):
                ok = HI[:, 0] <= claim if tree.kind == "sup" else LO[:, 0] >= claim
            proves[idx] = out | ok
        else:
            proves[idx] = out
    return proves, outside


def coarsen(tree: ProofTree, region, f_expr, claim: float | None = None) -> ProofTree:
    """A tree with the same root and claim whose provable subtrees are collapsed into leaves.

    Parameters
    ----------
    tree : ProofTree
    region : Region
        The region the tree is about.
    f_expr : sympy.Expr or None
        The objective (None for an emptiness tree).
    claim : float, optional
        The sound side the certificate records (default: the tree's bound).
    """
    claim = tree.bound if claim is None else float(claim)
    if tree.n_splits == 0:
        return tree
    proves, outside = _provable(tree, region, f_expr, claim)
    old_codes = np.zeros(tree.n_boxes, dtype=np.uint8)
    old_codes[tree.leaf_ids()] = tree.leaf_codes
    new_of = {0: 0}
    parents, dims = [], []
    for k, (p, j) in enumerate(zip(tree.split_parent.tolist(), tree.split_dim.tolist(),
                                   strict=True)):
        if p not in new_of or proves[p]:
            continue  # the box is gone (inside a collapsed subtree) or becomes a leaf
        kk = len(parents)
        parents.append(new_of[p])
        dims.append(j)
        new_of[2 * k + 1] = 2 * kk + 1
        new_of[2 * k + 2] = 2 * kk + 2
    split_new = set(parents)
    leaves_old = sorted((new, old) for old, new in new_of.items() if new not in split_new)
    codes = []
    for _new, old in leaves_old:
        if proves[old]:
            codes.append(OUTSIDE if outside[old] else BOUNDED)
        else:
            codes.append(old_codes[old])  # an original leaf, kept with its own claim
    if tree.kind == "empty":
        codes = [OUTSIDE] * len(codes)
    # contractions of the boxes that remain, renumbered (a kept box keeps its contracted form)
    rows = [(new_of[int(b)], k) for k, b in enumerate(tree.contract_ids) if int(b) in new_of]
    rows.sort()
    r = np.array([k for _, k in rows], dtype=np.int64)
    return ProofTree(kind=tree.kind, bound=tree.bound, symbols=tree.symbols,
                     root_lo=tree.root_lo, root_hi=tree.root_hi,
                     split_parent=np.array(parents, dtype=np.int32),
                     split_dim=np.array(dims, dtype=np.uint8),
                     leaf_codes=np.array(codes, dtype=np.uint8),
                     multipliers=tree.multipliers,
                     contract_ids=np.array([b for b, _ in rows], dtype=np.int32),
                     contract_lo=tree.contract_lo[r], contract_hi=tree.contract_hi[r])
