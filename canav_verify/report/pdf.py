"""The PDF report with fpdf2: the same sections as the HTML, figures as PNG.

Unicode text (ν, κ, ‖∇_q J‖, ...) uses the DejaVu fonts that ship with matplotlib, so nothing
beyond fpdf2 and matplotlib is needed. Verdicts are coloured cells. The document's creation date
is ``SOURCE_DATE_EPOCH`` when that is set (the reproducible-builds convention: the same report
then gives the same bytes), else the current time.
"""

from __future__ import annotations

import io
import os
from datetime import UTC, datetime

import matplotlib
from fpdf import FPDF
from fpdf.fonts import FontFace

from canav_verify.report._format import fmt_bracket, fmt_point, fmt_seconds
from canav_verify.report.contents import Report, kappa_comparison

__all__ = ["report_pdf"]

_COLORS = {"holds": (26, 127, 55), "fails": (198, 40, 40), "inconclusive": (178, 106, 0)}
_HEAD = (238, 241, 245)


def _creation_date() -> datetime:
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    if epoch.isdigit():
        return datetime.fromtimestamp(int(epoch), tz=UTC)
    return datetime.now(UTC)


def _font_dir() -> str:
    return os.path.join(matplotlib.get_data_path(), "fonts", "ttf")


def _fit(text: str, width_mm: float) -> str:
    """``text`` cut to about 20 lines of a ``width_mm`` column: a longer cell (a 10,000-character
    name or note) cannot fit on one page, and fpdf2 refuses such a row."""
    limit = max(40, int(width_mm * 14))
    return text if len(text) <= limit else f"{text[:limit]}… (+{len(text) - limit} characters)"


