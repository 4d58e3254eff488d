"""Three-valued truth of a condition on arb balls or intervals (the checker's own)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FALSE", "TRUE", "ArbTruth"]


@dataclass(frozen=True)
class ArbTruth:
    """Certainly true (``yes``), certainly false (``no``), or neither (unknown)."""

    yes: bool
    no: bool

    @property
    def unknown(self) -> bool:
        return not (self.yes or self.no)

    def __and__(self, other: ArbTruth) -> ArbTruth:
        return ArbTruth(self.yes and other.yes, self.no or other.no)

    def __or__(self, other: ArbTruth) -> ArbTruth:
        return ArbTruth(self.yes or other.yes, self.no and other.no)

    def __invert__(self) -> ArbTruth:
        return ArbTruth(self.no, self.yes)

    def __bool__(self):
        raise TypeError("an ArbTruth is three-valued: use .yes, .no or .unknown")


TRUE = ArbTruth(True, False)
FALSE = ArbTruth(False, True)
