"""Three-valued (Kleene) truth of comparisons between intervals.

A :class:`Truth` holds two bool arrays: ``yes`` (the relation holds for every pair of points of
the operands) and ``no`` (it holds for none). Where neither is set the answer is unknown. A
sound pruning rule uses ``yes``/``no`` only: ``lt(a, b).yes`` proves ``a < b`` on the whole box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = ["Truth"]


@dataclass(frozen=True, slots=True, eq=False)
class Truth:
    """Elementwise three-valued truth: certainly true, certainly false, or unknown.

    Parameters
    ----------
    yes : array_like of bool
        Certainly true.
    no : array_like of bool
        Certainly false. ``yes`` and ``no`` are never both set for a non-empty operand.
    """

    yes: np.ndarray
    no: np.ndarray

    def __post_init__(self):
        for name in ("yes", "no"):
            a = np.asarray(getattr(self, name), dtype=bool)
            if a.flags.writeable:
                a.flags.writeable = False
            object.__setattr__(self, name, a)

    @classmethod
    def constant(cls, value: bool) -> Truth:
        """A known truth value (broadcasts against any shape)."""
        return cls(np.bool_(bool(value)), np.bool_(not value))

    @property
    def unknown(self) -> np.ndarray:
        """Elementwise neither certainly true nor certainly false."""
        return ~(self.yes | self.no)

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of ``yes`` and ``no``."""
        return np.broadcast_shapes(self.yes.shape, self.no.shape)

    def __and__(self, other: Truth) -> Truth:
        other = _as_truth(other)
        return Truth(self.yes & other.yes, self.no | other.no)

    def __or__(self, other: Truth) -> Truth:
        other = _as_truth(other)
        return Truth(self.yes | other.yes, self.no & other.no)

    __rand__ = __and__
    __ror__ = __or__

    def __invert__(self) -> Truth:
        return Truth(self.no, self.yes)

    def __bool__(self):
        raise TypeError("a Truth is three-valued: use .yes, .no or .unknown, and &, |, ~")


def _as_truth(value) -> Truth:
    if isinstance(value, Truth):
        return value
    if isinstance(value, bool | np.bool_):
        return Truth.constant(bool(value))
    raise ArgumentError(f"other: expected a Truth or bool, got {type(value).__name__}")