class _Doc(FPDF):
    def __init__(self, title: str):
        super().__init__(orientation="portrait", unit="mm", format="A4")
        self.report_title = title
        d = _font_dir()
        self.add_font("dv", "", os.path.join(d, "DejaVuSans.ttf"))
        self.add_font("dv", "B", os.path.join(d, "DejaVuSans-Bold.ttf"))
        self.add_font("dv", "I", os.path.join(d, "DejaVuSans-Oblique.ttf"))
        self.add_font("dvm", "", os.path.join(d, "DejaVuSansMono.ttf"))
        self.set_auto_page_break(True, margin=14)
        self.set_margins(12, 12, 12)
        self.set_title(title)
        self.set_creator("canav-verify")
        self.set_creation_date(_creation_date())

    def footer(self):
        self.set_y(-10)
        self.set_font("dv", "", 7)
        self.set_text_color(110)
        self.cell(0, 4, f"{self.report_title} — page {self.page_no()}/{{nb}}", align="C")
        self.set_text_color(0)

    # --- building blocks ---------------------------------------------------------------
    def h1(self, text: str):
        self.set_font("dv", "B", 16)
        self.multi_cell(0, 8, text, new_x="LMARGIN", new_y="NEXT")

    def h2(self, text: str, need: float = 36):
        """A section heading, on a new page when less than ``need`` mm would follow it."""
        if self.get_y() + 12 + need > self.h - self.b_margin:
            self.add_page()
        self.ln(3)
        self.set_font("dv", "B", 12.5)
        self.multi_cell(0, 7, text, new_x="LMARGIN", new_y="NEXT")
        self.set_draw_color(200)
        self.line(self.l_margin, self.get_y(), self.w - self.r_margin, self.get_y())
        self.ln(2)

    def h3(self, text: str, verdict: str | None = None, need: float = 26):
        """A sub-heading (with a verdict badge), on a new page when less than ``need`` mm
        would follow it."""
        if self.get_y() + 8 + need > self.h - self.b_margin:
            self.add_page()
        self.ln(1.5)
        self.set_font("dv", "B", 10)
        if verdict:
            w = self.epw - 28
            y = self.get_y()
            self.multi_cell(w, 5.5, text, new_x="LMARGIN", new_y="NEXT")
            y_end = self.get_y()
            self.set_xy(self.l_margin + w + 2, y)
            self.badge(verdict)
            self.set_xy(self.l_margin, max(y_end, y + 6))
        else:
            self.multi_cell(0, 5.5, text, new_x="LMARGIN", new_y="NEXT")

    def para(self, text: str, size: float = 9, style: str = "", color: int = 0):
        self.set_font("dv", style, size)
        self.set_text_color(color)
        self.multi_cell(0, size * 0.5, text, new_x="LMARGIN", new_y="NEXT")
        self.set_text_color(0)
        self.ln(1)

    def formula(self, text: str):
        self.set_font("dvm", "", 8)
        self.set_fill_color(246, 248, 250)
        self.multi_cell(0, 4.4, "  " + text, fill=True, new_x="LMARGIN", new_y="NEXT")
        self.set_fill_color(255, 255, 255)
        self.ln(0.6)

    def badge(self, verdict: str, w: float = 26, h: float = 5.5):
        self.set_font("dv", "B", 8)
        self.set_fill_color(*_COLORS.get(verdict, (120, 120, 120)))
        self.set_text_color(255)
        self.cell(w, h, verdict.upper(), fill=True, align="C")
        self.set_text_color(0)
        self.set_fill_color(255, 255, 255)

    def table(self, headings, rows, widths, *, size: float = 7.5, verdict_col: int | None = None,
              mono_cols=()):
        self.set_font("dv", "", size)
        self.set_fill_color(255, 255, 255)
        self.set_draw_color(205, 210, 216)
        head = FontFace(emphasis="BOLD", fill_color=_HEAD)
        with super().table(col_widths=widths, width=self.epw, text_align="LEFT",
                           line_height=size * 0.47, headings_style=head,
                           borders_layout="HORIZONTAL_LINES", padding=0.8,
                           first_row_as_headings=headings is not None) as t:
            if headings is not None:
                r = t.row()
                for h in headings:
                    r.cell(h)
            for row in rows:
                r = t.row()
                for k, v in enumerate(row):
                    if k == verdict_col and v in _COLORS:
                        r.cell(v.upper(), style=FontFace(emphasis="BOLD", color=(255, 255, 255),
                                                         fill_color=_COLORS[v],
                                                         size_pt=min(size, 6.5)), align="C")
                    elif k in mono_cols:
                        r.cell(_fit(str(v), widths[k]),
                               style=FontFace(family="dvm", size_pt=size - 0.5))
                    else:
                        r.cell(_fit(str(v), widths[k]))
        self.ln(2)

    @staticmethod
    def fig_height(f, width: float) -> float:
        """Height (mm) of figure ``f`` drawn ``width`` mm wide (0 when it has no image)."""
        if f is None or f.png is None:
            return 0.0
        from PIL import Image

        with Image.open(io.BytesIO(f.png)) as im:
            w_px, h_px = im.size
        return width * h_px / w_px

    def figure(self, f, width: float):
        if f is None:
            return
        if f.error:
            self.para(f"Figure '{f.title}' could not be drawn: {f.error}", 8, "I", 120)
            return
        if f.png is None:
            return
        h = self.fig_height(f, width)
        if self.get_y() + h + 8 > self.h - self.b_margin:
            self.add_page()
        x = self.l_margin + (self.epw - width) / 2
        self.image(io.BytesIO(f.png), x=x, w=width)
        self.para(f"Figure: {f.caption}", 7.5, "I", 90)


def _summary(pdf: _Doc, r: Report):
    pdf.h2("1. Summary verdicts")
    pdf.table(("condition", "requirement", "verdict", "bracket", "gain", "what would make it hold"),
              [(v.condition, v.requirement, v.verdict, v.bracket_text, f"{v.gain_label} = {v.gain}",
                v.hint) for v in r.verdict_rows],
              (24, 25, 23, 33, 18, 67), verdict_col=2, mono_cols=(3, 4))
    pdf.para("A condition holds when the sound side of its bracket proves it, fails when the "
             "witness side disproves it, and is inconclusive otherwise. Printed brackets are "
             "rounded outward (lower side down, upper side up) to 4 significant digits; the "
             "certificate holds the exact doubles.", 7.5, "I", 90)
    pdf.table(None, r.facts, (55, 135), size=7.5)


