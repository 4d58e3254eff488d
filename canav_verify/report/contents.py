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
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from canav_verify.certificates.schema import SCHEMA_ID, CertificateModel
from canav_verify.checker import UNCHECKED
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.report._format import (
    clamp_nonnegative,
    fmt_bracket,
    fmt_down,
    fmt_gap,
    fmt_point,
    fmt_up,
    to_float,
)
from canav_verify.report.advice import VerdictRow, verdict_rows
from canav_verify.report.paper import CONDITION_ORDER, CONDITION_TEXT, ConditionText
from canav_verify.report.scene import Scene, Witness
from canav_verify.report.simulation import SimulationView, simulation_view
from canav_verify.report.sweeps import SweepTable, sweep_table
from canav_verify.workspace import Workspace

__all__ = ["QuantityRow", "ValueLine", "ValidityRow", "ConditionView", "FindingView",
           "GeometryRow", "Provenance", "Report", "build_report", "load_certificate",
           "kappa_comparison", "needed_log10_S", "status_text", "Names", "CHECK_COMMAND",
           "NONNEGATIVE", "QUANTITY_CONDITION", "KIND_CONDITION", "IMPOSSIBLE_KINDS"]

CHECK_COMMAND = "canav check FOLDER/certificate.json"
"""FOLDER: the folder of this report (``canav certify --out`` writes both there)."""

NONNEGATIVE = {
    "inf_h_printed": "h (eq 18) is a sum of squared norms",
    "inf_h_active": "h (eq 18) is a sum of squared norms",
    "sup_A_norm2": "a squared norm",
    "sup_J": "J (eq 14) is a sum of squares",
    "inf_grad_J": "a norm",
    "sup_grad_beta_over_beta": "a norm over β′ > 0 (F′)",
    "sup_ratio_eq32": "a ratio of norms and J ≥ 0 over β′ > 0",
    "inf_beta_grad_J": "β′ > 0 on F′ times a norm",
    "sup_beta": "β′ > 0 on F′",
    "sup_beta_grad_x_J_norm_x": "β′ > 0 times norms",
    "inf_J": "J (eq 51) is a sum of squares and noise variances σ² ≥ 0",
}
"""Quantities that are never negative by their definition, and why: a negative side of their
bracket is outward rounding (e.g. ``-9.882e-324``), and the report clamps it at the proved bound
0, saying so (issue 19)."""

QUANTITY_CONDITION = {
    "inf_h_printed": "lemma1", "inf_h_active": "lemma1", "sup_A_norm2": "lemma1",
    "sup_J": "lemma4", "inf_grad_J": "lemma4", "sup_grad_beta_over_beta": "lemma4",
    "sup_ratio_eq32": "lemma4", "inf_eps_ij": "lemma5", "inf_beta_grad_J": "lemma6",
    "sup_beta": "lemma6", "sup_beta_grad_x_J_norm_x": "lemma6",
    "sup_moving_target_R0": "moving_target",
}
"""The condition a quantity belongs to (the part of a name before ``:``)."""

KIND_CONDITION = {
    "assumption-fails": "validity", "navigation-certified-beyond-lemmas": "navigation",
    "spurious-local-minimum": "navigation", "critical-point-candidate": "navigation",
    "gain-unrealistic": "moving_target", "moving-target-unmeetable": "moving_target",
    "moving-target-unmeetable-unproved": "moving_target", "static-target": "moving_target",
    "objective-not-C1": "noise_goal", "moving-target-law-unbounded": "moving_target",
}
"""The condition of a finding that names no quantity (or whose kind decides it)."""

IMPOSSIBLE_KINDS = ("condition-unmeetable", "gain-unrealistic", "spurious-local-minimum",
                    "moving-target-unmeetable", "moving-target-law-unbounded")
"""Findings that prove a condition (or a law's gain) cannot be met, whatever the budget."""

_STATUS = {"budget": "budget", "empty-region": "empty region", "converged": "converged"}


def status_text(status: str, boxes: int, *, name: str = "", message: str = "") -> str:
    """A bracket's status for a reader: the certificate's own string (the newer vocabulary
    ``box budget``, ``time cap``, ``converged``, ``skipped``, ``empty region`` as it is), the
    older ones mapped; a one-box ``inf_eps_ij`` under the older vocabulary was skipped."""
    s = _STATUS.get(status, status.replace("_", " ").replace("-", " "))
    if status == "budget" and boxes <= 1 and name.startswith("inf_eps_ij:"):
        return ("skipped (a witness at or below ε settles that ε_ij > ε cannot be proved: no "
                "branch and bound)")
    if s.startswith("skipped") and message and "(" not in s:
        return f"skipped ({message})"
    return s


