"""Verdict records and comparison helpers of the identity checks (internal; see
:mod:`canav_verify.symbolic.identities`)."""

from __future__ import annotations

from dataclasses import dataclass

import mpmath as mp
import numpy as np
import sympy as sp

from canav_verify.errors import ArgumentError

DIGITS = 50
"""Significant digits of the numeric checks (evaluated with 20 guard digits)."""

TOLERANCE = mp.mpf(10) ** -35
"""Largest ``|lhs - rhs| / (1 + |lhs| + |rhs|)`` that counts as equal at 50 digits."""


@dataclass(frozen=True)
class Counterexample:
    """Where a printed identity fails.

    Attributes
    ----------
    point : tuple of ``(name, value)``
        Parameters, configuration ``q``, target ``x`` (and ``kappa``), as decimal strings.
    component : str
        Which component of a vector or matrix identity differs most.
    lhs, rhs : str
        The two sides there, 20 significant digits.
    """

    point: tuple
    component: str
    lhs: str
    rhs: str


@dataclass(frozen=True)
class IdentityCheck:
    """The verdict on one printed identity.

    Attributes
    ----------
    equation : str
        ``"eq 20"``, ``"eqs 41-42"``, ...
    statement : str
        The identity as printed (LaTeX).
    method : str
        ``"symbolic"`` or ``"numeric-50-digits"``.
    verdict : str
        ``"holds"`` or ``"fails"`` (``"undecided"`` only if ``simplify`` could not reduce a
        symbolic difference to 0; the numeric check of the same equation then decides).
    counterexample : Counterexample or None
        Set when the verdict is ``"fails"``.
    note : str
        Hypotheses under which the paper claims it, and what was checked.
    """

    equation: str
    statement: str
    method: str
    verdict: str
    counterexample: Counterexample | None
    note: str

    @property
    def holds(self) -> bool:
        """``verdict == "holds"``."""
        return self.verdict == "holds"


def _fmt(v, n=20) -> str:
    return mp.nstr(v, n, min_fixed=-3, max_fixed=6)


def _flatten(v):
    if isinstance(v, (list, tuple)):
        return [y for x in v for y in _flatten(x)]
    if isinstance(v, mp.matrix):
        return [v[i, j] for i in range(v.rows) for j in range(v.cols)]
    return [v]


def compare(cases, *, equation, statement, note, method="numeric-50-digits") -> IdentityCheck:
    """Decide ``lhs == rhs`` over ``cases`` of ``(point, lhs, rhs)`` (point: name -> value)."""
    for point, lhs, rhs in cases:
        a, b = _flatten(lhs), _flatten(rhs)
        if len(a) != len(b):
            raise ArgumentError(f"{equation}: sides have {len(a)} and {len(b)} components")
        errs = [abs(x - y) / (1 + abs(x) + abs(y)) for x, y in zip(a, b, strict=True)]
        worst = int(np.argmax([float(mp.log10(e + mp.mpf(10) ** -300)) for e in errs]))
        if errs[worst] > TOLERANCE:
            ce = Counterexample(point=tuple((k, _fmt(v)) for k, v in point.items()),
                                component=f"{worst} of {len(a)}" if len(a) > 1 else "scalar",
                                lhs=_fmt(a[worst]), rhs=_fmt(b[worst]))
            return IdentityCheck(equation, statement, method, "fails", ce, note)
    return IdentityCheck(equation, statement, method, "holds", None, note)


def symbolic_verdict(differences, *, equation, statement, note) -> IdentityCheck | None:
    """``holds`` when ``simplify`` reduces every difference to 0, else ``None`` (undecided)."""
    for d in differences:
        if sp.simplify(d) != 0:
            return None
    return IdentityCheck(equation, statement, "symbolic", "holds", None, note)
