"""The certificate JSON (DESIGN 3.4) as pydantic models; its JSON Schema ships with the package.

Infinities are written as the strings ``"inf"`` and ``"-inf"``; coordinates of witnesses are in
the workspace file's frame.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "SCHEMA_ID",
    "Num",
    "WitnessModel",
    "BracketModel",
    "DerivedModel",
    "Lemma1Model",
    "Lemma4Model",
    "Lemma5Model",
    "Lemma6Model",
    "NoiseGoalModel",
    "ValidityEntry",
    "ValidityModel",
    "ConditionsModel",
    "FindingModel",
    "CertificateModel",
    "certificate_json_schema",
]

SCHEMA_ID = "canav-certificate/1"

Num = float | Literal["inf", "-inf"]
Verdict = Literal["holds", "fails", "inconclusive", "not-applicable"]  # n/a: issue 17


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class WitnessModel(_Strict):
    """A configuration: robot positions ``q`` (one ``[x, y]`` each) and the target ``x``."""

    q: list[list[float]]
    x: list[float] | None = None


class BracketModel(_Strict):
    """A bounded sup or inf: the true value lies in ``[lower, upper]`` (DESIGN 3.2)."""

    kind: Literal["sup", "inf"]
    region: str
    lower: Num
    upper: Num
    witness: WitnessModel | None
    method: str
    boxes: int = Field(ge=0)
    seconds: float = Field(ge=0)
    # issue 16 (brackets): which budget bound, skipped with why, and the sound side's source
    status: Literal["converged", "box budget", "time cap", "skipped", "empty region"]
    message: str = ""
    source: str = ""
    expression: str = ""
    grad_floor: float | None = None
    exact_witness: dict[str, Any] | None = None
    # issues 16, 21: the sound side bounded through g = log f (bounds.transform); the tree is g's
    transform: Literal["log"] | None = None
    # issue 16: the sound side's tree is over the rotation-reduced region (bounds.frames)
    reduction: Literal["rotation"] | None = None


class DerivedModel(_Strict):
    """A bound derived in closed form from other brackets: ``[lower, upper]`` encloses it."""

    lower: Num
    upper: Num
    formula: str
    inputs: list[str]


class Lemma1Model(_Strict):
    """Lemma 1: ``nu >= L(delta)`` (eq 19), with ``inf h`` as printed (eq 18) and as B sums."""

    L: DerivedModel
    L_active: DerivedModel
    nu: float
    verdict_printed: Verdict
    verdict: Verdict
    note: str = ""


class Lemma4Model(_Strict):
    """Lemma 4: ``kappa > T(delta, epsilon)`` by eqs 32, 33 and 36."""

    T_eq32: DerivedModel
    T_eq33: DerivedModel
    T_eq36: DerivedModel
    kappa: float
    verdict: Verdict
    note: str = ""


class Lemma5Model(_Strict):
    """Lemma 5: ``epsilon < eps_1 = min(min_ij eps_ij, eps_s)``.

    ``eps_1_lower`` is the sound lower side of ``eps_1`` (from the ``inf_eps_ij:*`` quantities and
    ``eps_s``), absent when there is no ``eps_ij`` to bound.
    """

    eps_s: DerivedModel
    epsilon: float
    verdict: Verdict
    note: str = ""
    eps_1_lower: Num | None = None


class Lemma6Model(_Strict):
    """Lemma 6: ``sigma_max(Phi) < mu S(delta, epsilon, kappa)``, in log10."""

    log10_S: DerivedModel
    sigma_max_Phi: DerivedModel
    log10_mu: float
    verdict: Verdict
    note: str = ""


class NavigationModel(_Strict):
    """NF(kappa, delta): every critical point with ``J >= delta`` is a strict saddle (DESIGN 6)."""

    verdict: Verdict
    status: Literal["converged", "witness", "budget"]
    kappa: float
    delta: float
    leaf_counts: dict[str, int]
    boxes: int
    failure_witness: dict[str, Any] | None = None
    undecided_volume: float
    undecided_fraction: float
    undecided_boxes: list[dict[str, Any]] = []
    critical_points: list[dict[str, Any]] = []
    paper_T_eq32: float | None = None
    kappa_bracket: dict[str, Any] | None = None
    statement: str
    message: str = ""


class LawGainModel(_Strict):
    """One control law's moving-target gain: ``log10 mu_min`` and the verdict at its gain."""

    law: Literal["psi", "scheduled", "paper"]
    c: str
    log10_mu: float
    log10_mu_min: DerivedModel
    verdict: Verdict
    # issue 16: the point of F3 the witness side is evaluated at (re-checked in arb)
    witness: WitnessModel | None = None


