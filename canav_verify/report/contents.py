"""The report model: a frozen view of a certificate, plus optional simulations and a sweep.

:func:`build_report` validates the certificate (:class:`CertificateModel`), rebuilds the
workspace it echoes and arranges everything a reader needs in the order of the report: the
summary verdict table, the bounds table, the conditions with their formulas, the findings with
their witnesses, the simulation cross-check, the sweeps and the provenance. The HTML and PDF
renderers only lay this model out; figures are drawn from it by :mod:`.render`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from canav_verify.certificates.schema import SCHEMA_ID, CertificateModel
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.report._format import fmt_bracket, fmt_down, fmt_gap, fmt_point, fmt_up, to_float
from canav_verify.report.advice import VerdictRow, verdict_rows
from canav_verify.report.paper import CONDITION_ORDER, CONDITION_TEXT, ConditionText
from canav_verify.report.scene import Scene, Witness
from canav_verify.report.simulation import SimulationView, simulation_view
from canav_verify.report.sweeps import SweepTable, sweep_table
from canav_verify.workspace import Workspace

__all__ = ["QuantityRow", "ValueLine", "ValidityRow", "ConditionView", "FindingView",
           "Provenance", "Report", "build_report", "load_certificate", "kappa_comparison",
           "needed_log10_S", "CHECK_COMMAND"]

CHECK_COMMAND = "canav check certificate.json"


@dataclass(frozen=True)
class QuantityRow:
    """One bracket of ``certificate["quantities"]`` (DESIGN 3.2)."""

    name: str
    kind: str
    region: str
    lower: float
    upper: float
    method: str
    boxes: int
    seconds: float
    status: str
    witness: Witness | None
    expression: str
    message: str

    @property
    def bracket_text(self) -> str:
        """``[lower, upper]`` rounded outward."""
        return fmt_bracket(self.lower, self.upper)

    @property
    def gap_text(self) -> str:
        """Relative gap ``(upper - lower) / max(|lower|, |upper|)``."""
        return fmt_gap(self.lower, self.upper)

    @property
    def sound_side(self) -> str:
        """Which side is sound: ``upper`` for a sup, ``lower`` for an inf."""
        return "upper" if self.kind == "sup" else "lower"


@dataclass(frozen=True)
class ValueLine:
    """A value of a condition: label, bracket or number as text, formula and inputs."""

    label: str
    text: str
    formula: str = ""
    inputs: tuple[str, ...] = ()


@dataclass(frozen=True)
class ValidityRow:
    """One valid-workspace assumption and how it was decided."""

    name: str
    statement: str
    verdict: str
    method: str
    detail: str
    witness: Witness | None


@dataclass(frozen=True)
class ConditionView:
    """A condition: the paper's text, the certificate's values, the verdict and its note."""

    key: str
    text: ConditionText
    verdict: str
    values: tuple[ValueLine, ...]
    note: str
    validity: tuple[ValidityRow, ...] = ()


@dataclass(frozen=True)
class FindingView:
    """A finding (a printed claim and a computed result disagree), numbered from 1."""

    index: int
    kind: str
    text: str
    witness: Witness | None
    quantities: tuple[str, ...]


@dataclass(frozen=True)
class Provenance:
    """Where the certificate comes from and how to re-check it."""

    items: tuple[tuple[str, str], ...]
    dependencies: tuple[tuple[str, str], ...]
    budgets: tuple[tuple[str, str], ...]
    timings: tuple[tuple[str, float], ...]
    total_seconds: float | None
    command: str = CHECK_COMMAND


@dataclass(frozen=True)
class Report:
    """Everything a report shows (see :func:`build_report`).

    Attributes
    ----------
    title, name, description : str
    verdict : {"holds", "fails", "inconclusive"}
        The overall verdict; ``certified`` is true only when every condition holds.
    certified : bool
    facts : tuple of (str, str)
        N, M', R', r_s, receiver and the gains, as text.
    verdict_rows : tuple of VerdictRow
    quantities : tuple of QuantityRow
    conditions : tuple of ConditionView
    findings : tuple of FindingView
    provenance : Provenance
    workspace : Workspace
        The validated input the certificate echoes.
    scene : Scene
    certificate : CertificateModel
        The validated certificate (frozen).
    simulation : SimulationView or None
    sweep : SweepTable or None
    """

    title: str
    name: str
    description: str
    verdict: str
    certified: bool
    facts: tuple[tuple[str, str], ...]
    verdict_rows: tuple[VerdictRow, ...]
    quantities: tuple[QuantityRow, ...]
    conditions: tuple[ConditionView, ...]
    findings: tuple[FindingView, ...]
    provenance: Provenance
    workspace: Workspace
    scene: Scene
    certificate: CertificateModel
    simulation: SimulationView | None = None
    sweep: SweepTable | None = None

    @property
    def verdict_text(self) -> str:
        """Why the deployment is (not) certified, by the route that decides it."""
        route = self.certificate.route
        if route == "paper":
            return "certified: every sufficient condition of the paper holds"
        if route == "navigation":
            static = self.certificate.conditions.moving_target.static
            return ("certified: phi is a navigation function for every target position in the "
                    "region (NF), " + ("and the target is static" if static else
                                       "and psi decreases on F3 under the moving target"))
        return "not certified"

    @property
    def effective(self) -> dict:
        """The certificate's ``effective_workspace``."""
        return self.certificate.effective_workspace

    @property
    def channel_enabled(self) -> bool:
        """Whether the workspace's channel step is enabled (an SNR map exists)."""
        return bool(self.workspace.channel.enabled)

    @property
    def robot_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.workspace.robots)

    def condition(self, key: str) -> ConditionView:
        """The :class:`ConditionView` of ``key`` (``lemma1`` ... ``validity``)."""
        for c in self.conditions:
            if c.key == key:
                return c
        raise ArgumentError(f"key: no condition {key!r}")