@dataclass(frozen=True)
class Names:
    """The workspace file's names for the certificate's ``robot<i>`` / ``obstacle<k>`` keys."""

    robots: tuple[str, ...]
    obstacles: tuple[str, ...]

    def text(self, s: str) -> str:
        """``s`` with every ``robot<i>`` and ``obstacle<k>`` replaced by the file's name."""
        def sub(m):
            names = self.robots if m.group(1) == "robot" else self.obstacles
            k = int(m.group(2))
            return names[k] if k < len(names) and names[k] else m.group(0)
        return _KEY.sub(sub, s)

    def pairs(self) -> tuple[tuple[str, str], ...]:
        """``(key, name)`` for every robot and model obstacle."""
        return (tuple((f"robot{i}", n) for i, n in enumerate(self.robots))
                + tuple((f"obstacle{k}", n) for k, n in enumerate(self.obstacles)))


_KEY = re.compile(r"\b(robot|obstacle)(\d+)\b")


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
    label: str = ""
    status_label: str = ""
    clamp: str = ""

    @property
    def bracket_text(self) -> str:
        """``[lower, upper]`` rounded outward (clamped at 0 when ``clamp`` says why)."""
        return fmt_bracket(self.lower, self.upper)

    @property
    def display_name(self) -> str:
        """The name with the workspace file's robot and obstacle names."""
        return self.label or self.name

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
    table: tuple[tuple[str, ...], ...] = ()
    """An extra table, its first row the headings (the moving target's laws side by side)."""


@dataclass(frozen=True)
class FindingView:
    """A finding (a printed claim and a computed result disagree), numbered from 1."""

    index: int
    kind: str
    text: str
    witness: Witness | None
    quantities: tuple[str, ...]
    condition: str = ""

    @property
    def anchor(self) -> str:
        """The HTML id (and PDF link name) of the finding."""
        return f"finding-{self.index}"

    @property
    def impossible(self) -> bool:
        """Whether the finding proves a condition cannot be met."""
        return self.kind in IMPOSSIBLE_KINDS


@dataclass(frozen=True)
class GeometryRow:
    """One row of the geometry-and-channel table: what, its name, centre, radius, notes."""

    what: str
    name: str
    center: str
    radius: str
    note: str = ""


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
    geometry: tuple[GeometryRow, ...] = ()
    channel: tuple[tuple[str, str], ...] = ()
    names: Names = Names((), ())
    unchecked: tuple[str, ...] = UNCHECKED

    def is_unchecked(self, field: str) -> bool:
        """Whether ``field`` (``"provenance"``, ``"quantities.*.boxes"``, ...) is metadata the
        checker does not vouch for: listed in the certificate's ``provenance.unchecked`` or in
        the checker's :data:`~canav_verify.checker.UNCHECKED` (the union: a certificate cannot
        make the report claim more than the checker re-checks)."""
        return any(u == field or u.startswith(field + "/") or field.startswith(u + ".")
                   for u in self.unchecked)

    def findings_of(self, key: str) -> tuple[FindingView, ...]:
        """The findings that concern condition ``key``."""
        return tuple(f for f in self.findings if f.condition == key)

    @property
    def verdict_text(self) -> str:
        """Why the deployment is (not) certified, by the route that decides it."""
        route = self.certificate.route
        if route == "paper":
            static = to_float(self.certificate.conditions.lemma6.sigma_max_Phi.upper) == 0.0
            return ("certified: every sufficient condition of the paper holds"
                    + (" (Lemma 6 trivially: the target is static, Φ = 0)" if static else ""))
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


def _quantity(name: str, b, names: Names) -> QuantityRow:
    lo, hi, clamp = to_float(b.lower), to_float(b.upper), ""
    why = NONNEGATIVE.get(name)
    if why is not None:
        lo, hi, clamped = clamp_nonnegative(lo, hi)
        if clamped:
            side = ("a tiny negative side" if abs(to_float(b.lower)) < 1e-290
                    else f"the negative side {fmt_down(b.lower)}")
            clamp = f"{side} (outward rounding) clamped at 0, the proved bound: {why}"
    return QuantityRow(name, b.kind, names.text(b.region), lo, hi, b.method,
                       b.boxes, b.seconds, b.status,
                       Witness.from_dict(b.witness.model_dump()) if b.witness else None,
                       b.expression, names.text(b.message), label=names.text(name),
                       status_label=status_text(b.status, b.boxes, name=name, message=b.message),
                       clamp=clamp)


