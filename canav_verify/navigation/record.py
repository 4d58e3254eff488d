"""The navigation certificate's proof record: a bisection tree whose leaves carry claims.

Same conventions as :mod:`canav_verify.bounds.proof` (box ids: root 0, split ``k`` cuts box
``split_parent[k]`` along ``split_dim[k]`` at ``lo + (hi - lo) / 2`` into ``2k + 1`` (lower) and
``2k + 2`` (upper); leaves in increasing id order; floats as ``float.hex``; arrays as base64 of
little-endian bytes), written here without importing the bound engine so that the re-check
stays independent of it. A box is not stored: it is rebuilt from the split record
(:func:`rebuild_boxes`, a batch of leaves at a time in :meth:`NavigationTree.leaf_batches`).

Format 2 (``canav-navigation/2``, what :meth:`NavigationTree.to_dict` writes; format 1 is still
read) compresses every array with zlib before base64. When the splits are numbered breadth
first (``split_parent`` strictly increasing, as :mod:`.search` numbers them) the tree is one
bit per box, ``split_nodes`` (box i is split iff its bit is set; the k-th set bit is split k's
parent), else ``split_parent`` is written as in format 1. The vectors are written in the
narrowest of int8, float32 and float64 that holds them exactly (``vector_dtype``): the search
proves every claim with an integer vector (:func:`record_vectors`), so a vector costs a byte per
component. Leaf claims (``claims``, one ``uint8`` per leaf):

* ``OUTSIDE`` (0): constraint ``constraint[k]`` of the region is certainly false on the box
  (index ``< P``: ``beta'_k > 0`` for pair key ``k``; ``P``: ``J >= delta``; ``P + 1``: x in the
  target disc);
* ``NO_CRITICAL`` (1): ``u . F > 0`` on the box's part of the region, ``F = kappa grad J -
  J grad log beta'``, ``u`` a recorded float vector and ``S`` a recorded shell mask: for each
  pair k in S, ``u . grad beta'_k < 0`` on the box (or ``u`` vanishes on its support), so
  ``-J (u . grad beta'_k) / beta'_k >= -J (u . grad beta'_k) / sup beta'_k`` and the bound
  with ``1 / sup beta'_k`` for the shells of S is a lower bound of ``u . F`` (this positive
  one-sided scaling replaces a product weight, which vanishes where two shells meet); the
  natural enclosure or, for ``S`` empty, the mean-value form at the split point proves it;
* ``RADIAL`` (2): the same with ``u = sign * e_j``, ``e_j = (q_j - x)/||q_j - x||`` (J's cone
  point ``q_j = x``, where J is not differentiable);
* ``SADDLE`` (3): ``eta^T D_S (kappa J^2 hess psi) D_S eta < 0`` on the box, ``D_S =
  diag(w_i I_2)``, ``w_i = prod_{k in S, i in k} beta'_k > 0`` (so ``hess psi`` has a negative
  value of its quadratic form at ``D_S eta`` at every point of the box in the region);
* ``UNDECIDED`` (4): not closed (only in an inconclusive record);
* ``SADDLE_CENTRED`` (5): ``eta^T (kappa J^2 hess psi) eta < 0`` on the box (mask 0), proved
  by the centred form at the split point c: ``Q(c) + grad_z Q(box) . (box - c)`` with the
  third derivatives of J and log beta' (:mod:`.centred`);
* ``SADDLE_RADIAL`` (6): the same form bounded as ``sup P - kappa inf S^2`` with ``P = kappa J
  H[eta, eta] - J^2 hess log beta'[eta, eta]``, ``S = grad J . eta``, H and S composed per
  term of J (:func:`.centred.saddle_radial`; mask 0);
* ``SADDLE_ANGULAR`` (7): ``W W psi < 0`` on the box, ``W = sum_j w_j V_j`` the field turning
  robot j about x with weight ``w_j`` (:mod:`.angular`); the vector holds ``w`` then zeros
  (mask 0).
* ``SADDLE_CONE`` (8): ``E_j < 0`` on the box, E_j equal to ``t^T (kappa J^2 hess psi) t`` at
  every critical point, ``t = A e_j`` robot j's unit tangent about x (:mod:`.cone`); the vector
  holds the one-hot robot j then zeros (mask 0).
* ``NO_CRITICAL_HC4`` (9): HC4-revise over the region's constraints and the critical equations
  ``kappa dJ/dq_c - J d(log beta')/dq_c = 0`` empties the box, which holds no cone point
  (:mod:`.critical_hc4`); no vector, no mask.
* ``COVERED`` (10): the box lies certainly in the record's NEAR box (``|q_j,c - x_c| <= D`` on
  the whole box), whose own tree (over ``(a, x)``, ``a_j = q_j - x``) closes it
  (:mod:`.relative`); no data. Only in a record with a NEAR tree, never in the NEAR tree itself.
"""