def load_certificate(certificate) -> CertificateModel:
    """Validate a certificate given as a dict, a JSON file path, a ``Certificate`` or a
    :class:`CertificateModel`."""
    if isinstance(certificate, CertificateModel):
        return certificate
    if isinstance(certificate, (str, Path)):
        try:
            certificate = json.loads(Path(certificate).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ArgumentError(f"certificate: cannot read {str(certificate)!r} ({exc})") from None
    elif not isinstance(certificate, Mapping) and hasattr(certificate, "model"):
        return load_certificate(certificate.model)
    if not isinstance(certificate, Mapping):
        raise ArgumentError(f"certificate: expected a dict, a path or a Certificate, got "
                            f"{type(certificate).__name__}")
    try:
        return CertificateModel.model_validate(dict(certificate))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise ArgumentError(f"certificate.{loc}: {err['msg']} (not a valid {SCHEMA_ID} "
                            "certificate)") from None


def _quantity(name: str, b) -> QuantityRow:
    return QuantityRow(name, b.kind, b.region, to_float(b.lower), to_float(b.upper), b.method,
                       b.boxes, b.seconds, b.status,
                       Witness.from_dict(b.witness.model_dump()) if b.witness else None,
                       b.expression, b.message)


def _derived(label: str, d) -> ValueLine:
    return ValueLine(label, fmt_bracket(d.lower, d.upper), d.formula, tuple(d.inputs))


def _conditions(cm: CertificateModel) -> tuple[ConditionView, ...]:
    c = cm.conditions
    l1, l4, l5, l6 = c.lemma1, c.lemma4, c.lemma5, c.lemma6
    values = {
        "lemma1": (_derived("L (every pair closer than d_ij: the verdict)", l1.L_active),
                   _derived("L (h as printed, eq 18)", l1.L),
                   ValueLine("ν", fmt_point(l1.nu)),
                   ValueLine("verdict with h as printed", l1.verdict_printed)),
        "lemma4": (_derived("T by eq 32 (decides)", l4.T_eq32), _derived("T by eq 33", l4.T_eq33),
                   _derived("T by eq 36", l4.T_eq36), ValueLine("κ", fmt_point(l4.kappa))),
        "lemma5": (_derived("ε_s", l5.eps_s),
                   *(() if l5.eps_1_lower is None else
                     (ValueLine("ε_1 ≥ (sound side, from ε_ij and ε_s)",
                                fmt_down(to_float(l5.eps_1_lower))),)),
                   ValueLine("ε", fmt_point(l5.epsilon))),
        "lemma6": (_derived("log10 S(δ, ε, κ)", l6.log10_S),
                   _derived("σ_max(Φ)", l6.sigma_max_Phi),
                   ValueLine("log10 μ", fmt_point(l6.log10_mu))),
        "validity": (),
        "navigation": _navigation_lines(c.navigation),
        "moving_target": _moving_target_lines(c.moving_target),
    }
    notes = {"lemma1": l1.note, "lemma4": l4.note, "lemma5": l5.note, "lemma6": l6.note,
             "validity": "", "navigation": c.navigation.message,
             "moving_target": c.moving_target.note}
    verdicts = {"lemma1": l1.verdict, "lemma4": l4.verdict, "lemma5": l5.verdict,
                "lemma6": l6.verdict, "validity": c.validity.verdict,
                "navigation": c.navigation.verdict, "moving_target": c.moving_target.verdict}
    rows = tuple(ValidityRow(n, e.statement, e.verdict, e.method, e.detail,
                             Witness.from_dict(e.witness.model_dump()) if e.witness else None)
                 for n, e in c.validity.entries.items())
    return tuple(ConditionView(k, CONDITION_TEXT[k], verdicts[k], values[k], notes[k],
                               rows if k == "validity" else ())
                 for k in CONDITION_ORDER)


def _navigation_lines(n) -> tuple[ValueLine, ...]:
    counts = ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in n.leaf_counts.items())
    lines = [ValueLine("κ, δ", f"{fmt_point(n.kappa)}, {fmt_point(n.delta)}"),
             ValueLine("leaves by claim", counts or "none"),
             ValueLine("boxes", f"{n.boxes:,}")]
    if n.paper_T_eq32 is not None:
        lines.append(ValueLine("the paper's T(eq 32), sound upper side",
                               f"{fmt_point(n.paper_T_eq32)} ({n.paper_T_eq32 / n.kappa:.3g} κ)"))
    else:
        lines.append(ValueLine("the paper's T(eq 32)", "infinite or not bounded (no κ meets it)"))
    if n.kappa_bracket:
        kb = n.kappa_bracket
        lines.append(ValueLine("smallest certified κ", f"in ({kb['lower']}, {kb['upper']}] "
                               f"({kb['status']})"))
    if n.verdict == "inconclusive":
        lines.append(ValueLine("undecided share of the root box",
                               f"{n.undecided_fraction:.3g}"))
    for cp in n.critical_points[:6]:
        lines.append(ValueLine("critical point found (Morse index)",
                               f"index {cp['index']} at J = {cp['J']:.4g}"))
    return tuple(lines)