def _finding_condition(kind: str, quantities) -> str:
    if kind in KIND_CONDITION:
        return KIND_CONDITION[kind]
    for q in quantities:
        key = QUANTITY_CONDITION.get(q.partition(":")[0])
        if key:
            return key
    return ""


def _derived(label: str, d) -> ValueLine:
    return ValueLine(label, fmt_bracket(d.lower, d.upper), d.formula, tuple(d.inputs))


def _conditions(cm: CertificateModel, names: Names) -> tuple[ConditionView, ...]:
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
                     (_eps_1_line(to_float(l5.eps_1_lower)),)),
                   ValueLine("ε", fmt_point(l5.epsilon))),
        "lemma6": (_derived("log10 S(δ, ε, κ)", l6.log10_S),
                   _derived("σ_max(Φ)", l6.sigma_max_Phi),
                   ValueLine("log10 μ", fmt_point(l6.log10_mu))),
        "validity": (),
        "navigation": tuple(ValueLine(v.label, names.text(v.text), v.formula, v.inputs)
                            for v in _navigation_lines(c.navigation)),
        "moving_target": _moving_target_lines(c.moving_target),
    }
    notes = {"lemma1": l1.note, "lemma4": l4.note, "lemma5": l5.note, "lemma6": l6.note,
             "validity": "", "navigation": c.navigation.message,
             "moving_target": c.moving_target.note}
    verdicts = {"lemma1": l1.verdict, "lemma4": l4.verdict, "lemma5": l5.verdict,
                "lemma6": l6.verdict, "validity": c.validity.verdict,
                "navigation": c.navigation.verdict, "moving_target": c.moving_target.verdict}
    rows = tuple(ValidityRow(names.text(n), names.text(e.statement), e.verdict, e.method,
                             names.text(e.detail),
                             Witness.from_dict(e.witness.model_dump()) if e.witness else None)
                 for n, e in c.validity.entries.items())
    tables = {"moving_target": _laws_table(c.moving_target)}
    return tuple(ConditionView(k, CONDITION_TEXT[k], verdicts[k], values[k],
                               names.text(notes[k] or ""),
                               rows if k == "validity" else (), tables.get(k, ()))
                 for k in CONDITION_ORDER)


def _laws_table(m) -> tuple[tuple[str, ...], ...]:
    """The three laws' gains side by side (issue 18 item 3): none for a static target."""
    if m.static or not m.laws:
        return ()
    off = m.off_saddle  # issue 18 item 2 (moving): the gains off NF's saddle boxes beside
    rows = [("law", "c in u = −μ c ∇_q ψ", "log10 μ_min (witness, sound side)", "log10 μ used",
             "verdict") + (("log10 μ_min off NF's saddle boxes", "there") if off else ())]
    for name in ("paper", "scheduled", "psi"):
        law = m.laws.get(name)
        if law is not None:
            lo, hi = law.log10_mu_min.lower, law.log10_mu_min.upper
            extra = ()
            if off and name in off.get("laws", {}):
                o = off["laws"][name]
                extra = (fmt_bracket(to_float(o["log10_mu_min"]["lower"]),
                                     to_float(o["log10_mu_min"]["upper"])), o["holds_at_gain"])
            rows.append((name + (" (simulated)" if name == m.law else ""), law.c,
                         fmt_bracket(lo, hi), fmt_point(law.log10_mu), law.verdict) + extra)
    return tuple(rows)


def _eps_1_line(lower: float) -> ValueLine:
    if lower == -math.inf:
        return ValueLine("ε_1 (from ε_ij and ε_s)", "no finite lower side proved (some ε_ij "
                         "was skipped or is unbounded below)")
    return ValueLine("ε_1 ≥ (sound side, from ε_ij and ε_s)", fmt_down(lower))


