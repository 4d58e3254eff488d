"""Brackets: two-sided bounds on a sup or an inf (DESIGN section 3.2).

A :class:`Bracket` says "the true value lies in ``[lower, upper]``". For a ``sup`` the lower side
is the (outward rounded) value at a feasible witness and the upper side is sound (interval branch
and bound); for an ``inf`` it is the other way round. A sound side that could not be computed is
``-inf``/``+inf``, never a guess. An empty region has ``sup = -inf`` and ``inf = +inf`` by
convention (both sides), with status ``"empty-region"``.

The engine's statuses say whether it stopped on its target (``converged``), ran out of a budget
(``budget``, with the budget in the message) or proved the region empty; ``skipped`` marks a
bracket whose branch and bound was deliberately not run (the message says why). A certificate
records the finer vocabulary of :data:`CERTIFICATE_STATUSES` (:func:`certificate_status`), which
says which budget bound: the box budget (deterministic) or the time cap (the clock).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

from canav_verify.errors import ArgumentError

if TYPE_CHECKING:  # pragma: no cover
    from canav_verify.bounds.proof import ProofTree

__all__ = ["Bracket", "CERTIFICATE_STATUSES", "KINDS", "STATUSES", "certificate_status",
           "float_to_json", "float_from_json"]

KINDS = ("sup", "inf")
STATUSES = ("converged", "budget", "empty-region", "skipped")
CERTIFICATE_STATUSES = ("converged", "box budget", "time cap", "skipped", "empty region")
"""What stopped a bracket, as a certificate records it: the gap target or a resolved region
(``converged``), the box budget (``box budget``: also a full open list, a memory budget of
boxes), the wall-clock safety cap (``time cap``: the result depends on the machine's speed),
nothing attempted (``skipped``) or a region proved empty (``empty region``)."""
_TINY = 1e-300
_Q_NAME = re.compile(r"^q(\d+)([xy])$")


def certificate_status(b: Bracket) -> str:
    """The certificate's status of a bracket (:data:`CERTIFICATE_STATUSES`).

    ``budget`` splits by the engine's message: ``time budget ...`` is the clock (``time cap``),
    anything else (``box budget ...``, ``open list full ...``, boxes too small to split) is a
    limit on boxes (``box budget``).
    """
    if b.status == "budget":
        return "time cap" if b.message.startswith("time budget") else "box budget"
    return {"converged": "converged", "empty-region": "empty region",
            "skipped": "skipped"}[b.status]


def float_to_json(v: float):
    """A float for JSON: finite values as numbers, infinities as ``"inf"``/``"-inf"``."""
    v = float(v)
    if math.isnan(v):
        raise ArgumentError(f"value: NaN cannot be written to a bracket, got {v!r}")
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def float_from_json(v) -> float:
    """Inverse of :func:`float_to_json`."""
    if isinstance(v, str):
        if v not in ("inf", "-inf"):
            raise ArgumentError(f"value: expected a number, 'inf' or '-inf', got {v!r}")
        return math.inf if v == "inf" else -math.inf
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ArgumentError(f"value: expected a number, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Bracket:
    """A two-sided bound ``lower <= value <= upper`` on a sup or an inf over a region.

    Attributes
    ----------
    kind : {"sup", "inf"}
    region : str
        Name of the region the extremum is taken over.
    lower, upper : float
        The bracket. ``sup``: ``lower`` from the witness, ``upper`` sound. ``inf``: ``upper``
        from the witness, ``lower`` sound.
    witness : mapping of str to float or None
        The feasible point (symbol name -> coordinate, centred frame) whose value gives the
        witness side; None when no feasible point was found.
    method : str
        How the bracket was obtained (e.g. ``"interval-bnb"``).
    boxes : int
        Number of boxes the branch and bound evaluated.
    seconds : float
        Wall-clock time spent.
    status : {"converged", "budget", "empty-region", "skipped"}
    message : str
        One line on why the engine stopped.
    proof : ProofTree or None
        The bisection tree that proves the sound side (replayable, see ``bounds.replay``).
    transform : {"log"} or None
        The monotone transform the sound side was bounded through (:mod:`.transform`): the
        tree proves ``g = log f <= log(upper)``, not ``f <= upper`` directly.
    reduction : {"rotation"} or None
        The relaxed region the sound side's tree is over (issue 16): ``"rotation"``, the
        region's rotation-invariant conjuncts with the rotation about the model's origin fixed
        (:func:`canav_verify.bounds.frames.reduce_rotation`); the witness side stays the
        original region's.
    """

    kind: str
    region: str
    lower: float
    upper: float
    witness: Mapping[str, float] | None
    method: str
    boxes: int
    seconds: float
    status: str
    message: str = ""
    proof: ProofTree | None = field(default=None, repr=False, compare=False)
    transform: str | None = None
    reduction: str | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ArgumentError(f"kind: must be one of {KINDS}, got {self.kind!r}")
        if self.status not in STATUSES:
            raise ArgumentError(f"status: must be one of {STATUSES}, got {self.status!r}")
        if self.transform not in (None, "log"):
            raise ArgumentError(f"transform: must be None or 'log', got {self.transform!r}")
        if self.reduction not in (None, "rotation"):
            raise ArgumentError(f"reduction: must be None or 'rotation', got "
                                f"{self.reduction!r}")
        lo, hi = float(self.lower), float(self.upper)
        if math.isnan(lo) or math.isnan(hi):
            raise ArgumentError(f"lower/upper: NaN in bracket [{lo!r}, {hi!r}]")
        if lo > hi:
            raise ArgumentError(f"lower: must be <= upper, got [{lo!r}, {hi!r}]")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        if self.witness is not None:
            w = {str(k): float(v) for k, v in dict(self.witness).items()}
            object.__setattr__(self, "witness", MappingProxyType(w))

    # ---- derived values ---------------------------------------------------------------------
    @property
    def sound(self) -> float:
        """The sound side: ``upper`` for a sup, ``lower`` for an inf."""
        return self.upper if self.kind == "sup" else self.lower

    @property
    def witness_value(self) -> float:
        """The witness side: ``lower`` for a sup, ``upper`` for an inf."""
        return self.lower if self.kind == "sup" else self.upper

    @property
    def gap(self) -> float:
        """Absolute width ``upper - lower`` (``inf`` if a side is infinite, 0 if empty)."""
        if self.status == "empty-region" or self.lower == self.upper:
            return 0.0
        if math.isinf(self.lower) or math.isinf(self.upper):
            return math.inf
        return self.upper - self.lower

    @property
    def relative_gap(self) -> float:
        """``gap / max(|lower|, |upper|, tiny)``, the engine's stopping measure."""
        g = self.gap
        if g == 0.0 or math.isinf(g):
            return g
        return g / max(abs(self.lower), abs(self.upper), _TINY)

    def contains(self, value: float) -> bool:
        """Whether ``lower <= value <= upper``."""
        return self.lower <= value <= self.upper

    def witness_q(self) -> list[list[float]] | None:
        """The witness robot positions as ``[[x, y], ...]`` (symbols ``q0x, q0y, q1x, ...``)."""
        if self.witness is None:
            return None
        found = {}
        for name, v in self.witness.items():
            m = _Q_NAME.match(name)
            if m:
                found[(int(m.group(1)), m.group(2))] = v
        n = 1 + max((i for i, _ in found), default=-1)
        if any((i, c) not in found for i in range(n) for c in "xy"):
            raise ArgumentError(f"witness: incomplete robot coordinates {sorted(found)}")
        return [[found[(i, "x")], found[(i, "y")]] for i in range(n)]

    def witness_x(self) -> list[float] | None:
        """The witness target position ``[xx, xy]``, or None when ``x`` is not a dimension."""
        if self.witness is None or "xx" not in self.witness or "xy" not in self.witness:
            return None
        return [self.witness["xx"], self.witness["xy"]]

    # ---- JSON -------------------------------------------------------------------------------
    def to_dict(self, *, offset=(0.0, 0.0)) -> dict:
        """The bracket as DESIGN 3.4 JSON (without the proof: see ``proof.to_dict()``).

        Parameters
        ----------
        offset : pair of float, optional
            Added to every witness coordinate, to write it in the workspace file's frame (the
            engine works in the centred frame).
        """
        ox, oy = (float(v) for v in offset)
        q = self.witness_q()
        x = self.witness_x()
        witness = None
        if self.witness is not None:
            witness = {"q": [[a + ox, b + oy] for a, b in (q or [])],
                       "x": None if x is None else [x[0] + ox, x[1] + oy]}
        return {
            "kind": self.kind,
            "region": self.region,
            "lower": float_to_json(self.lower),
            "upper": float_to_json(self.upper),
            "witness": witness,
            "method": self.method,
            "boxes": int(self.boxes),
            "seconds": float(self.seconds),
            "status": self.status,
            "transform": self.transform,
            **({"reduction": self.reduction} if self.reduction else {}),
        }

    @classmethod
    def from_dict(cls, data: Mapping, *, offset=(0.0, 0.0)) -> Bracket:
        """Inverse of :meth:`to_dict` (``offset`` is subtracted from the witness)."""
        try:
            ox, oy = (float(v) for v in offset)
            w = data["witness"]
            witness = None
            if w is not None:
                witness = {}
                for i, (a, b) in enumerate(w.get("q") or []):
                    witness[f"q{i}x"], witness[f"q{i}y"] = a - ox, b - oy
                if w.get("x") is not None:
                    witness["xx"], witness["xy"] = w["x"][0] - ox, w["x"][1] - oy
            return cls(kind=data["kind"], region=data["region"],
                       lower=float_from_json(data["lower"]),
                       upper=float_from_json(data["upper"]), witness=witness,
                       method=data["method"], boxes=int(data["boxes"]),
                       seconds=float(data["seconds"]), status=data["status"],
                       transform=data.get("transform"), reduction=data.get("reduction"))
        except KeyError as err:
            raise ArgumentError(f"data: missing bracket field {err.args[0]!r}") from err