from __future__ import annotations

import base64
import zlib
from dataclasses import dataclass

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = ["CLAIM_NAMES", "COVERED", "FORMAT", "FORMATS", "MASKLESS", "NO_CRITICAL", "NO_CRITICAL_HC4",
           "OUTSIDE", "RADIAL", "SADDLE", "SADDLES", "SADDLE_ANGULAR", "SADDLE_CENTRED",
           "SADDLE_CONE", "SADDLE_RADIAL", "UNDECIDED", "LeafBatch", "NavigationTree", "pack_field", "rebuild_boxes",
           "record_vectors", "split_point"]

FORMAT = "canav-navigation/2"
FORMATS = ("canav-navigation/1", FORMAT)  # the formats from_dict reads
OUTSIDE, NO_CRITICAL, RADIAL, SADDLE, UNDECIDED, SADDLE_CENTRED, SADDLE_RADIAL = range(7)
SADDLE_ANGULAR = 7  # orbit5: the angular saddle claim (navigation/angular.py)
SADDLE_CONE = 8  # cone6: the cone-point saddle claim (navigation/cone.py)
NO_CRITICAL_HC4 = 9  # round 7: the critical equations contract the box to empty (critical_hc4.py)
COVERED = 10  # issue 14: the box lies in the NEAR box, closed by its own tree (relative.py)
CLAIM_NAMES = ("outside", "no_critical_point", "radial", "saddle", "undecided", "saddle_centred",
               "saddle_radial", "saddle_angular", "saddle_cone", "no_critical_hc4", "covered")
SADDLES = (SADDLE, SADDLE_CENTRED, SADDLE_RADIAL, SADDLE_ANGULAR, SADDLE_CONE)
# their recorded mask is 0
MASKLESS = (SADDLE_CENTRED, SADDLE_RADIAL, SADDLE_ANGULAR, SADDLE_CONE)
SPLIT_RULE = ("split k cuts box split_parent[k] along split_dim[k] at lo + (hi - lo) / 2 "
              "(IEEE double); children 2k+1 (lower half) and 2k+2 (upper half); root id 0")
VECTOR_GRID = 127.0  # record_vectors: the largest component of a recorded vector
LEAF_BATCH = 1 << 17  # leaves per batch of rebuilt boxes (17 MB of corners for 8-D boxes)
# per-leaf arrays: (name, dtype in format 1 and 2)
_LEAF_FIELDS = (("claims", "u1"), ("constraint", "u1"), ("masks", "<u4"), ("radial", "i1"))


def split_point(lo, hi):
    """``lo + (hi - lo) / 2`` (the one split rule, vectorized)."""
    lo = np.asarray(lo, dtype=np.float64)
    return lo + (np.asarray(hi, dtype=np.float64) - lo) / 2.0


