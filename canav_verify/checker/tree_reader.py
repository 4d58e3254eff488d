"""The checker's own reader of recorded bisection trees (``canav-bisection/1``).

Decodes the JSON form (floats as ``float.hex``, base64 little-endian arrays) and rebuilds the
leaf boxes split by split, in plain Python floats: split ``k`` cuts the still uncut box
``split_parent[k]`` along ``split_dim[k]`` at ``lo + (hi - lo) / 2`` into children ``2k + 1``
(lower half) and ``2k + 2`` (upper half). Any record that does not describe a partition of the
root box is refused with the item it breaks.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class RecordedTree:
    """A decoded tree: its kind, claimed bound, dimensions, root, leaves and multipliers."""

    kind: str
    bound: float
    symbols: tuple
    root_lo: tuple
    root_hi: tuple
    leaves: tuple
    multipliers: tuple


def _float(v, what: str) -> float:
    try:
        return float.fromhex(v) if isinstance(v, str) else float(v)
    except (TypeError, ValueError):
        raise TreeError(f"{what}: not a float (hex) value: {v!r}") from None


def _ints(s, width: int, signed: bool, what: str) -> list[int]:
    try:
        raw = base64.b64decode(s.encode("ascii"), validate=True)
    except (AttributeError, ValueError):
        raise TreeError(f"{what}: not base64") from None
    if len(raw) % width:
        raise TreeError(f"{what}: {len(raw)} bytes is not a whole number of {width}-byte values")
    return [int.from_bytes(raw[i:i + width], "little", signed=signed)
            for i in range(0, len(raw), width)]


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
    boxes = {0: (list(lo0), list(hi0))}
    for k, (p, j) in enumerate(zip(parents, dims, strict=True)):
        if p not in boxes:
            raise TreeError(f"split {k}: box {p} does not exist or is already split")
        if not 0 <= j < d:
            raise TreeError(f"split {k}: dimension {j} of {d}")
        lo, hi = boxes.pop(p)
        mid = lo[j] + (hi[j] - lo[j]) / 2.0
        if not lo[j] <= mid <= hi[j]:
            raise TreeError(f"split {k}: split point outside its box")
        lo1, hi1, lo2, hi2 = list(lo), list(hi), list(lo), list(hi)
        hi1[j] = lo2[j] = mid
        boxes[2 * k + 1] = (lo1, hi1)
        boxes[2 * k + 2] = (lo2, hi2)
    codes = [(bits[i // 8] >> (i % 8)) & 1 for i in range(n + 1)]
    leaves = tuple(Leaf(i, tuple(boxes[i][0]), tuple(boxes[i][1]), c)
                   for i, c in zip(sorted(boxes), codes, strict=True))
    return RecordedTree(kind, bound, symbols, lo0, hi0, leaves, mult)