def _bounds(pdf: _Doc, r: Report):
    pdf.h2("4. Bounds")
    pdf.para("For a sup the lower side is attained at the witness and the upper side is sound; "
             "for an inf the other way round. Gap: (upper − lower) / max(|lower|, |upper|). "
             "Witnesses in the workspace file's frame.", 7.5, "I", 90)
    rows = [(f"{q.name}\n{q.kind}; sound: {q.sound_side}", q.region, q.bracket_text, q.gap_text,
             q.method, str(q.boxes), fmt_seconds(q.seconds), q.status,
             q.witness.text(r.robot_names) if q.witness else "—") for q in r.quantities]
    pdf.table(("quantity", "region", "bracket", "gap", "method", "boxes", "time", "status",
               "witness"), rows, (30, 17, 27, 8, 16, 10, 9, 11, 42), size=6.5,
              mono_cols=(2, 3, 5, 6))
    pdf.para("; ".join(f"{q.name}: {q.expression}" for q in r.quantities), 7, "", 90)


def _conditions(pdf: _Doc, r: Report):
    pdf.h2("5. Conditions")
    for c in r.conditions:
        pdf.h3(f"{c.text.title} ({c.text.equations})", c.verdict)
        pdf.para(c.text.statement, 8.5)
        for f in c.text.formulas:
            pdf.formula(f)
        pdf.ln(1)
        if c.values:
            pdf.table(("value", "bracket / value", "how it is computed", "from"),
                      [(v.label, v.text, v.formula, ", ".join(v.inputs)) for v in c.values],
                      (38, 30, 82, 40), size=7, mono_cols=(1,))
        if c.validity:
            pdf.table(("assumption", "statement", "verdict", "method", "detail"),
                      [(e.name, e.statement, e.verdict, e.method, e.detail
                        + (f"\nwitness: {e.witness.text(r.robot_names)}" if e.witness else ""))
                       for e in c.validity], (24, 62, 20, 28, 56), size=6.8, verdict_col=2)
        if c.note:
            pdf.para(f"Note: {c.note}", 7.5, "I", 90)


def _findings(pdf: _Doc, r: Report, figures: dict):
    pdf.h2("6. Findings")
    if not r.findings:
        pdf.para("No findings: no printed claim was contradicted by a computed result.")
    for f in r.findings:
        pdf.h3(f"Finding {f.index}: {f.kind}")
        pdf.para(f.text, 8.5)
        if f.witness:
            pdf.para(f"Witness: {f.witness.text(r.robot_names)}", 7.5, "", 90)
        pdf.figure(figures.get(f"finding-{f.index}"), 175)


def _simulation(pdf: _Doc, r: Report, figures: dict, number: int):
    s = r.simulation
    pdf.h2(f"{number}. Simulation cross-check")
    pdf.para("A simulation is evidence, not proof: a finite run can refute a claim with a "
             "witness (a collision, a spurious minimum) but cannot confirm an asymptotic one.",
             7.5, "I", 90)
    if s.settings:
        pdf.table(None, s.settings, (55, 135), size=7.5)
    pdf.figure(figures.get("trajectories"), 120)
    if s.summary:
        pdf.h3("Statistics")
        pdf.table(None, s.summary, (70, 120), size=7.5)
    pdf.h3("Certified against empirical κ")
    pdf.table(("quantity", "value", "meaning"), kappa_comparison(r), (60, 45, 85), size=7.5)
    cc = s.cross_check
    if cc is not None:
        pdf.h3("Claims checked")
        pdf.table(("claim", "status"), cc.claims, (95, 95), size=7.5)
        pdf.para("No claimed statement was refuted by a run." if cc.consistent else
                 "A claimed statement was refuted by a run (see below).", 8.5)
        if cc.contradictions:
            pdf.table(("run", "kind", "claim", "strength", "region", "detail"),
                      [(str(c["run"]), c["kind"], f"{c['claim']} ({c['claim_status']})",
                        c["strength"], c["start_region"], c["detail"])
                       for c in cc.contradictions[:30]], (10, 20, 38, 20, 14, 88), size=6.8)
    if s.runs:
        pdf.h3("Runs")
        pdf.table(("run", "outcome", "reached F_d", "time to F_d (s)", "final J", "stuck",
                   "smallest clearance (m)"),
                  [(str(u["index"]), u["outcome"], str(u["reached_Fd"]),
                    fmt_point(u["time_to_Fd"]), fmt_point(u["final_J"]), str(u["stuck"]),
                    fmt_point(u["min_clearance"])) for u in s.runs[:20]],
                  (12, 30, 22, 30, 30, 26, 40), size=7)