def _moving_target_lines(m) -> tuple[ValueLine, ...]:
    if m.static:
        return (ValueLine("target", "static (Φ = 0): holds trivially for every law"),)
    lines = [ValueLine("law simulated", m.law)]
    if m.sup_R is not None:
        lines.append(_derived("sup R over F3", m.sup_R))
    for name, law in m.laws.items():
        lines.append(_derived(f"log10 μ_min, {name} law ({law.c})", law.log10_mu_min))
        lines.append(ValueLine(f"{name} law at log10 μ = {fmt_point(law.log10_mu)}", law.verdict))
    return tuple(lines)


def _pairs(d: Mapping | None) -> tuple[tuple[str, str], ...]:
    out = []
    for k, v in (d or {}).items():
        out.append((str(k), fmt_point(v) if isinstance(v, float) else str(v)))
    return tuple(out)


def _provenance(p: dict) -> Provenance:
    items = tuple((k, str(p.get(k))) for k in ("package", "version", "git_revision", "seed")
                  if p.get(k) is not None)
    timings = p.get("timings_s") or {}
    total = timings.get("total")
    return Provenance(
        items=items, dependencies=_pairs(p.get("dependencies")), budgets=_pairs(p.get("budgets")),
        timings=tuple((k, float(v)) for k, v in timings.items()
                      if k != "total" and isinstance(v, (int, float))),
        total_seconds=float(total) if isinstance(total, (int, float)) else None)


def _facts(ws: Workspace, cm: CertificateModel) -> tuple[tuple[str, str], ...]:
    eff = cm.effective_workspace
    d = ws.pair_distances()
    d_text = (fmt_point(next(iter(d.values()))) if d and len(set(d.values())) == 1
              else ", ".join(f"{ws.robots[i].name}-{ws.robots[j].name}: {fmt_point(v)}"
                             for (i, j), v in d.items()) or "— (N = 1)")
    sig = cm.conditions.lemma6.sigma_max_Phi
    return (
        ("N robots", str(ws.n_robots)),
        ("M' obstacle discs (real + virtual)",
         f"{len(eff.get('obstacles', ()))} ({len(eff.get('virtual_obstacles', ()))} virtual)"),
        ("R' (effective radius)", f"{fmt_point(eff.get('radius'))} m (workspace R = "
                                  f"{fmt_point(ws.workspace.radius)} m)"),
        ("r_s (sweet spot, eq 5)", f"{fmt_point(ws.sensing.r_s)} m"),
        ("receiver", ws.channel.receiver if ws.channel.enabled else "perfect link (channel off)"),
        ("ν, d_ij (eq 15)", f"{fmt_point(ws.objective.nu)}, {d_text}"),
        ("κ, log10 μ (eq 27)", f"{fmt_point(ws.navigation.kappa)}, "
                               f"{fmt_point(ws.navigation.log10_mu_value)}"),
        ("δ, ε (eqs 21-26)", f"{fmt_point(ws.certification.delta)}, "
                             f"{fmt_point(ws.certification.epsilon)}"),
        ("σ_max(Φ) (eq 3)", fmt_bracket(sig.lower, sig.upper)),
        ("target region", f"disc at ({fmt_point(ws.target.region.center[0])}, "
                          f"{fmt_point(ws.target.region.center[1])}), radius "
                          f"{fmt_point(ws.target.region.radius)} m (certified for every x in it)"),
    )


