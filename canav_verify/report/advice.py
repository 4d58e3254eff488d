"""The summary verdict table: per condition its bracket, its gain and what would make it hold.

Each condition's module writes its own row (``advice``, see
:mod:`canav_verify.certificates.conditions`); each hint is derived from the sides of the
certificate's brackets only: the sound side says what
would make the condition hold ("kappa > 1.6e4 would (sound side)"), the witness side says what is
needed at least; an infinite sound side means that no gain can be certified with these bounds.
Printed numbers of sound sides are rounded outward (:mod:`._format`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from canav_verify.certificates.conditions import CONDITIONS
from canav_verify.certificates.conditions.noise_goal import condition_advice
from canav_verify.certificates.schema import BracketModel, ConditionsModel
from canav_verify.report._format import (
    fmt_bracket,
    fmt_down,
    fmt_member,
    fmt_point,
    fmt_up,
    to_float,
)

__all__ = ["VerdictRow", "verdict_rows"]


@dataclass(frozen=True)
class VerdictRow:
    """One row of the summary verdict table.

    Attributes
    ----------
    key : str
        ``lemma1``, ``lemma4``, ``lemma5``, ``lemma6`` or ``validity``.
    condition : str
        Short name with equation numbers.
    requirement : str
        The inequality decided, e.g. ``"κ > T(δ, ε)"``.
    verdict : {"holds", "fails", "inconclusive"}
    bracket_label : str
        Name of the bracketed quantity (``"L"``, ``"T"``, ...), empty when none.
    bracket : (float, float) or None
    gain_label, gain : str
        The gain the condition constrains and its value as text.
    hint : str
        What would make it hold.
    findings : tuple of (int, str)
        The findings that concern the condition: ``(index, kind)``.
    impossible : bool
        A finding proves that the condition cannot be met (whatever the budget).
    """

    key: str
    condition: str
    requirement: str
    verdict: str
    bracket_label: str
    bracket: tuple[float, float] | None
    gain_label: str
    gain: str
    hint: str
    findings: tuple[tuple[int, str], ...] = ()
    impossible: bool = False

    @property
    def bracket_text(self) -> str:
        """The bracket rounded outward (``T = +∞ (proved)`` when both sides are infinite), or
        a dash."""
        if self.bracket is None:
            return "—"
        return fmt_member(self.bracket_label, *self.bracket)

    @property
    def verdict_label(self) -> str:
        """The verdict, or ``impossible`` when a finding proves it cannot hold."""
        return "impossible" if self.impossible and self.verdict == "fails" else self.verdict

    @property
    def findings_text(self) -> str:
        """``finding 2 (condition-unmeetable)`` for each finding, or empty."""
        return ", ".join(f"finding {i} ({k})" for i, k in self.findings)


class _Fmt:
    """Number formats for the conditions' advice: sound sides rounded outward."""

    up = staticmethod(fmt_up)
    down = staticmethod(fmt_down)
    point = staticmethod(fmt_point)
    bracket = staticmethod(fmt_bracket)


def verdict_rows(conditions, quantities, *, n_robots: int,
                 findings=()) -> tuple[VerdictRow, ...]:
    """The summary verdict table of a certificate's ``conditions``, one row per condition.

    Parameters
    ----------
    conditions : ConditionsModel or dict
        ``certificate.conditions`` (a dict is validated).
    quantities : mapping of str to BracketModel or dict
        ``certificate.quantities``.
    n_robots : int
        N (Lemma 1 is vacuous for N = 1).
    findings : sequence of FindingView, optional
        The report's findings: each row links those of its condition; a condition that fails
        and has a finding proving it cannot be met (``FindingView.impossible``) is stated as
        proved impossible.
    """
    if not isinstance(conditions, ConditionsModel):
        conditions = ConditionsModel.model_validate(conditions)
    quantities = {k: v if isinstance(v, BracketModel) else BracketModel.model_validate(v)
                  for k, v in quantities.items()}
    epsilon = float(conditions.lemma5.epsilon)
    rows = []
    for cond in CONDITIONS:
        model = getattr(conditions, cond.KEY)
        if model is None:  # issue 17: noise_goal exists for eq 51's receiver only
            continue
        a = condition_advice(cond, model, quantities, _Fmt, n_robots=n_robots,
                             epsilon=epsilon)  # issue 17: n/a hints for eq 51
        mine = [f for f in findings if f.condition == cond.KEY]
        if cond.KEY == "lemma6" and a.bracket and a.bracket[0] == a.bracket[1] == -math.inf:
            # S = 0 is proved when T = +inf is: Lemma 4's impossibility is Lemma 6's too
            mine += [f for f in findings if f.condition == "lemma4" and f.impossible]
        proof = [f for f in mine if f.impossible]
        impossible = bool(proof) and model.verdict == "fails"
        hint = a.hint
        if (cond.KEY == "lemma6" and model.verdict == "holds"
                and float(to_float(model.sigma_max_Phi.upper)) == 0.0):
            s_hi = to_float(model.log10_S.upper)
            hint = (f"static target (Φ = 0): Lemma 6 holds trivially; with log10 S ≤ "
                    f"{fmt_up(s_hi)}, a moving target would need log10 μ > log10 σ_max(Φ) + "
                    f"{fmt_down(-s_hi)}")
        if impossible:
            hint = (f"proved impossible (finding {', '.join(str(f.index) for f in proof)}): "
                    f"{hint}")
        rows.append(VerdictRow(cond.KEY, a.condition, a.requirement, model.verdict,
                               a.bracket_label, a.bracket, a.gain_label, fmt_point(a.gain),
                               hint, tuple((f.index, f.kind) for f in mine), impossible))
    return tuple(rows)
