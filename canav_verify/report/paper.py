"""The paper's conditions as readable text: statements and formulas with their equation numbers.

Plain Unicode (no LaTeX, no MathJax: a report opens without network access). Subscripts are
written ``q_i``, ``d_ij``; ``β′`` is the communication-aware obstacle function of eq 13.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ConditionText", "CONDITION_TEXT", "CONDITION_ORDER"]


@dataclass(frozen=True)
class ConditionText:
    """A condition of the paper.

    Attributes
    ----------
    title : str
    equations : str
        The equation numbers it uses.
    statement : str
        What it guarantees, in words.
    formulas : tuple of str
        The formulas, each ending with its equation number.
    """

    title: str
    equations: str
    statement: str
    formulas: tuple[str, ...]


CONDITION_ORDER = ("lemma1", "lemma4", "lemma5", "lemma6", "validity", "navigation",
                   "moving_target")

CONDITION_TEXT = {
    "lemma1": ConditionText(
        title="Lemma 1: no critical point of J where two robots are too close",
        equations="eqs 16-19",
        statement="For every q in E with D(q) ≠ ∅ (some pair closer than d_ij − δ), "
                  "∇_q J(q, x) ≠ 0 as long as ν ≥ L(δ).",
        formulas=(
            "h(δ) = Σ_i ‖ Σ_{j ∈ N_i(q)} (d_ij − ‖q_i − q_j‖)² (q_i − q_j)/‖q_i − q_j‖ ‖²"
            "   (eq 18)",
            "L(δ) = 2 √N (2R − r_s) / (3 √(inf_E h(δ)))   (eq 19)",
            "condition: ν ≥ L(δ), decided as ν > L   (eq 19)",
        ),
    ),
    "lemma4": ConditionText(
        title="Lemma 4: no critical point of φ in F3(δ, ε)",
        equations="eqs 32-36",
        statement="For a valid workspace there are no critical points of φ(q, x) in F3(δ, ε) "
                  "for all x as long as κ > T(δ, ε); sup and inf over F3(δ, ε) (eq 26).",
        formulas=(
            "κ > sup ‖∇_q β′‖ J / (‖∇_q J‖ β′)   (eq 32)",
            "κ > (sup J / inf ‖∇_q J‖) · sup ‖∇_q β′‖ / β′   (eq 33)",
            "sup ‖∇_q β′‖ / β′ ≤ (2RN/ε) (√2 (N − 1) + 2M′ + 1)   (eq 35)",
            "T(δ, ε) = (2RN/ε) (√2 (N − 1) + 2M′ + 1) · sup J / inf ‖∇_q J‖   (eq 36)",
        ),
    ),
    "lemma5": ConditionText(
        title="Lemma 5: no local minimum of φ near an obstacle, F0(δ, ε)",
        equations="eqs 37-44",
        statement="If d_ij is close to r_i + r_j (a robot near an obstacle keeps ‖q_i − q_j‖ > "
                  "d_ij) and the target is far from the obstacles (‖q_j − x‖ > r_s + "
                  "max_i (r_i + r_j)), there is no local minimum of φ in F0(δ, ε) for ε < ε_1.",
        formulas=(
            "ε_s = min_j { (‖q_j − x‖ − r_s)² − [max_i (r_i + r_j)]² }   (Lemma 5)",
            "ε_ij = inf over B′_ij(ε_s) − F_d(δ) of |Γ| / |Ξ|   (eqs 41-42)",
            "bounded as ε_ij ≥ inf −Γ / |Ξ| (with Ξ corrected; > 0 also proves Γ < 0)",
            "condition: ε < ε_1 = min{ min_ij ε_ij, ε_s }   (Lemma 5)",
        ),
    ),
    "lemma6": ConditionText(
        title="Lemma 6: convergence to F_d(δ) from F3(δ, ε)",
        equations="eqs 46-49",
        statement="Starting in F3(δ, ε) with κ > T(δ, ε), u = −μ ∇_q φ drives the system to "
                  "F_d(δ) for any x as long as σ_max(Φ) < μ S(δ, ε, κ).",
        formulas=(
            "dφ/dt = −μ ‖∇_q φ‖² + (∇_x φ)ᵀ Φ x   (eq 46)",
            "S(δ, ε, κ) = (inf β′‖∇_q J‖)² [κ − T]² / (κ² [(sup J)^κ + sup β′]^(1 + 1/κ) · "
            "sup β′ ‖∇_x J‖ ‖x‖)   (eq 49)",
            "condition: σ_max(Φ) < μ S(δ, ε, κ), decided in log10: "
            "log10 σ_max(Φ) < log10 μ + log10 S   (eq 49)",
        ),
    ),
    "validity": ConditionText(
        title="Valid workspace (Section III-A) and the workspace assumptions of Lemma 5",
        equations="eqs 21-22",
        statement="There exist δ_0, ε_0 such that for δ ≤ δ_0, ε ≤ ε_0 and all x: the sets "
                  "B′_ij(ε) are pairwise disjoint, F_d(δ) ∩ B′_ij(ε) = ∅ for robot-obstacle "
                  "and robot-boundary pairs, and a collision with the point target is "
                  "negligible.",
        formulas=(
            "B′_ij(ε) = { q | 0 < β′_ij(q) < ε }   (eq 21)",
            "F_d(δ) = { q | 0 ≤ J(q, x) < δ, ‖q_i − q_j‖ ≥ d_ij }   (eq 22)",
            "β′_ij = ‖q_i − q_j‖² − (r_i + r_j)²,  β′_{i,N+M′+1} = (R − r_i)² − ‖q_i‖²"
            "   (eqs 7, 13)",
        ),
    ),
    "navigation": ConditionText(
        title="Navigation function NF(κ, δ): no spurious local minimum (the repaired route)",
        equations="eq 27; DESIGN section 6",
        statement="For every target position x in the region, every critical point of φ(·, x) "
                  "in the interior of F′ with J ≥ δ is a strict saddle. For a static target "
                  "the gradient flow of φ (any μ > 0) stays in F′ (Lemma 3) and, from every "
                  "start outside a set of measure zero, converges to critical points with "
                  "J < δ (Koditschek and Rimon 1990; stable-manifold theorem). It needs none of "
                  "Lemmas 1, 4, 5 or the valid-workspace assumptions, and covers F1.",
        formulas=(
            "φ^κ = J^κ / (J^κ + β′) = sigmoid(κ ψ),  ψ = ln J − (ln β′)/κ",
            "critical points: κ ∇J = J ∇ ln β′",
            "curvature: κ J² ∇²ψ = κ (J ∇²J − ∇J ∇Jᵀ) − J² ∇² ln β′",
            "leaf claims: outside; u·w(κ∇J − J∇ln β′) > 0 (no critical point); "
            "ηᵀ(κ J² ∇²ψ)η < 0 (saddle)",
        ),
    ),
    "moving_target": ConditionText(
        title="Moving target: ψ decreases on F3(δ, ε) (per control law)",
        equations="eq 3; issue 18",
        statement="For u = −μ c ∇_q ψ with c > 0 and ẋ = Φ x, ψ decreases on F3 for every "
                  "target position of the region when μ > sup R / c. The psi law has c = 1, the "
                  "scheduled law (footnote 3) c = φ, the paper's law c = φ (1 − w). A Lyapunov "
                  "decrease while the target is in the region, not a convergence theorem; a "
                  "static target holds trivially.",
        formulas=(
            "dψ/dt = −μ c ‖∇_q ψ‖² + (∇_x J)ᵀ Φ x / J",
            "R = J (∇_x J)ᵀ Φ x / ‖∇_q J − (J/κ) ∇β′/β′‖² ≤ max(0, sup R0) / (1 − T/κ)²,"
            "  R0 = J (∇_x J)ᵀ Φ x / ‖∇_q J‖²",
            "inf φ ≥ δ / ((sup J)^κ + sup β′)^(1/κ);  1 − w ≥ ε^P / ((sup J)^κ + sup β′)",
        ),
    ),
}