class MovingTargetModel(_Strict):
    """Moving target: ``d psi/dt < 0`` on F3 for ``u = -mu c grad psi``, per law (issue 18)."""

    static: bool
    law: Literal["psi", "scheduled", "paper"]
    laws: dict[str, LawGainModel]
    sup_R: DerivedModel | None = None
    verdict: Verdict
    note: str = ""
    # issue 18 (moving): a proved critical point of psi in F3 where d psi/dt > 0 for every mu
    # (re-proved by the checker), and the navigation record's saddle boxes
    unmeetable: dict[str, Any] | None = None
    critical_evidence: dict[str, Any] | None = None
    nf_saddle: dict[str, Any] | None = None
    speed_cap: dict[str, Any] | None = None
    # issue 18 item 2 (moving): the condition on F3 minus NF's saddle (and undecided) boxes
    off_saddle: dict[str, Any] | None = None
    # issue 16: the scheduled and paper laws' required gain >= c/t along a proved ray
    law_ray: dict[str, Any] | None = None


class NoiseGoalModel(_Strict):
    """Eq 51's goal set (issue 17): ``inf J`` over F', the goal level and the lemma table."""

    inf_J_lower: Num
    inf_J_upper: Num
    delta: float
    goal_level: float
    tracking_set: str
    shadow_rays: list[int]
    near_field_kink: bool
    applicability: dict[str, dict[str, str]]
    verdict: Verdict


class ValidityEntry(_Strict):
    """One "valid workspace" assumption and how it was decided."""

    statement: str
    verdict: Verdict
    method: str
    detail: str = ""
    witness: WitnessModel | None = None
    witness_region: str | None = None
    quantity: str | None = None


class ValidityModel(_Strict):
    """The valid-workspace assumptions (Section III-A) and Lemma 5's workspace assumptions."""

    entries: dict[str, ValidityEntry]
    verdict: Verdict


class ConditionsModel(_Strict):
    """The paper's sufficient conditions with their values, inputs and verdicts."""

    noise_goal: NoiseGoalModel | None = None  # issue 17: eq 51's receiver only
    lemma1: Lemma1Model
    lemma4: Lemma4Model
    lemma5: Lemma5Model
    lemma6: Lemma6Model
    validity: ValidityModel
    navigation: NavigationModel
    moving_target: MovingTargetModel


class FindingModel(_Strict):
    """A place where a printed claim and a computed result disagree, with its witness."""

    kind: str
    text: str
    witness: WitnessModel | None = None
    quantities: list[str] = []


class CertificateModel(_Strict):
    """A canav-verify certificate."""

    schema_: Literal["canav-certificate/1"] = Field(alias="schema")
    verdict: Verdict
    certified: bool
    route: Literal["paper", "navigation", "none"]
    workspace: dict[str, Any]
    effective_workspace: dict[str, Any]
    quantities: dict[str, BracketModel]
    conditions: ConditionsModel
    findings: list[FindingModel]
    proof: dict[str, Any]
    provenance: dict[str, Any]

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


def certificate_json_schema() -> dict[str, Any]:
    """The JSON Schema of ``certificate.json``."""
    schema = CertificateModel.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = SCHEMA_ID
    return schema