def record_vectors(U) -> np.ndarray:
    """The vectors ``U`` (rows) on the record's grid: ``round(127 u / max_i |u_i|)``.

    Every claim is invariant under a positive scaling of its vector, so the rounded vector is
    as good a candidate as ``u`` up to the rounding (below 0.4% of the largest component); the
    prover proves the claim with exactly this vector, which the record holds in one byte per
    component. Rows of zeros, or with a component that is not finite, give zeros.

    Parameters
    ----------
    U : array_like (..., q)

    Returns
    -------
    ndarray of float64
        Integers in ``[-127, 127]``.
    """
    U = np.asarray(U, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.max(np.abs(U), axis=-1, keepdims=True)
        good = np.isfinite(m) & (m > 0)
        return np.where(good, np.rint(U / np.where(good, m, 1.0) * VECTOR_GRID), 0.0) + 0.0


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def _unb64(s, dtype, name: str) -> np.ndarray:
    try:
        raw = base64.b64decode(str(s).encode("ascii"), validate=True)
        return np.frombuffer(raw, dtype=dtype).copy()
    except (ValueError, TypeError) as err:
        raise ArgumentError(f"{name}: not base64 of {np.dtype(dtype).str} values") from err


def _pack(a, dtype) -> str:
    """Format 2: zlib (level 9, deterministic), then base64."""
    raw = np.ascontiguousarray(np.asarray(a).astype(dtype, copy=False)).tobytes()
    return base64.b64encode(zlib.compress(raw, 9)).decode("ascii")


def _unpack(s, dtype, count: int, name: str) -> np.ndarray:
    """Inverse of :func:`_pack`, reading at most ``count`` values (no zlib bomb)."""
    size = np.dtype(dtype).itemsize
    try:
        d = zlib.decompressobj()
        raw = d.decompress(base64.b64decode(str(s).encode("ascii"), validate=True),
                           count * size + 1)
    except (ValueError, TypeError, zlib.error) as err:
        raise ArgumentError(f"{name}: not base64 of zlib-compressed {np.dtype(dtype).str} "
                            f"values") from err
    if len(raw) > count * size or d.unconsumed_tail or not d.eof:
        raise ArgumentError(f"{name}: more than the {count} values the tree has room for")
    if len(raw) % size:
        raise ArgumentError(f"{name}: not a whole number of {np.dtype(dtype).str} values")
    return np.frombuffer(raw, dtype=dtype).copy()


def pack_field(tree_dict: dict, name: str, values) -> dict:
    """A copy of a tree's JSON form with the array ``name`` replaced by ``values``, written in
    that form's own format and encoding and not validated (to build altered records in tests).
    """
    out = dict(tree_dict)
    fmt2 = tree_dict.get("format") == FORMAT
    dt = dict(_LEAF_FIELDS, split_dim="u1", split_parent="<i4",
              vectors=tree_dict.get("vector_dtype", "i1") if fmt2 else "<f8")[name]
    out[name] = _pack(values, dt) if fmt2 else _b64(np.asarray(values).astype(dt))
    if name == "split_parent":
        out.pop("split_nodes", None)
    return out


def _vector_dtype(v: np.ndarray) -> str:
    """The narrowest of int8, float32, float64 that holds every value exactly."""
    if np.all(v == np.rint(v)) and np.all(np.abs(v) <= VECTOR_GRID):
        return "i1"
    if np.all(v.astype(np.float32).astype(np.float64) == v):
        return "<f4"
    return "<f8"


def rebuild_boxes(root_lo, root_hi, split_parent, split_dim, ids):
    """``(lo, hi)`` of the boxes ``ids`` (an increasing array of box ids), rebuilt from the
    split record.

    Walks up from the boxes to the root, one level of distinct ancestors at a time (a batch of
    neighbouring boxes shares most of them), then down, applying each split. The record must be
    a valid tree (:meth:`NavigationTree.leaf_batches` checks it first).
    """
    ids = np.asarray(ids, dtype=np.int64)
    d = np.asarray(root_lo).size
    steps = []
    cur = ids
    while cur.size and int(cur.max()) > 0:
        nz = cur > 0
        k = np.where(nz, (cur - 1) >> 1, 0)
        par = np.where(nz, split_parent[k], 0).astype(np.int64)
        if np.all(par[1:] >= par[:-1]):  # breadth-first numbering: the parents are sorted
            keep = np.ones(par.size, dtype=bool)
            keep[1:] = par[1:] != par[:-1]
            up, inv = par[keep], np.cumsum(keep) - 1
        else:
            up, inv = np.unique(par, return_inverse=True)
        steps.append((cur, nz, k, inv))
        cur = up
    lo = np.tile(np.asarray(root_lo, dtype=np.float64), (cur.size, 1)).reshape(-1, d)
    hi = np.tile(np.asarray(root_hi, dtype=np.float64), (cur.size, 1)).reshape(-1, d)
    for node, nz, k, inv in reversed(steps):
        lo, hi = lo[inv], hi[inv]
        r = np.flatnonzero(nz)
        j = np.asarray(split_dim)[k[r]].astype(np.int64)
        mid = split_point(lo[r, j], hi[r, j])
        up = (node[r] & 1) == 0  # box 2k + 2: the upper half
        hi[r[~up], j[~up]] = mid[~up]
        lo[r[up], j[up]] = mid[up]
    return lo, hi


@dataclass(frozen=True, eq=False)
class LeafBatch:
    """Consecutive leaves of a tree, with their boxes and their rows of the leaf arrays.

    Attributes
    ----------
    first : int
        Index (in leaf order) of the first leaf.
    ids : ndarray of int64
        Box ids.
    lo, hi : ndarray (n, dim)
    claims, constraint, vectors, masks, radial
        As in :class:`NavigationTree`, restricted to these leaves.
    """

    first: int
    ids: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    claims: np.ndarray
    constraint: np.ndarray
    vectors: np.ndarray
    masks: np.ndarray
    radial: np.ndarray


def _has_vector(claims) -> np.ndarray:
    return (claims == NO_CRITICAL) | np.isin(claims, SADDLES)


@dataclass(frozen=True, eq=False)
class NavigationTree:
    """Bisection tree plus per-leaf claims (see the module docstring).

    Attributes
    ----------
    dim : int
        Box dimension ``2N + 2`` (q then x).
    root_lo, root_hi : ndarray (dim,)
    split_parent : ndarray of int32
    split_dim : ndarray of uint8
    claims : ndarray of uint8
        One claim per leaf, leaves in increasing id order.
    constraint : ndarray of uint8
        Per OUTSIDE leaf (in leaf order): index of the false constraint.
    vectors : ndarray of float64 (n, 2N)
        Per NO_CRITICAL or saddle (SADDLES) leaf (in leaf order): ``u``, ``eta`` or ``w``.
    masks : ndarray of uint32
        Per NO_CRITICAL, RADIAL or saddle leaf: the shell mask S (0 for SADDLE_CENTRED,
        SADDLE_RADIAL and SADDLE_ANGULAR).
    radial : ndarray of int8
        Per RADIAL leaf: ``(robot + 1) * sign``.
    """

    dim: int
    root_lo: np.ndarray
    root_hi: np.ndarray
    split_parent: np.ndarray
    split_dim: np.ndarray
    claims: np.ndarray
    constraint: np.ndarray
    vectors: np.ndarray
    masks: np.ndarray
    radial: np.ndarray

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "root_lo", np.asarray(self.root_lo, dtype=np.float64).reshape(-1))
        set_(self, "root_hi", np.asarray(self.root_hi, dtype=np.float64).reshape(-1))
        set_(self, "split_parent", np.asarray(self.split_parent, dtype=np.int32).reshape(-1))
        set_(self, "split_dim", np.asarray(self.split_dim, dtype=np.uint8).reshape(-1))
        set_(self, "claims", np.asarray(self.claims, dtype=np.uint8).reshape(-1))
        set_(self, "constraint", np.asarray(self.constraint, dtype=np.uint8).reshape(-1))
        q = self.dim - 2
        set_(self, "vectors", np.asarray(self.vectors, dtype=np.float64).reshape(-1, q))
        set_(self, "masks", np.asarray(self.masks, dtype=np.uint32).reshape(-1))
        set_(self, "radial", np.asarray(self.radial, dtype=np.int8).reshape(-1))
        for a in ("root_lo", "root_hi", "split_parent", "split_dim", "claims", "constraint",
                  "vectors", "masks", "radial"):
            getattr(self, a).flags.writeable = False
        n_leaves = self.split_parent.size + 1
        if self.root_lo.shape != (self.dim,) or self.root_hi.shape != (self.dim,):
            raise ArgumentError(f"root: expected {self.dim} values per corner")
        if self.split_dim.shape != self.split_parent.shape:
            raise ArgumentError("split_dim: one entry per split_parent entry")
        if self.claims.size != n_leaves:
            raise ArgumentError(f"claims: {n_leaves} leaves, got {self.claims.size} claims")
        c = self.claims
        if np.any(c >= len(CLAIM_NAMES)):
            raise ArgumentError(f"claims: codes must be 0..{len(CLAIM_NAMES) - 1}")
        counts = np.bincount(c, minlength=len(CLAIM_NAMES))
        if self.constraint.size != counts[OUTSIDE]:
            raise ArgumentError("constraint: one index per outside leaf")
        with_vec = int(counts[NO_CRITICAL] + sum(counts[k] for k in SADDLES))
        if self.vectors.shape[0] != with_vec:
            raise ArgumentError("vectors: one vector per no-critical-point or saddle leaf")
        if self.masks.size != with_vec + counts[RADIAL]:
            raise ArgumentError("masks: one shell mask per no-critical, radial or saddle leaf")
        if self.radial.size != counts[RADIAL]:
            raise ArgumentError("radial: one signed robot per radial leaf")

    @property
    def n_leaves(self) -> int:
        """Number of leaves."""
        return int(self.claims.size)

    def counts(self) -> dict:
        """Leaves by claim name."""
        n = np.bincount(self.claims, minlength=len(CLAIM_NAMES))
        return {name: int(n[k]) for k, name in enumerate(CLAIM_NAMES)}

    def leaf_ids(self) -> np.ndarray:
        """Box ids of the leaves (increasing), after checking the split record.

        Raises
        ------
        ArgumentError
            When the record is not a binary tree over the root box.
        """
        n, d = self.split_parent.size, self.dim
        p = self.split_parent.astype(np.int64)
        if np.any((p < 0) | (p >= 2 * np.arange(n, dtype=np.int64) + 1)):
            raise ArgumentError("split_parent: a split cuts a box that does not exist yet")
        split = np.zeros(2 * n + 1, dtype=bool)
        split[p] = True
        if np.count_nonzero(split) != n:
            raise ArgumentError("split_parent: a box is split more than once")
        if n and int(self.split_dim.max()) >= d:
            raise ArgumentError(f"split_dim: dimension >= {d}")
        if np.any(~(self.root_lo <= self.root_hi)):
            raise ArgumentError("root: lower corner above upper corner (or NaN)")
        return np.flatnonzero(~split)

    def leaf_batches(self, size: int = LEAF_BATCH):
        """The leaves in order, ``size`` at a time, as :class:`LeafBatch` (boxes rebuilt per
        batch, so the memory holds one batch of boxes, not the tree's).

        Raises
        ------
        ArgumentError
            When the record is not a binary tree over the root box.
        """
        ids = self.leaf_ids()
        c = self.claims
        rows = np.zeros(4, dtype=np.int64)  # next row of constraint, vectors, masks, radial
        for a in range(0, ids.size, size):
            b = min(a + size, ids.size)
            cb = c[a:b]
            vec = _has_vector(cb)
            n = np.array([np.count_nonzero(cb == OUTSIDE), np.count_nonzero(vec),
                          np.count_nonzero(vec | (cb == RADIAL)), np.count_nonzero(cb == RADIAL)])
            end = rows + n
            lo, hi = rebuild_boxes(self.root_lo, self.root_hi, self.split_parent,
                                   self.split_dim, ids[a:b])
            yield LeafBatch(a, ids[a:b], lo, hi, cb, self.constraint[rows[0]:end[0]],
                            self.vectors[rows[1]:end[1]], self.masks[rows[2]:end[2]],
                            self.radial[rows[3]:end[3]])
            rows = end

    def boxes(self, select=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lo, hi, ids)`` of every leaf, or of the leaves where ``select`` (a boolean per
        leaf) is true, in increasing id, after checking the split record
        (:meth:`leaf_batches` holds one batch of boxes at a time instead).

        Raises
        ------
        ArgumentError
            When the record is not a binary tree over the root box.
        """
        ids = self.leaf_ids()
        if select is not None:
            ids = ids[np.asarray(select, dtype=bool).reshape(-1)]
        parts = [rebuild_boxes(self.root_lo, self.root_hi, self.split_parent, self.split_dim,
                               ids[a:a + LEAF_BATCH]) for a in range(0, ids.size, LEAF_BATCH)]
        if not parts:
            return np.zeros((0, self.dim)), np.zeros((0, self.dim)), ids
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                ids)

    def to_dict(self) -> dict:
        """Compact, deterministic JSON form (format 2, see the module docstring)."""
        p = self.split_parent
        out = {"format": FORMAT, "dim": self.dim,
               "root": {"lo": [float(v).hex() for v in self.root_lo],
                        "hi": [float(v).hex() for v in self.root_hi]},
               "split_rule": SPLIT_RULE, "n_splits": int(p.size), "encoding": "zlib+base64"}
        if np.all(p[1:] > p[:-1]):
            split = np.zeros(2 * p.size + 1, dtype=bool)
            split[p] = True
            out["split_nodes"] = _pack(np.packbits(split, bitorder="little"), "u1")
        else:
            out["split_parent"] = _pack(p, "<i4")
        vdt = _vector_dtype(self.vectors)
        out.update({"split_dim": _pack(self.split_dim, "u1"), "claims": _pack(self.claims, "u1"),
                    "claim_codes": list(CLAIM_NAMES),
                    "constraint": _pack(self.constraint, "u1"), "vector_dtype": vdt,
                    "vectors": _pack(self.vectors, vdt), "masks": _pack(self.masks, "<u4"),
                    "radial": _pack(self.radial, "i1")})
        return out

    @classmethod
    def from_dict(cls, data) -> NavigationTree:
        """Inverse of :meth:`to_dict`, for formats 1 and 2 (raises :class:`ArgumentError` on a
        malformed record)."""
        try:
            if data["format"] not in FORMATS:
                raise ArgumentError(f"format: expected one of {FORMATS}, got {data['format']!r}")
            dim = int(data["dim"])
            n = int(data["n_splits"])
            if not 0 <= n < 2**31:
                raise ArgumentError(f"n_splits: must be in 0 .. 2^31 - 1, got {n}")
            root = {"root_lo": [_unhex(v, "root.lo") for v in data["root"]["lo"]],
                    "root_hi": [_unhex(v, "root.hi") for v in data["root"]["hi"]]}
            if data["format"] != FORMAT:
                parent = _unb64(data["split_parent"], "<i4", "split_parent")
                if parent.size != n:
                    raise ArgumentError(f"n_splits: {n} declared, {parent.size} recorded")
                return cls(dim=dim, **root, split_parent=parent,
                           split_dim=_unb64(data["split_dim"], "u1", "split_dim"),
                           claims=_unb64(data["claims"], "u1", "claims"),
                           constraint=_unb64(data["constraint"], "u1", "constraint"),
                           vectors=_unb64(data["vectors"], "<f8", "vectors"),
                           masks=_unb64(data["masks"], "<u4", "masks"),
                           radial=_unb64(data["radial"], "i1", "radial"))
            return cls(dim=dim, **root, **_read_format2(data, n, dim))
        except (KeyError, TypeError, ValueError) as err:
            raise ArgumentError(f"record: missing or malformed tree field {err}") from err


def _read_format2(data, n: int, dim: int) -> dict:
    """The arrays of a format-2 tree (each read up to the size its tree allows)."""
    if data.get("encoding") != "zlib+base64":
        raise ArgumentError(f"encoding: expected 'zlib+base64', got {data.get('encoding')!r}")
    if "split_nodes" in data:
        bits = _unpack(data["split_nodes"], "u1", (2 * n + 8) // 8, "split_nodes")
        if bits.size != (2 * n + 8) // 8:  # before unpacking: n is only declared
            raise ArgumentError(f"split_nodes: {bits.size} bytes for the {n} splits declared")
        split = np.unpackbits(bits, count=2 * n + 1, bitorder="little").astype(bool)
        parent = np.flatnonzero(split)
        if parent.size != n:
            raise ArgumentError(f"n_splits: {n} declared, {parent.size} split boxes recorded")
    else:
        parent = _unpack(data["split_parent"], "<i4", n, "split_parent")
        if parent.size != n:
            raise ArgumentError(f"n_splits: {n} declared, {parent.size} recorded")
    claims = _unpack(data["claims"], "u1", n + 1, "claims")
    vec = int(np.count_nonzero(_has_vector(claims)))
    n_out = int(np.count_nonzero(claims == OUTSIDE))
    n_rad = int(np.count_nonzero(claims == RADIAL))
    vdt = data["vector_dtype"]
    if vdt not in ("i1", "<f4", "<f8"):
        raise ArgumentError(f"vector_dtype: expected i1, <f4 or <f8, got {vdt!r}")
    q = max(dim - 2, 1)
    return {"split_parent": parent,
            "split_dim": _unpack(data["split_dim"], "u1", n, "split_dim"), "claims": claims,
            "constraint": _unpack(data["constraint"], "u1", n_out, "constraint"),
            "vectors": _unpack(data["vectors"], vdt, vec * q, "vectors").astype(np.float64),
            "masks": _unpack(data["masks"], "<u4", vec + n_rad, "masks"),
            "radial": _unpack(data["radial"], "i1", n_rad, "radial")}


def _unhex(s, name: str) -> float:
    try:
        return float.fromhex(s)
    except (TypeError, ValueError) as err:
        raise ArgumentError(f"{name}: not a float.hex value: {s!r}") from err
