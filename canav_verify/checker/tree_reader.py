"""The checker's own reader of recorded bisection trees (``canav-bisection/1``).

Decodes the JSON form (floats as ``float.hex``, base64 little-endian arrays) and rebuilds the
leaf boxes split by split: split ``k`` cuts the still uncut box ``split_parent[k]`` along
``split_dim[k]`` at ``lo + (hi - lo) / 2`` into children ``2k + 1`` (lower half) and ``2k + 2``
(upper half). The boxes are rebuilt generation by generation in numpy (a split's generation is
its parent's plus one; every split of a generation is computed at once, the same IEEE
operations as one at a time). Contraction records (issue 21: box ids, contracted corners, NaN
rows for emptied boxes) replace a box, as created, by its contraction; the reader keeps each
created box beside its contraction, for the replay to re-prove the removed part. Any record that
does not describe a partition of the root box is refused with the item it breaks.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass

import numpy as np

from canav_verify.errors import CanavError

__all__ = ["OUTSIDE", "Leaf", "RecordedTree", "TreeError", "read_tree"]

FORMAT = "canav-bisection/1"
OUTSIDE, BOUNDED = 0, 1


class TreeError(CanavError):
    """A recorded tree that cannot be read or is not a partition of its root box."""


@dataclass(frozen=True)
class Leaf:
    """One leaf box and its claim (``OUTSIDE`` or ``BOUNDED``)."""

    box_id: int
    lo: tuple
    hi: tuple
    code: int


@dataclass(frozen=True, eq=False)
class RecordedTree:
    """A decoded tree: its kind, claimed bound, dimensions, root, leaves and multipliers.

    Attributes
    ----------
    leaf_ids, leaf_codes : numpy.ndarray
        Leaf box ids (increasing) and their claims.
    leaf_lo, leaf_hi : numpy.ndarray, shape ``(n_leaves, d)``
        Leaf boxes (as contracted; NaN rows: emptied by a contraction).
    contractions : tuple
        ``(ids, pre_lo, pre_hi, lo, hi)``: each contracted box as created and as contracted.
    """

    kind: str
    bound: float
    symbols: tuple
    root_lo: tuple
    root_hi: tuple
    leaf_ids: np.ndarray
    leaf_lo: np.ndarray
    leaf_hi: np.ndarray
    leaf_codes: np.ndarray
    multipliers: tuple
    contractions: tuple = ()

    @property
    def leaves(self) -> tuple:
        """The leaves as :class:`Leaf` objects (Python floats)."""
        return tuple(Leaf(int(i), tuple(a), tuple(b), int(c)) for i, a, b, c in zip(
            self.leaf_ids, self.leaf_lo.tolist(), self.leaf_hi.tolist(), self.leaf_codes,
            strict=True))

    @property
    def n_leaves(self) -> int:
        return int(self.leaf_ids.size)


def _float(v, what: str) -> float:
    try:
        return float.fromhex(v) if isinstance(v, str) else float(v)
    except (TypeError, ValueError):
        raise TreeError(f"{what}: not a float (hex) value: {v!r}") from None


def _raw(s, what: str) -> bytes:
    try:
        return base64.b64decode(s.encode("ascii"), validate=True)
    except (AttributeError, ValueError):
        raise TreeError(f"{what}: not base64") from None


def _ints(s, width: int, signed: bool, what: str) -> np.ndarray:
    raw = _raw(s, what)
    if len(raw) % width:
        raise TreeError(f"{what}: {len(raw)} bytes is not a whole number of {width}-byte values")
    dtype = {(4, True): "<i4", (1, False): "u1"}[(width, signed)]
    return np.frombuffer(raw, dtype=dtype).astype(np.int64)


def _contraction_record(data, d: int):
    if data is None:
        return np.zeros(0, np.int64), np.zeros((0, d)), np.zeros((0, d))
    try:
        ids = _ints(data["ids"], 4, True, "contractions.ids")
        raw_lo, raw_hi = _raw(data["lo"], "contractions.lo"), _raw(data["hi"], "contractions.hi")
    except (KeyError, TypeError) as err:
        raise TreeError(f"contractions: malformed ({err})") from None
    m = ids.size
    if len(raw_lo) != 8 * m * d or len(raw_hi) != 8 * m * d:
        raise TreeError(f"contractions: {m} ids need {m * d} corners each side")
    lo = np.frombuffer(raw_lo, "<f8").reshape(m, d).astype(np.float64)
    hi = np.frombuffer(raw_hi, "<f8").reshape(m, d).astype(np.float64)
    if m and np.any(np.diff(ids) <= 0):
        raise TreeError("contractions.ids: must be strictly increasing")
    return ids, lo, hi


def _generations(parents: np.ndarray) -> np.ndarray:
    """Generation of each split: 0 for a split of the root, else its parent split's plus 1."""
    k_parent = np.where(parents > 0, (parents - 1) // 2, -1)
    gen = np.zeros(parents.size, np.int64)
    for _ in range(parents.size + 1):
        new = np.where(k_parent >= 0, gen[np.maximum(k_parent, 0)] + 1, 0)
        if np.array_equal(new, gen):
            return gen
        gen = new
    raise TreeError("split_parent: not a tree")  # pragma: no cover - ruled out by the ids


def read_tree(data) -> RecordedTree:
    """Decode and rebuild a recorded tree (raises :class:`TreeError` naming what is wrong)."""
    try:
        if data["format"] != FORMAT:
            raise TreeError(f"format: expected {FORMAT!r}, got {data['format']!r}")
        kind = data["kind"]
        if kind not in ("sup", "inf", "empty"):
            raise TreeError(f"kind: {kind!r}")
        symbols = tuple(str(s) for s in data["symbols"])
        lo0 = tuple(_float(v, "root.lo") for v in data["root"]["lo"])
        hi0 = tuple(_float(v, "root.hi") for v in data["root"]["hi"])
        n = int(data["n_splits"])
        parents = _ints(data["split_parent"], 4, True, "split_parent")
        dims = _ints(data["split_dim"], 1, False, "split_dim")
        bits = base64.b64decode(data["leaf_claims"].encode("ascii"), validate=True)
        bound = _float(data["bound"], "bound")
        mult = tuple((int(k), _float(v, "multipliers")) for k, v in data.get("multipliers", ()))
        record = data.get("contractions")
    except KeyError as err:
        raise TreeError(f"missing field {err.args[0]!r}") from None
    except (TypeError, ValueError, AttributeError) as err:
        raise TreeError(f"malformed field: {err}") from None
    d = len(symbols)
    if len(lo0) != d or len(hi0) != d or not all(a <= b for a, b in zip(lo0, hi0, strict=True)):
        raise TreeError("root: not a box over the tree's dimensions")
    if len(parents) != n or len(dims) != n:
        raise TreeError(f"n_splits: {n} declared, {len(parents)} parents, {len(dims)} dims")
    if len(bits) != (n + 8) // 8:
        raise TreeError(f"leaf_claims: expected {n + 1} bit-packed claims")
    if any(k < 0 or not (v >= 0 and math.isfinite(v)) for k, v in mult):
        raise TreeError("multipliers: indices and multipliers must be >= 0 and finite")
    ks = np.arange(n, dtype=np.int64)
    bad = np.flatnonzero((parents < 0) | (parents >= 2 * ks + 1))
    if bad.size:
        k = int(bad[0])
        raise TreeError(f"split {k}: box {int(parents[k])} does not exist or is already split")
    vals, first, counts = np.unique(parents, return_index=True, return_counts=True)
    if np.any(counts > 1):
        k = int(np.sort(np.flatnonzero(parents == vals[counts > 1][0]))[1])
        raise TreeError(f"split {k}: box {int(parents[k])} does not exist or is already split")
    bad = np.flatnonzero(dims >= d)
    if bad.size:
        raise TreeError(f"split {int(bad[0])}: dimension {int(dims[bad[0]])} of {d}")
    cids, clo, chi = _contraction_record(record, d)
    if cids.size and (cids[0] < 0 or cids[-1] >= 2 * n + 1):
        raise TreeError("contractions.ids: a contracted box that does not exist")
    lo = np.empty((2 * n + 1, d))
    hi = np.empty((2 * n + 1, d))
    lo[0], hi[0] = lo0, hi0
    row = np.full(2 * n + 1, -1, np.int64)
    row[cids] = np.arange(cids.size)
    pre_lo, pre_hi = np.full((cids.size, d), np.nan), np.full((cids.size, d), np.nan)

    def contract(ids):
        ids = ids[row[ids] >= 0]
        if not ids.size:
            return
        r = row[ids]
        pre_lo[r], pre_hi[r] = lo[ids], hi[ids]
        gone = np.isnan(clo[r]).all(axis=1) & np.isnan(chi[r]).all(axis=1)
        inside = ((lo[ids] <= clo[r]) & (clo[r] <= chi[r]) & (chi[r] <= hi[ids])).all(axis=1)
        if not np.all(gone | inside):
            raise TreeError(f"contractions: box {int(ids[~(gone | inside)][0])} is not "
                            "contracted inside itself")
        lo[ids], hi[ids] = clo[r], chi[r]

    contract(np.zeros(1, np.int64))
    gen = _generations(parents)
    order = np.argsort(gen, kind="stable")
    edges = np.searchsorted(gen[order], np.arange(int(gen.max(initial=-1)) + 2))
    for g in range(edges.size - 1):
        k = order[edges[g]:edges[g + 1]]
        p, j = parents[k], dims[k]
        a, b = lo[p, j], hi[p, j]
        mid = a + (b - a) / 2.0
        bad = np.flatnonzero(~((a <= mid) & (mid <= b)))
        if bad.size:
            raise TreeError(f"split {int(k[bad].min())}: split point outside its box")
        c1, c2 = 2 * k + 1, 2 * k + 2
        lo[c1], hi[c1], lo[c2], hi[c2] = lo[p], hi[p], lo[p], hi[p]
        hi[c1, j] = mid
        lo[c2, j] = mid
        contract(np.concatenate([c1, c2]))
    is_split = np.zeros(2 * n + 1, bool)
    is_split[parents] = True
    ids = np.flatnonzero(~is_split)
    codes = np.unpackbits(np.frombuffer(bits, np.uint8), bitorder="little")[:n + 1]
    return RecordedTree(kind, bound, symbols, lo0, hi0, ids, lo[ids], hi[ids],
                        codes.astype(np.int64), mult,
                        (cids, pre_lo, pre_hi, clo, chi))
