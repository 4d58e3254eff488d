"""The navigation certificate's proof record: a bisection tree whose leaves carry claims.

Same conventions as :mod:`canav_verify.bounds.proof` (box ids: root 0, split ``k`` cuts box
``split_parent[k]`` along ``split_dim[k]`` at ``lo + (hi - lo) / 2`` into ``2k + 1`` (lower) and
``2k + 2`` (upper); leaves in increasing id order; floats as ``float.hex``; arrays as base64 of
little-endian bytes), written here without importing the bound engine so that the re-check
stays independent of it. Leaf claims (``claims``, one ``uint8`` per leaf):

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
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = ["CLAIM_NAMES", "SADDLES", "FORMAT", "NO_CRITICAL", "OUTSIDE", "RADIAL", "SADDLE",
           "SADDLE_ANGULAR", "SADDLE_CENTRED", "SADDLE_CONE", "SADDLE_RADIAL", "UNDECIDED",
           "NavigationTree", "split_point"]

FORMAT = "canav-navigation/1"
OUTSIDE, NO_CRITICAL, RADIAL, SADDLE, UNDECIDED, SADDLE_CENTRED, SADDLE_RADIAL = range(7)
SADDLE_ANGULAR = 7  # orbit5: the angular saddle claim (navigation/angular.py)
SADDLE_CONE = 8  # cone6: the cone-point saddle claim (navigation/cone.py)
CLAIM_NAMES = ("outside", "no_critical_point", "radial", "saddle", "undecided", "saddle_centred",
               "saddle_radial", "saddle_angular", "saddle_cone")
SADDLES = (SADDLE, SADDLE_CENTRED, SADDLE_RADIAL, SADDLE_ANGULAR, SADDLE_CONE)
SPLIT_RULE = ("split k cuts box split_parent[k] along split_dim[k] at lo + (hi - lo) / 2 "
              "(IEEE double); children 2k+1 (lower half) and 2k+2 (upper half); root id 0")


def split_point(lo, hi):
    """``lo + (hi - lo) / 2`` (the one split rule, vectorized)."""
    lo = np.asarray(lo, dtype=np.float64)
    return lo + (np.asarray(hi, dtype=np.float64) - lo) / 2.0


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def _unb64(s, dtype, name: str) -> np.ndarray:
    try:
        raw = base64.b64decode(str(s).encode("ascii"), validate=True)
        return np.frombuffer(raw, dtype=dtype).copy()
    except (ValueError, TypeError) as err:
        raise ArgumentError(f"{name}: not base64 of {np.dtype(dtype).str} values") from err


def _unhex(s, name: str) -> float:
    try:
        return float.fromhex(s)
    except (TypeError, ValueError) as err:
        raise ArgumentError(f"{name}: not a float.hex value: {s!r}") from err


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
        Per NO_CRITICAL or saddle (SADDLE, SADDLE_CENTRED, SADDLE_RADIAL) leaf (in leaf order):
        ``u`` or ``eta``.
    masks : ndarray of uint32
        Per NO_CRITICAL, RADIAL or saddle leaf: the shell mask S (0 for SADDLE_CENTRED and
        SADDLE_RADIAL).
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
        counts = {k: int(np.count_nonzero(c == k)) for k in range(len(CLAIM_NAMES))}
        if self.constraint.size != counts[OUTSIDE]:
            raise ArgumentError("constraint: one index per outside leaf")
        with_vec = counts[NO_CRITICAL] + sum(counts[k] for k in SADDLES)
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
        return {name: int(np.count_nonzero(self.claims == k))
                for k, name in enumerate(CLAIM_NAMES)}

    def boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lo, hi, ids)`` of the leaves (increasing id), after checking the split record.

        Raises
        ------
        ArgumentError
            When the record is not a binary tree over the root box.
        """
        n, d = self.split_parent.size, self.dim
        p = self.split_parent.astype(np.int64)
        k = np.arange(n, dtype=np.int64)
        if np.any((p < 0) | (p >= 2 * k + 1)):
            raise ArgumentError("split_parent: a split cuts a box that does not exist yet")
        if np.unique(p).size != n:
            raise ArgumentError("split_parent: a box is split more than once")
        if n and int(self.split_dim.max()) >= d:
            raise ArgumentError(f"split_dim: dimension >= {d}")
        if np.any(~(self.root_lo <= self.root_hi)):
            raise ArgumentError("root: lower corner above upper corner (or NaN)")
        lo = np.empty((2 * n + 1, d))
        hi = np.empty_like(lo)
        lo[0], hi[0] = self.root_lo, self.root_hi
        dims = self.split_dim.astype(np.int64)
        k0 = 0
        while k0 < n:
            ready = p[k0:] < 2 * k0 + 1
            k1 = n if ready.all() else k0 + int(np.argmin(ready))
            ks = np.arange(k0, k1)
            r = np.arange(ks.size)
            par, j = p[ks], dims[ks]
            plo, phi = lo[par], hi[par]
            mid = split_point(plo[r, j], phi[r, j])
            lo[2 * ks + 1], hi[2 * ks + 1] = plo, phi
            lo[2 * ks + 2], hi[2 * ks + 2] = plo, phi
            hi[2 * ks + 1, j] = mid
            lo[2 * ks + 2, j] = mid
            k0 = k1
        split = np.zeros(2 * n + 1, dtype=bool)
        split[p] = True
        ids = np.flatnonzero(~split)
        return lo[ids], hi[ids], ids

    def to_dict(self) -> dict:
        """Compact, deterministic JSON form."""
        return {
            "format": FORMAT,
            "dim": self.dim,
            "root": {"lo": [float(v).hex() for v in self.root_lo],
                     "hi": [float(v).hex() for v in self.root_hi]},
            "split_rule": SPLIT_RULE,
            "n_splits": int(self.split_parent.size),
            "split_parent": _b64(self.split_parent.astype("<i4")),
            "split_dim": _b64(self.split_dim.astype("u1")),
            "claims": _b64(self.claims.astype("u1")),
            "claim_codes": list(CLAIM_NAMES),
            "constraint": _b64(self.constraint.astype("u1")),
            "vectors": _b64(self.vectors.astype("<f8")),
            "masks": _b64(self.masks.astype("<u4")),
            "radial": _b64(self.radial.astype("i1")),
        }

    @classmethod
    def from_dict(cls, data) -> NavigationTree:
        """Inverse of :meth:`to_dict` (raises :class:`ArgumentError` on a malformed record)."""
        try:
            if data["format"] != FORMAT:
                raise ArgumentError(f"format: expected {FORMAT!r}, got {data['format']!r}")
            dim = int(data["dim"])
            n = int(data["n_splits"])
            parent = _unb64(data["split_parent"], "<i4", "split_parent")
            if parent.size != n:
                raise ArgumentError(f"n_splits: {n} declared, {parent.size} recorded")
            return cls(dim=dim,
                       root_lo=[_unhex(v, "root.lo") for v in data["root"]["lo"]],
                       root_hi=[_unhex(v, "root.hi") for v in data["root"]["hi"]],
                       split_parent=parent,
                       split_dim=_unb64(data["split_dim"], "u1", "split_dim"),
                       claims=_unb64(data["claims"], "u1", "claims"),
                       constraint=_unb64(data["constraint"], "u1", "constraint"),
                       vectors=_unb64(data["vectors"], "<f8", "vectors"),
                       masks=_unb64(data["masks"], "<u4", "masks"),
                       radial=_unb64(data["radial"], "i1", "radial"))
        except (KeyError, TypeError) as err:
            raise ArgumentError(f"record: missing or malformed tree field {err}") from err