def _navigation_lines(n) -> tuple[ValueLine, ...]:
    counts = ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in n.leaf_counts.items())
    lines = [ValueLine("κ, δ", f"{fmt_point(n.kappa)}, {fmt_point(n.delta)}"),
             # the counts are a list of nine: in the wide column, not the bracket column
             ValueLine("leaves by claim", f"{sum(n.leaf_counts.values()):,} leaves", counts),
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
    for k, b in enumerate(n.undecided_boxes[:5], start=1):
        lines.append(ValueLine(f"undecided box {k} (of the largest recorded)", _box_text(b)))
    return tuple(lines)


def _box_text(b: dict) -> str:
    """``q_0 [a, b] × [c, d], ..., x [e, f] × [g, h]`` of an undecided ``(q, x)`` box."""
    lo, hi = b.get("lo") or (), b.get("hi") or ()
    parts = []
    for i, (l_, h_) in enumerate(zip(lo, hi, strict=False)):
        label = "x" if i == len(lo) - 1 else f"robot{i}"
        parts.append(f"{label} {fmt_bracket(l_[0], h_[0])} × {fmt_bracket(l_[1], h_[1])}")
    return ", ".join(parts)


def _moving_target_lines(m) -> tuple[ValueLine, ...]:
    if m.static:
        return (ValueLine("target", "static (Φ = 0): holds trivially for every law"),)
    lines = [ValueLine("law simulated", m.law)]
    if m.sup_R is not None:
        lines.append(_derived("sup R over F3", m.sup_R))
    for name, law in m.laws.items():
        lines.append(_derived(f"log10 μ_min, {name} law ({law.c})", law.log10_mu_min))
        lines.append(ValueLine(f"{name} law at log10 μ = {fmt_point(law.log10_mu)}", law.verdict))
    off = m.off_saddle  # issue 18 item 2 (moving): F3 minus NF's saddle (and undecided) boxes
    if off:
        r = off["sup_R"]
        ex = off.get("excluded") or {}
        lines += [ValueLine("sup R over F3 minus NF's saddle boxes (witness, sound side)",
                            fmt_bracket(to_float(r["lower"]), to_float(r["upper"]))),
                  ValueLine("excluded boxes (saddle, undecided)",
                            f"{ex.get('boxes', 0):,}, {ex.get('undecided_boxes', 0):,}",
                            f"volume over (q, x): {ex.get('volume') or 0:.4g} saddle, "
                            f"{ex.get('undecided_volume') or 0:.4g} undecided"),
                  # the statement is prose: in the wide column, not the bracket column
                  ValueLine("off NF's saddle boxes", "a Lyapunov decrease", off["statement"])]
    return tuple(lines)


def _pairs(d: Mapping | None) -> tuple[tuple[str, str], ...]:
    out = []
    for k, v in (d or {}).items():
        out.append((str(k), fmt_point(v) if isinstance(v, float) else str(v)))
    return tuple(out)


_PROVENANCE_KEYS = ("package", "version", "git_revision", "git_dirty", "created_utc",
                    "workspace_sha256", "seed")


def _provenance(p: dict, names: Names) -> Provenance:
    items = tuple((k, _prov_value(k, p.get(k))) for k in _PROVENANCE_KEYS
                  if p.get(k) is not None)
    timings = p.get("timings_s") or {}
    total = timings.get("total")
    return Provenance(
        items=items, dependencies=_pairs(p.get("dependencies")), budgets=_pairs(p.get("budgets")),
        timings=tuple((names.text(k), float(v)) for k, v in timings.items()
                      if k != "total" and isinstance(v, (int, float))),
        total_seconds=float(total) if isinstance(total, (int, float)) else None)


def _prov_value(key: str, v) -> str:
    if key == "git_dirty":
        return "yes: uncommitted changes in the checkout" if v else "no (a clean checkout)"
    return str(v)


def _xy(p) -> str:
    return f"({fmt_point(p[0])}, {fmt_point(p[1])})"


def _geometry(ws: Workspace, cm: CertificateModel) -> tuple[GeometryRow, ...]:
    """Robots, obstacles (real and model discs, virtual or not), boundary, base station and
    target region, named as in the workspace file, with the certificate's keys."""
    eff = cm.effective_workspace
    rows = [GeometryRow("workspace disc", "W", _xy(ws.workspace.center),
                        fmt_point(ws.workspace.radius)),
            GeometryRow("effective disc R′ (eq 13's boundary)", "R′", _xy(eff["center"]),
                        fmt_point(eff["radius"]), str(eff.get("radius_limited_by") or ""))]
    for i, r in enumerate(ws.robots):
        rows.append(GeometryRow("robot (start)", r.name, _xy(r.start), fmt_point(r.radius),
                                f"certificate key robot{i}"))
    model = eff.get("obstacles", ())
    for k, o in enumerate(model):
        src = str(o.get("source", ""))
        virtual = src not in ("", "real")
        att = o.get("attenuation_db_per_m")
        note = [f"certificate key obstacle{k}",
                f"virtual ({src}: unsafe SNR cells)" if virtual else "real"]
        if att is not None and not virtual:
            note.append(f"attenuation {fmt_point(att)} dB/m")
        rows.append(GeometryRow("model obstacle disc (M′, eq 13)", str(o.get("name") or k),
                                _xy(o["center"]), fmt_point(o["radius"]), "; ".join(note)))
    names = {str(o.get("name")) for o in model}
    for o in ws.obstacles:
        if o.name not in names:
            rows.append(GeometryRow("real obstacle (not a model disc)", o.name, _xy(o.center),
                                    fmt_point(o.radius), "absorbed into another disc or "
                                    "outside R′"))
    rows.append(GeometryRow("base station", "", _xy(ws.base_station.position), "—"))
    reg = ws.target.region
    rows.append(GeometryRow("target region (every x in it)", "", _xy(reg.center),
                            fmt_point(reg.radius), f"target start {_xy(ws.target.start)}"))
    return tuple(rows)


def _channel_rows(ws: Workspace) -> tuple[tuple[str, str], ...]:
    ch = ws.channel
    if not ch.enabled:
        return (("channel", "disabled (perfect link): no virtual obstacles, R′ = R"),)
    pl, sh, fa = ch.path_loss, ch.shadowing, ch.fading
    rows = [("receiver", ch.receiver), ("threshold (eq 10)", f"{fmt_point(ch.threshold_db)} dB"),
            ("transmit power, noise floor", f"{fmt_point(ch.transmit_power_dbm)} dBm, "
                                            f"{fmt_point(ch.noise_floor_dbm)} dBm"),
            ("path loss K, exponent, near field",
             f"{fmt_point(pl.K_db)} dB, {fmt_point(pl.exponent)}, {fmt_point(pl.near_field_m)} m"),
            ("shadowing", f"variance {fmt_point(sh.variance_db2)} dB², decorrelation "
                          f"{fmt_point(sh.decorrelation_m)} m, seed {sh.seed}"
             if sh.enabled else "off"),
            ("multipath fading", f"Rician K {fmt_point(fa.rician_k)}, wavelength "
                                 f"{fmt_point(fa.wavelength_m)} m, seed {fa.seed}"
             if fa.enabled else "off"),
            ("grid resolution", f"{fmt_point(ch.grid_resolution_m)} m")]
    if ch.receiver != "packet-dropping":
        rows.append(("margin, bits", f"{fmt_point(ch.margin_db)} dB, {ch.bits}"))
    return tuple(rows)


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
    names = Names(tuple(r.name for r in ws.robots),
                  tuple(str(o.get("name") or "")
                        for o in cm.effective_workspace.get("obstacles", ())))
    findings = tuple(FindingView(k + 1, f.kind, names.text(f.text),
                                 Witness.from_dict(f.witness.model_dump()) if f.witness else None,
                                 tuple(names.text(q) for q in f.quantities),
                                 _finding_condition(f.kind, f.quantities))
                     for k, f in enumerate(cm.findings))
    listed = cm.provenance.get("unchecked")
    unchecked = tuple(dict.fromkeys((*UNCHECKED, *(str(u) for u in listed or ()
                                                   if isinstance(listed, list)))))
    return Report(
        title=f"canav-verify report: {name}", name=name, description=ws.description,
        verdict=cm.verdict, certified=cm.certified, facts=_facts(ws, cm),
        verdict_rows=verdict_rows(cm.conditions, cm.quantities, n_robots=ws.n_robots,
                                  findings=findings),
        quantities=tuple(_quantity(n, b, names) for n, b in cm.quantities.items()),
        conditions=_conditions(cm, names), findings=findings,
        provenance=_provenance(cm.provenance, names),
        workspace=ws, scene=scene, certificate=cm,
        simulation=None if simulation is None else simulation_view(simulation),
        sweep=None if sweep is None else sweep_table(sweep),
        geometry=_geometry(ws, cm), channel=_channel_rows(ws), names=names, unchecked=unchecked)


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
