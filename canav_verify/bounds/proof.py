"""Proof trees: the bisection tree of a branch and bound run, compact and replayable.

The tree records split decisions only. Box ids are allocated sequentially: the root box is id 0,
and the ``k``-th split (in the order the engine made them) cuts box ``split_parent[k]`` along
dimension ``split_dim[k]`` at the float midpoint ``lo + (hi - lo) / 2`` (:func:`split_point`,
computed the same way by the engine and the replay) into the children ``2k + 1`` (lower half) and
``2k + 2`` (upper half). The leaves are the ids never split, in increasing order, and each carries
a claim:

* ``OUTSIDE`` (0): the region's constraint is certainly false on the leaf box;
* ``BOUNDED`` (1): on the leaf box (within the region) the objective is ``<= bound`` (kind
  ``"sup"``) or ``>= bound`` (kind ``"inf"``), where ``bound`` is the bracket's sound side.

A tree of kind ``"empty"`` proves that a region is empty: every leaf is ``OUTSIDE``.

Contractions (issue 21): a box may be narrowed by constraint propagation
(:mod:`canav_verify.bounds.contractor`) right after it is created. The record lists the box
ids, in increasing order, with the contracted corners (``contract_lo``/``contract_hi``; a row of
NaN: the box was emptied). A contracted box replaces the created one: it is what is split next
or what the leaf claim is about. The part removed, the created box minus the contracted one,
holds no point of the region whose objective could beat the claim (``f <= bound`` is not
violated there for a sup, ``f >= bound`` for an inf; no point of the region for an ``"empty"``
tree); the checker re-proves that independently (:mod:`canav_verify.checker.contract`).

JSON form (:meth:`ProofTree.to_dict`): floats as ``float.hex`` strings (exact), arrays as base64 of
little-endian ``int32`` (parents) and ``uint8`` (dims) bytes and of the bit-packed leaf claims; no
compression, so the text is byte-for-byte deterministic on every platform.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = [
    "BOUNDED",
    "FORMAT",
    "OUTSIDE",
    "SPLIT_RULE",
    "ProofTree",
    "TreeStructureError",
    "split_point",
]

OUTSIDE = 0
BOUNDED = 1
FORMAT = "canav-bisection/1"
SPLIT_RULE = ("split k cuts box split_parent[k] along split_dim[k] at lo + (hi - lo) / 2 "
              "(IEEE double); children 2k+1 (lower half) and 2k+2 (upper half); root id 0")
TREE_KINDS = ("sup", "inf", "empty")


class TreeStructureError(ArgumentError):
    """A proof tree whose split record does not describe a partition of its root box."""


def split_point(lo, hi):
    """The split coordinate ``lo + (hi - lo) / 2`` (vectorized; the one rule of every split)."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    return lo + (hi - lo) / 2.0


def _hex(v) -> str:
    return float(v).hex()


def _unhex(s, name: str) -> float:
    try:
        return float.fromhex(s) if isinstance(s, str) else float(s)
    except (TypeError, ValueError) as err:
        raise ArgumentError(f"{name}: not a float (hex) value: {s!r}") from err


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(a.tobytes()).decode("ascii")


def _unb64(s, dtype, name: str) -> np.ndarray:
    try:
        raw = base64.b64decode(s.encode("ascii"), validate=True)
        return np.frombuffer(raw, dtype=dtype).copy()
    except (AttributeError, ValueError) as err:
        raise ArgumentError(f"{name}: not base64 of {np.dtype(dtype).str} values") from err