def _sweeps(pdf: _Doc, r: Report, figures: dict, number: int):
    pdf.h2(f"{number}. Sweeps")
    pdf.figure(figures.get("sweep-T"), 180)
    pdf.figure(figures.get("sweep-S"), 120)
    pdf.table(("δ", "ε", "κ", "T", "log10 S", "verdict"),
              [(fmt_point(w.delta), fmt_point(w.epsilon), fmt_point(w.kappa),
                fmt_bracket(*w.T) if w.T else "—",
                fmt_bracket(*w.log10_S) if w.log10_S else "—", w.verdict)
               for w in r.sweep.rows], (20, 20, 20, 50, 50, 30), size=7, verdict_col=5,
              mono_cols=(0, 1, 2, 3, 4))


def _provenance(pdf: _Doc, r: Report, number: int, sha: str | None = None):
    p = r.provenance
    pdf.h2(f"{number}. Provenance")
    pdf.para("Re-check this certificate independently (a different arithmetic, python-flint arb "
             "balls, on the same SymPy model):", 8.5)
    pdf.set_font("dvm", "", 10)
    pdf.set_fill_color(13, 17, 23)
    pdf.set_text_color(230, 237, 243)
    pdf.cell(0, 8, "  " + p.command, fill=True, new_x="LMARGIN", new_y="NEXT")
    pdf.set_text_color(0)
    pdf.set_fill_color(255, 255, 255)
    pdf.ln(2)
    rows = list(p.items) + list(p.dependencies) + [(f"budget: {k}", v) for k, v in p.budgets]
    if sha:
        rows.insert(0, ("certificate SHA-256", sha))
    if p.total_seconds is not None:
        rows.append(("total time", fmt_seconds(p.total_seconds)))
    pdf.table(None, rows, (55, 135), size=7.5, mono_cols=(1,))
    if p.timings:
        pdf.table(("step", "time"), [(k, fmt_seconds(v)) for k, v in p.timings], (120, 70),
                  size=7, mono_cols=(0, 1))


def report_pdf(report: Report, figures: dict, *, certificate_sha256: str | None = None) -> bytes:
    """Render ``report`` with its ``figures`` (PNG, from
    :func:`~canav_verify.report.figureset.render_figures`) to PDF bytes; a
    ``certificate_sha256`` is recorded in the Keywords and in the provenance table."""
    r = report
    pdf = _Doc(r.title)
    if certificate_sha256:
        pdf.set_keywords(f"canav-certificate-sha256:{certificate_sha256}")
    pdf.add_page()
    pdf.h1(r.title)
    if r.description:
        pdf.para(r.description, 9.5, "", 80)
    pdf.set_font("dv", "B", 10)
    pdf.cell(36, 7, "Overall verdict:")
    pdf.badge(r.verdict, w=30, h=7)
    pdf.set_font("dv", "", 9)
    pdf.cell(0, 7, "   " + r.verdict_text, new_x="LMARGIN", new_y="NEXT")
    pdf.ln(2)
    _summary(pdf, r)
    pdf.h2("2. Workspace", need=pdf.fig_height(figures.get("workspace"), 120) + 12)
    pdf.figure(figures.get("workspace"), 120)
    if "snr" in figures:
        pdf.h3("SNR map and threshold contour",
               need=pdf.fig_height(figures.get("snr"), 130) + 12)
        pdf.figure(figures.get("snr"), 130)
    elif not r.channel_enabled:
        pdf.para("The channel is disabled (perfect link): no SNR map, no virtual obstacles.",
                 8, "I", 90)
    pdf.h2("3. φ landscape (single-robot slice, as in the paper's Fig. 2)",
           need=pdf.fig_height(figures.get("landscape"), 186) + 12)
    pdf.figure(figures.get("landscape"), 186)
    if figures.get("trajectories") is not None and r.simulation is None:
        pdf.h3("Trajectories (as in the paper's Figs. 3-5)",
               need=pdf.fig_height(figures.get("trajectories"), 120) + 12)
        pdf.figure(figures.get("trajectories"), 120)
    _bounds(pdf, r)
    _conditions(pdf, r)
    _findings(pdf, r, figures)
    number = 7
    if r.simulation is not None:
        _simulation(pdf, r, figures, number)
        number += 1
    if r.sweep is not None:
        _sweeps(pdf, r, figures, number)
        number += 1
    _provenance(pdf, r, number, certificate_sha256)
    return bytes(pdf.output())
