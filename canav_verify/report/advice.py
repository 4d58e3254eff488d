"""The summary verdict table: per condition its bracket, its gain and what would make it hold.

Each hint is derived from the sides of the certificate's brackets only: the sound side says what
would make the condition hold ("kappa > 1.6e4 would (sound side)"), the witness side says what is
needed at least; an infinite sound side means that no gain can be certified with these bounds.
Printed numbers of sound sides are rounded outward (:mod:`._format`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from canav_verify.report._format import fmt_bracket, fmt_down, fmt_point, fmt_up, to_float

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

    @property
    def bracket_text(self) -> str:
        """The bracket rounded outward, or a dash."""
        if self.bracket is None:
            return "—"
        return f"{self.bracket_label} ∈ {fmt_bracket(*self.bracket)}"


def _pair(d: dict) -> tuple[float, float]:
    return to_float(d["lower"]), to_float(d["upper"])


def _lemma1(c: dict, n_robots: int) -> VerdictRow:
    lo, hi = _pair(c["L_active"])
    nu = float(c["nu"])
    v = c["verdict"]
    if n_robots < 2:
        hint = "vacuous for N = 1 (no robot pairs)"
    elif v == "holds":
        hint = f"holds: ν = {fmt_point(nu)} > {fmt_up(hi)}, the sound upper side of L"
    elif math.isinf(hi):
        hint = (f"ν must exceed L ≥ {fmt_down(lo)} (witness side); L has no finite sound upper "
                "side (the sound lower side of inf h is 0): no ν can be certified with these "
                "bounds (raise the budget or δ)")
    elif v == "fails":
        hint = f"ν > {fmt_up(hi)} would hold (sound side of L)"
    else:
        hint = (f"inconclusive: ν = {fmt_point(nu)} lies in the gap {fmt_bracket(lo, hi)}; "
                f"ν > {fmt_up(hi)} would hold (sound side), or raise the budget")
    if c.get("verdict_printed") and c["verdict_printed"] != v:
        hint += f" (with h as printed in eq 18: {c['verdict_printed']})"
    return VerdictRow("lemma1", "Lemma 1 (eq 19)", "ν > L(δ)", v, "L", (lo, hi), "ν",
                      fmt_point(nu), hint)


def _lemma4(c: dict, quantities: dict) -> VerdictRow:
    lo, hi = _pair(c["T_eq32"])
    ig = quantities.get("inf_grad_J")
    why = ("the sound lower side of inf ‖∇_q J‖ over F3 is 0" if ig is not None
           and to_float(ig["lower"]) <= 0 else "eqs 32, 33 and 36 all have an infinite sound side")
    k = float(c["kappa"])
    v = c["verdict"]
    if v == "holds":
        hint = f"holds: κ = {fmt_point(k)} > {fmt_up(hi)}, the sound upper side of T"
    elif math.isinf(hi):
        hint = (f"κ must exceed T ≥ {fmt_down(lo)} (witness side of eq 32); T has no finite "
                f"sound upper side ({why}): no κ can be certified with these bounds")
    elif v == "fails":
        hint = f"κ > {fmt_up(hi)} would hold (sound side of T)"
    else:
        hint = (f"inconclusive: κ = {fmt_point(k)} lies in the gap {fmt_bracket(lo, hi)}; "
                f"κ > {fmt_up(hi)} would hold (sound side), or raise the budget")
    return VerdictRow("lemma4", "Lemma 4 (eqs 32-36)", "κ > T(δ, ε)", v, "T", (lo, hi), "κ",
                      fmt_point(k), hint)


def _lemma5(c: dict) -> VerdictRow:
    lo, hi = _pair(c["eps_s"])
    e = float(c["epsilon"])
    v = c["verdict"]
    note = c.get("note", "")
    e1 = c.get("eps_1_lower")
    e1 = None if e1 is None else to_float(e1)
    if v == "holds":
        hint = "vacuous: no obstacles (F0 is empty)" if "vacuous" in note else (
            f"holds: ε = {fmt_point(e)} < {fmt_down(e1 if e1 is not None else lo)}, the sound "
            "lower side of ε_1 = min(min ε_ij, ε_s)")
    elif v == "fails":
        hint = (f"ε < {fmt_down(lo)} (sound lower side of ε_s) would meet ε < ε_s" if lo > 0
                else "no ε > 0 works: ε_s ≤ 0, the target-distance assumption of Lemma 5 fails")
    elif e < lo:
        hint = (f"ε < ε_s is met (sound side), but the proved ε_1 ≥ {fmt_down(e1)} does not "
                "exceed ε: lower ε, or raise the box budget to tighten ε_ij" if e1 is not None
                else "ε < ε_s is met (sound side), but ε_s ≤ 0 leaves no ε_ij region")
    else:
        hint = (f"inconclusive: ε = {fmt_point(e)} lies in the gap {fmt_bracket(lo, hi)}; "
                f"ε < {fmt_down(lo)} would meet ε < ε_s (sound side)")
    return VerdictRow("lemma5", "Lemma 5 (eqs 41-44)", "ε < ε_1 ≤ ε_s", v, "ε_s", (lo, hi), "ε",
                      fmt_point(e), hint)


def _lemma6(c: dict) -> VerdictRow:
    lo, hi = _pair(c["log10_S"])
    s_lo, s_hi = _pair(c["sigma_max_Phi"])
    lmu = float(c["log10_mu"])
    v = c["verdict"]
    if v == "holds":
        hint = "holds: μ S exceeds σ_max(Φ) on the sound sides"
    elif lo == -math.inf:
        hint = ("no μ can be certified: the sound lower side of S is 0 (log10 S = -inf); "
                "Lemma 4 must hold first (κ > T) and inf β′‖∇_q J‖ needs a positive lower side")
    else:
        need = math.log10(s_hi) - lo if s_hi > 0 else -math.inf
        if need == -math.inf:
            hint = "σ_max(Φ) = 0: any μ > 0 with S > 0 would hold"
        elif v == "fails":
            hint = f"log10 μ > {fmt_up(need)} would hold (sound side of S)"
        else:
            hint = (f"inconclusive: log10 μ = {fmt_point(lmu)} in the gap; log10 μ > "
                    f"{fmt_up(need)} would hold (sound side), or raise the budget")
    return VerdictRow("lemma6", "Lemma 6 (eq 49)", "σ_max(Φ) < μ S(δ, ε, κ)", v, "log10 S",
                      (lo, hi), "log10 μ", fmt_point(lmu), hint)


def _validity(c: dict, epsilon: float) -> VerdictRow:
    v = c["verdict"]
    entries = c["entries"]
    failing = [n for n, e in entries.items() if e["verdict"] == "fails"]
    open_ = [n for n, e in entries.items() if e["verdict"] == "inconclusive"]
    if v == "holds":
        hint = f"holds: all {len(entries)} assumptions decided"
    elif failing:
        hint = (f"fails: {', '.join(failing)} (witnesses in the findings); a different layout, "
                "smaller ε or d_ij closer to r_i + r_j would be needed")
        if open_:
            hint += f"; undecided: {', '.join(open_)}"
    else:
        hint = f"inconclusive: undecided {', '.join(open_)}; raise the budget"
    return VerdictRow("validity", "Valid workspace (Sec. III-A)", "assumptions 1-3, Lemma 5's",
                      v, "", None, "ε", fmt_point(epsilon), hint)


def verdict_rows(conditions: dict, quantities: dict, *,
                 n_robots: int) -> tuple[VerdictRow, ...]:
    """The summary verdict table of a certificate's ``conditions``.

    Parameters
    ----------
    conditions, quantities : dict
        ``certificate["conditions"]`` and ``certificate["quantities"]`` (validated).
    n_robots : int
        N (Lemma 1 is vacuous for N = 1).
    """
    return (_lemma1(conditions["lemma1"], n_robots), _lemma4(conditions["lemma4"], quantities),
            _lemma5(conditions["lemma5"]), _lemma6(conditions["lemma6"]),
            _validity(conditions["validity"], float(conditions["lemma5"]["epsilon"])))