def _frozen(a, dtype) -> np.ndarray:
    out = np.array(a, dtype=dtype).reshape(-1)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class ProofTree:
    """The bisection tree of one bound (see the module docstring for the id rule).

    Attributes
    ----------
    kind : {"sup", "inf", "empty"}
    bound : float
        The claimed sound side (``U`` for a sup, ``L`` for an inf; ``nan`` for ``"empty"``).
    symbols : tuple of str
        Names of the box dimensions, in order.
    root_lo, root_hi : numpy.ndarray
        The root box.
    split_parent : numpy.ndarray of int32
        Box id cut by each split, in order.
    split_dim : numpy.ndarray of uint8
        Dimension cut by each split.
    leaf_codes : numpy.ndarray of uint8
        ``OUTSIDE`` or ``BOUNDED`` per leaf, leaves in increasing id order.
    multipliers : tuple of (int, float)
        Lagrange multipliers ``(k, lambda_k)`` of the relaxed one-sided forms
        (:func:`canav_verify.bounds.centered.relaxed_forms`) that may bound a ``BOUNDED`` leaf;
        empty for a tree proved by enclosures of the objective alone.
    contract_ids : numpy.ndarray of int32
        Ids of the contracted boxes, increasing (empty: no contraction).
    contract_lo, contract_hi : numpy.ndarray of float64, shape ``(len(contract_ids), d)``
        Their contracted corners; NaN rows for emptied boxes.
    """

    kind: str
    bound: float
    symbols: tuple
    root_lo: np.ndarray
    root_hi: np.ndarray
    split_parent: np.ndarray
    split_dim: np.ndarray
    leaf_codes: np.ndarray
    multipliers: tuple = ()
    contract_ids: np.ndarray = ()
    contract_lo: np.ndarray = ()
    contract_hi: np.ndarray = ()

    def __post_init__(self):
        if self.kind not in TREE_KINDS:
            raise ArgumentError(f"kind: must be one of {TREE_KINDS}, got {self.kind!r}")
        set_ = object.__setattr__
        set_(self, "bound", float(self.bound))
        set_(self, "symbols", tuple(str(s) for s in self.symbols))
        set_(self, "root_lo", _frozen(self.root_lo, np.float64))
        set_(self, "root_hi", _frozen(self.root_hi, np.float64))
        set_(self, "split_parent", _frozen(self.split_parent, np.int32))
        set_(self, "split_dim", _frozen(self.split_dim, np.uint8))
        set_(self, "leaf_codes", _frozen(self.leaf_codes, np.uint8))
        try:
            mult = tuple((int(k), float(v)) for k, v in self.multipliers)
        except (TypeError, ValueError) as err:
            raise ArgumentError("multipliers: expected pairs (k, lambda)") from err
        if any(k < 0 or not (v >= 0 and math.isfinite(v)) for k, v in mult):
            raise ArgumentError("multipliers: indices and multipliers must be >= 0 and finite")
        set_(self, "multipliers", mult)
        d = len(self.symbols)
        set_(self, "contract_ids", _frozen(self.contract_ids, np.int32))
        m = self.contract_ids.size
        for name in ("contract_lo", "contract_hi"):
            a = np.array(getattr(self, name), dtype=np.float64).reshape(m, d) if m else \
                np.zeros((0, d))
            a.flags.writeable = False
            set_(self, name, a)
        if m and np.any(np.diff(self.contract_ids) <= 0):
            raise ArgumentError("contract_ids: must be strictly increasing")
        if self.root_lo.shape != (d,) or self.root_hi.shape != (d,):
            raise ArgumentError(f"root_lo/root_hi: expected {d} values each")
        if self.split_parent.shape != self.split_dim.shape:
            raise ArgumentError("split_dim: must have one entry per split_parent entry")
        if self.leaf_codes.shape != (self.n_splits + 1,):
            raise TreeStructureError(
                f"leaf_codes: a tree with {self.n_splits} splits has {self.n_splits + 1} leaves, "
                f"got {self.leaf_codes.size} claims")
        if np.any(self.leaf_codes > BOUNDED):
            raise ArgumentError("leaf_codes: claims must be 0 (outside) or 1 (bounded)")

    # ---- structure --------------------------------------------------------------------------
    @property
    def n_splits(self) -> int:
        """Number of splits."""
        return int(self.split_parent.size)

    @property
    def n_leaves(self) -> int:
        """Number of leaves (``n_splits + 1``)."""
        return self.n_splits + 1

    @property
    def n_boxes(self) -> int:
        """Number of boxes in the tree (``2 n_splits + 1``)."""
        return 2 * self.n_splits + 1

    def leaf_ids(self) -> np.ndarray:
        """Ids of the leaves, increasing (raises :class:`TreeStructureError` if malformed)."""
        self.check_structure()
        split = np.zeros(self.n_boxes, dtype=bool)
        split[self.split_parent] = True
        return np.flatnonzero(~split)

    def check_structure(self) -> None:
        """Check that the split record describes a binary tree over the root box.

        Each split must cut a box that already exists (id ``< 2k + 1``) and has not been cut
        before, along an existing dimension. With that, the leaves partition the root box (each
        split replaces a box by two halves that cover it; :meth:`leaf_boxes` also checks that
        every split point lies within its box).

        Raises
        ------
        TreeStructureError
        """
        p = self.split_parent.astype(np.int64)
        k = np.arange(p.size, dtype=np.int64)
        bad = np.flatnonzero((p < 0) | (p >= 2 * k + 1))
        if bad.size:
            j = int(bad[0])
            raise TreeStructureError(
                f"split_parent[{j}]: box {int(p[j])} does not exist before split {j}")
        if np.unique(p).size != p.size:
            vals, counts = np.unique(p, return_counts=True)
            raise TreeStructureError(
                f"split_parent: box {int(vals[counts > 1][0])} is split more than once")
        d = len(self.symbols)
        if self.split_dim.size and int(self.split_dim.max()) >= d:
            raise TreeStructureError(f"split_dim: dimension >= {d} in the split record")

    def box_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Every box of the tree: arrays ``lo, hi`` of shape ``(n_boxes, d)`` indexed by id.

        Raises
        ------
        TreeStructureError
            If the record is malformed or a split point falls outside its box.
        """
        return self._boxes()[:2]

    def _boxes(self):
        """Every box (contracted) and, per contraction, the box as created: ``(lo, hi, pre_lo,
        pre_hi)``."""
        self.check_structure()
        n, d = self.n_splits, len(self.symbols)
        lo = np.empty((2 * n + 1, d), dtype=np.float64)
        hi = np.empty_like(lo)
        lo[0], hi[0] = self.root_lo, self.root_hi
        if np.any(~(self.root_lo <= self.root_hi)):
            raise TreeStructureError("root: lower corner above upper corner (or NaN)")
        cids = self.contract_ids.astype(np.int64)
        if cids.size and (cids[0] < 0 or cids[-1] >= 2 * n + 1):
            raise TreeStructureError("contract_ids: a contracted box that does not exist")
        crow = np.full(2 * n + 1, -1, dtype=np.int64)
        crow[cids] = np.arange(cids.size)
        pre_lo = np.empty((cids.size, d))
        pre_hi = np.empty((cids.size, d))

        def contract(ids):
            ids = ids[crow[ids] >= 0]
            if not ids.size:
                return
            r = crow[ids]
            pre_lo[r], pre_hi[r] = lo[ids], hi[ids]
            clo, chi = self.contract_lo[r], self.contract_hi[r]
            gone = np.isnan(clo).all(axis=1) & np.isnan(chi).all(axis=1)
            ok = gone | ((lo[ids] <= clo) & (clo <= chi) & (chi <= hi[ids])).all(axis=1)
            if not ok.all():
                raise TreeStructureError(
                    f"contract_lo/contract_hi: box {int(ids[~ok][0])} is not contracted inside "
                    "itself")
            lo[ids], hi[ids] = clo, chi

        contract(np.zeros(1, dtype=np.int64))
        parent = self.split_parent.astype(np.int64)
        dim = self.split_dim.astype(np.int64)
        k0 = 0
        while k0 < n:
            # the largest run of splits whose parents all exist before split k0
            ready = parent[k0:] < 2 * k0 + 1
            k1 = n if ready.all() else k0 + int(np.argmin(ready))
            ks = np.arange(k0, k1)
            p, j = parent[ks], dim[ks]
            plo, phi = lo[p], hi[p]
            mid = split_point(plo[np.arange(ks.size), j], phi[np.arange(ks.size), j])
            a, b = plo[np.arange(ks.size), j], phi[np.arange(ks.size), j]
            if np.any(~((a <= mid) & (mid <= b))):
                bad = int(ks[np.flatnonzero(~((a <= mid) & (mid <= b)))[0]])
                raise TreeStructureError(f"split {bad}: split point outside its box")
            c1, c2 = 2 * ks + 1, 2 * ks + 2
            lo[c1], hi[c1] = plo, phi
            lo[c2], hi[c2] = plo, phi
            hi[c1, j] = mid
            lo[c2, j] = mid
            contract(np.concatenate([c1, c2]))
            k0 = k1
        return lo, hi, pre_lo, pre_hi

    def contractions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The contractions: ``(ids, pre_lo, pre_hi, lo, hi)``, each box as created and as
        contracted (NaN rows: emptied)."""
        _, _, pre_lo, pre_hi = self._boxes()
        return (self.contract_ids.astype(np.int64), pre_lo, pre_hi, self.contract_lo.copy(),
                self.contract_hi.copy())

    def leaves(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The leaf boxes and their claims: ``(lo, hi, codes)``, leaves in increasing id order."""
        lo, hi = self.box_arrays()
        ids = self.leaf_ids()
        return lo[ids], hi[ids], self.leaf_codes.copy()

    def iter_leaves(self) -> Iterator[tuple[np.ndarray, np.ndarray, int]]:
        """Iterate ``(lo, hi, code)`` over the leaves."""
        lo, hi, codes = self.leaves()
        for i in range(codes.size):
            yield lo[i], hi[i], int(codes[i])

    # ---- equality and JSON ------------------------------------------------------------------
    def __eq__(self, other) -> bool:
        if not isinstance(other, ProofTree):
            return NotImplemented
        same_bound = (self.bound == other.bound
                      or (math.isnan(self.bound) and math.isnan(other.bound)))
        return (self.kind == other.kind and same_bound and self.symbols == other.symbols
                and all(np.array_equal(getattr(self, f), getattr(other, f))
                        for f in ("root_lo", "root_hi", "split_parent", "split_dim",
                                  "leaf_codes"))
                and self.multipliers == other.multipliers
                and all(np.array_equal(getattr(self, f), getattr(other, f), equal_nan=True)
                        for f in ("contract_ids", "contract_lo", "contract_hi")))

    __hash__ = None

    def __repr__(self) -> str:
        n_out = int(np.count_nonzero(self.leaf_codes == OUTSIDE))
        return (f"ProofTree(kind={self.kind!r}, bound={self.bound!r}, symbols={self.symbols}, "
                f"splits={self.n_splits}, leaves={self.n_leaves} ({n_out} outside))")

    def to_dict(self) -> dict:
        """Compact, deterministic JSON form (see the module docstring)."""
        return {
            "format": FORMAT,
            "kind": self.kind,
            "bound": _hex(self.bound),
            "symbols": list(self.symbols),
            "root": {"lo": [_hex(v) for v in self.root_lo],
                     "hi": [_hex(v) for v in self.root_hi]},
            "split_rule": SPLIT_RULE,
            "n_splits": self.n_splits,
            "split_parent": _b64(self.split_parent.astype("<i4")),
            "split_dim": _b64(self.split_dim.astype("u1")),
            "leaf_claims": _b64(np.packbits(self.leaf_codes.astype(bool), bitorder="little")),
        } | ({"multipliers": [[k, _hex(v)] for k, v in self.multipliers]}
             if self.multipliers else {}) | ({"contractions": {
                 "ids": _b64(self.contract_ids.astype("<i4")),
                 "lo": _b64(self.contract_lo.astype("<f8")),
                 "hi": _b64(self.contract_hi.astype("<f8"))}}
             if self.contract_ids.size else {})

    @classmethod
    def from_dict(cls, data: Mapping) -> ProofTree:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        ArgumentError
            On a missing field, a wrong format tag or undecodable arrays.
        """
        try:
            if data["format"] != FORMAT:
                raise ArgumentError(f"format: expected {FORMAT!r}, got {data['format']!r}")
            n = int(data["n_splits"])
            parent = _unb64(data["split_parent"], "<i4", "split_parent")
            dim = _unb64(data["split_dim"], "u1", "split_dim")
            bits = _unb64(data["leaf_claims"], "u1", "leaf_claims")
            if parent.size != n or dim.size != n:
                raise TreeStructureError(
                    f"n_splits: {n} splits declared, {parent.size} parents and {dim.size} dims")
            if bits.size != (n + 1 + 7) // 8:
                raise TreeStructureError(f"leaf_claims: expected {n + 1} bit-packed claims")
            codes = np.unpackbits(bits, count=n + 1, bitorder="little")
            return cls(kind=data["kind"], bound=_unhex(data["bound"], "bound"),
                       symbols=tuple(data["symbols"]),
                       root_lo=[_unhex(v, "root.lo") for v in data["root"]["lo"]],
                       root_hi=[_unhex(v, "root.hi") for v in data["root"]["hi"]],
                       split_parent=parent, split_dim=dim, leaf_codes=codes,
                       multipliers=tuple((k, _unhex(v, "multipliers"))
                                         for k, v in data.get("multipliers", ())),
                       **_contractions(data.get("contractions"), len(data["symbols"])))
        except KeyError as err:
            raise ArgumentError(f"data: missing proof-tree field {err.args[0]!r}") from err


def _contractions(data, d: int) -> dict:
    if data is None:
        return {}
    try:
        ids = _unb64(data["ids"], "<i4", "contractions.ids")
        lo = _unb64(data["lo"], "<f8", "contractions.lo")
        hi = _unb64(data["hi"], "<f8", "contractions.hi")
    except (KeyError, TypeError) as err:
        raise ArgumentError("contractions: expected 'ids', 'lo' and 'hi'") from err
    if lo.size != ids.size * d or hi.size != ids.size * d:
        raise TreeStructureError(f"contractions: expected {ids.size} boxes of {d} sides")
    return {"contract_ids": ids, "contract_lo": lo.reshape(-1, d),
            "contract_hi": hi.reshape(-1, d)}