def build_report(certificate, *, simulation=None, sweep=None) -> Report:
    """Build the :class:`Report` of a certificate.

    Parameters
    ----------
    certificate : dict, path, Certificate or CertificateModel
        A ``canav-certificate/1`` certificate (validated here).
    simulation : optional
        A ``MonteCarloResult``, a ``CrossCheck``, their ``to_dict()`` (``simulation.json``, see
        :func:`~canav_verify.report.simulation.load_simulation`), or a list of these.
    sweep : optional
        A list of certificates or sweep rows (:func:`~canav_verify.report.sweeps.sweep_table`).

    Raises
    ------
    ArgumentError
        The certificate, simulation or sweep is malformed (the message names the field).
    """
    cm = load_certificate(certificate)
    try:
        ws = Workspace.from_dict(dict(cm.workspace))
    except CanavError as exc:
        raise ArgumentError(f"certificate.workspace: {exc}") from None
    scene = Scene.from_certificate(ws, cm.effective_workspace)
    name = ws.name or "workspace"
    findings = tuple(FindingView(k + 1, f.kind, f.text,
                                 Witness.from_dict(f.witness.model_dump()) if f.witness else None,
                                 tuple(f.quantities)) for k, f in enumerate(cm.findings))
    return Report(
        title=f"canav-verify report: {name}", name=name, description=ws.description,
        verdict=cm.verdict, certified=cm.certified, facts=_facts(ws, cm),
        verdict_rows=verdict_rows(cm.conditions, cm.quantities,
                                  n_robots=ws.n_robots),
        quantities=tuple(_quantity(n, b) for n, b in cm.quantities.items()),
        conditions=_conditions(cm), findings=findings, provenance=_provenance(cm.provenance),
        workspace=ws, scene=scene, certificate=cm,
        simulation=None if simulation is None else simulation_view(simulation),
        sweep=None if sweep is None else sweep_table(sweep))


def needed_log10_S(report: Report) -> float | None:
    """``log10 σ_max(Φ) - log10 μ``: the level S must exceed for Lemma 6 (None if σ = 0)."""
    s = to_float(report.certificate.conditions.lemma6.sigma_max_Phi.upper)
    if not s > 0:
        return None
    return math.log10(s) - float(report.certificate.conditions.lemma6.log10_mu)


def kappa_comparison(report: Report) -> tuple[tuple[str, str, str], ...]:
    """Certified against empirical kappa: rows ``(quantity, value, meaning)``.

    The certified side is Lemma 4's T (eq 32) from the certificate; the empirical side is the
    simulated kappa with its outcome and, from a cross-check, the kappa above which no spurious
    minimum was found (a search can miss minima: an empirical threshold is no bound).
    """
    T = report.certificate.conditions.lemma4.T_eq32
    lo, hi = to_float(T.lower), to_float(T.upper)
    rows = [("certified T(δ, ε) (Lemma 4, eq 32)", fmt_bracket(lo, hi),
             "κ above the upper (sound) side certifies no critical point of φ in F3")]
    rows.append(("certified sufficient κ", f"> {fmt_up(hi)}" if math.isfinite(hi) else "none",
                 "sound" if math.isfinite(hi) else "the sound side of T is infinite: no κ is "
                 "certified with these bounds"))
    s = report.simulation
    if s is None:
        return tuple(rows)
    if s.kappa is not None:
        k = s.kappa
        where = ("above the sound side of T: certified" if k > hi else
                 "at or below the witness side of T: the sufficient condition fails"
                 if k <= lo else "inside the gap of T: undecided")
        rows.append(("κ of the simulated law", fmt_point(k), where))
    n, reached = s.count("runs"), s.count("reached_Fd")
    if n is not None:
        rows.append(("outcome at that κ", f"{reached}/{n} reached F_d, {s.count('stuck')} stuck, "
                     f"{s.count('collisions')} collision(s)",
                     "empirical (finite time): evidence, not proof"))
    thr = s.cross_check.threshold if s.cross_check is not None else None
    if thr:
        rows += [
            ("largest κ with a spurious minimum found", fmt_point(thr.get("kappa_found")),
             "a counterexample: the true threshold is at least this"),
            ("empirical threshold (smallest κ with none found)", fmt_point(thr.get("kappa_clear")),
             "sampling and local search: may under-estimate the true threshold"),
            ("certified T / empirical threshold", fmt_point(thr.get("conservatism")),
             "how conservative the certified side is"),
        ]
    return tuple(rows)
