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
from PIL import Image

from canav_verify.report._format import fmt_bracket, fmt_point, fmt_seconds
from canav_verify.report.contents import Report, kappa_comparison

__all__ = ["report_pdf"]

_COLORS = {"holds": (26, 127, 55), "fails": (198, 40, 40), "inconclusive": (178, 106, 0),
           "impossible": (123, 31, 162)}
FIGURE_WIDTH_MM = {"wide": 186.0, "square": 160.0}
"""PDF widths of the figures: the wide ones (7.3 in) and the square ones (6.3 in) are drawn at
least at their own size, so their 9 pt legends stay at least 9 pt on the page."""
MARK = "†"
"""Marks metadata the checker does not re-check."""
_HEAD = (238, 241, 245)


def _creation_date(created_utc: str | None = None) -> datetime:
    """``SOURCE_DATE_EPOCH`` when set, else the certificate's ``created_utc`` (the same
    certificate then gives the same bytes), else now."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    if epoch.isdigit():
        return datetime.fromtimestamp(int(epoch), tz=UTC)
    if created_utc:
        try:
            return datetime.fromisoformat(created_utc.replace("Z", "+00:00"))
        except ValueError:
            pass
    return datetime.now(UTC)


def _font_dir() -> str:
    return os.path.join(matplotlib.get_data_path(), "fonts", "ttf")


def _fit(text: str, width_mm: float) -> str:
    """``text`` cut to about 20 lines of a ``width_mm`` column: a longer cell (a 10,000-character
    name or note) cannot fit on one page, and fpdf2 refuses such a row."""
    limit = max(40, int(width_mm * 14))
    return text if len(text) <= limit else f"{text[:limit]}… (+{len(text) - limit} characters)"


class _Doc(FPDF):
    def __init__(self, title: str, created_utc: str | None = None):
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
        self.set_creation_date(_creation_date(created_utc))
        self.set_lang("en")
        self.links: dict[str, int] = {}

    def link_to(self, name: str) -> int:
        """An internal link to ``name`` (placed later by :meth:`anchor`)."""
        if name not in self.links:
            self.links[name] = self.add_link()
        return self.links[name]

    def anchor(self, name: str) -> None:
        """Place the target of :meth:`link_to` (``name``) here."""
        self.set_link(self.link_to(name), y=self.get_y(), page=self.page)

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

    def h2(self, text: str, need: float = 36, anchor: str = ""):
        """A section heading (a bookmark), on a new page when less than ``need`` mm would
        follow it."""
        if self.get_y() + 12 + need > self.h - self.b_margin:
            self.add_page()
        self.ln(3)
        self.start_section(text, level=0)
        if anchor:
            self.anchor(anchor)
        self.set_font("dv", "B", 12.5)
        self.multi_cell(0, 7, text, new_x="LMARGIN", new_y="NEXT")
        self.set_draw_color(200)
        self.line(self.l_margin, self.get_y(), self.w - self.r_margin, self.get_y())
        self.ln(2)

    def h3(self, text: str, verdict: str | None = None, need: float = 26, anchor: str = ""):
        """A sub-heading (a bookmark, with a verdict badge), on a new page when less than
        ``need`` mm would follow it."""
        if self.get_y() + 8 + need > self.h - self.b_margin:
            self.add_page()
        self.ln(1.5)
        self.start_section(_fit(text, 120), level=1)
        if anchor:
            self.anchor(anchor)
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

    def text_height(self, text: str, size: float = 8.5, width: float = 0) -> float:
        """Height (mm) of :meth:`para` ``text``."""
        self.set_font("dv", "", size)
        lines = self.multi_cell(width or self.epw, size * 0.5, text, dry_run=True,
                                output="LINES")
        return len(lines) * size * 0.5 + 1

    def table(self, headings, rows, widths, *, size: float = 7.5, verdict_col: int | None = None,
              mono_cols=(), links=None):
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
            for n, row in enumerate(rows):
                r = t.row()
                link = (links or {}).get(n)
                for k, v in enumerate(row):
                    if k == verdict_col and v in _COLORS:
                        r.cell(v.upper(), style=FontFace(emphasis="BOLD", color=(255, 255, 255),
                                                         fill_color=_COLORS[v],
                                                         size_pt=min(size, 6.5)), align="C")
                    elif k in mono_cols:
                        r.cell(_fit(str(v), widths[k]),
                               style=FontFace(family="dvm", size_pt=size - 0.5))
                    elif link is not None and k == link[0]:
                        r.cell(_fit(str(v), widths[k]), link=link[1])
                    else:
                        r.cell(_fit(str(v), widths[k]))
        self.ln(2)

    @staticmethod
    def fig_height(f, width: float) -> float:
        """Height (mm) of figure ``f`` drawn ``width`` mm wide (0 when it has no image)."""
        if f is None or f.png is None:
            return 0.0
        with Image.open(io.BytesIO(f.png)) as im:
            w_px, h_px = im.size
        return width * h_px / w_px

    def figure(self, f, width: float):
        """Figure ``f`` ``width`` mm wide (with its alt text), shrunk to at most 10 % to fit
        what is left of the page, else on the next page."""
        if f is None:
            return
        if f.error:
            self.para(f"Figure '{f.title}' could not be drawn: {f.error}", 8, "I", 120)
            return
        if f.png is None:
            return
        h = self.fig_height(f, width)
        room = self.h - self.b_margin - self.get_y() - 8
        if h > room:
            if h * 0.9 <= room:
                width, h = width * room / h, room
            else:
                self.add_page()
        x = self.l_margin + (self.epw - width) / 2
        self.image(io.BytesIO(f.png), x=x, w=width, title=f"Figure: {f.title}",
                   alt_text=_fit(f.caption, 100))
        self.para(f"Figure: {f.caption}", 7.5, "I", 90)


def _summary(pdf: _Doc, r: Report):
    pdf.h2("1. Summary verdicts", anchor="summary")
    rows, links = [], {}
    for n, v in enumerate(r.verdict_rows):
        see = f"{'' if v.hint.endswith('.') else '.'} See {v.findings_text}." if v.findings else ""
        rows.append((v.condition, v.requirement, v.verdict_label, v.bracket_text,
                     f"{v.gain_label} = {v.gain}", v.hint + see))
        if v.findings:
            links[n] = (5, pdf.link_to(f"finding-{v.findings[0][0]}"))
    pdf.table(("condition", "requirement", "verdict", "bracket", "gain", "what would make it hold"),
              rows, (24, 25, 23, 33, 18, 67), verdict_col=2, mono_cols=(3, 4), links=links)
    pdf.para("A condition holds when the sound side of its bracket proves it, fails when the "
             "witness side disproves it, and is inconclusive otherwise; impossible marks a "
             "failure that a finding proves for every gain and budget. Printed brackets are "
             "rounded outward (lower side down, upper side up) to 4 significant digits; the "
             "certificate holds the exact doubles.", 7.5, "I", 90)
    pdf.h3("Deployment and gains", need=40)
    pdf.table(None, r.facts, (55, 135), size=7.5)



def _geometry(pdf: _Doc, r: Report):
    pdf.h3("Geometry and channel", need=40, anchor="geometry")
    pdf.para("As the workspace file names them; the certificate's keys robot<i> and obstacle<k> "
             "are given for reading certificate.json. Metres, the workspace file's frame.",
             7.5, "I", 90)
    pdf.table(("what", "name", "centre", "radius", "note"),
              [(g.what, g.name, g.center, g.radius, g.note) for g in r.geometry],
              (42, 28, 24, 14, 82), size=7, mono_cols=(2, 3))
    pdf.table(None, r.channel, (55, 135), size=7.5)


def _bounds(pdf: _Doc, r: Report):
    pdf.h2("4. Bounds", anchor="bounds")
    pdf.para("For a sup the lower side is attained at the witness and the upper side is sound; "
             "for an inf the other way round. Gap: (upper − lower) / max(|lower|, |upper|). "
             "Witnesses in the workspace file's frame.", 7.5, "I", 90)
    m = {f: MARK if r.is_unchecked(f"quantities.*.{f}") else ""
         for f in ("method", "boxes", "seconds", "status")}
    rows = [(f"{q.display_name}\n{q.kind}; sound: {q.sound_side}", q.region,
             q.bracket_text + (f"\n{q.clamp}" if q.clamp else ""), q.gap_text,
             q.method, str(q.boxes), fmt_seconds(q.seconds), q.status_label,
             q.witness.text(r.robot_names) if q.witness else "—") for q in r.quantities]
    pdf.table(("quantity", "region", "bracket", "gap", "method" + m["method"],
               "boxes" + m["boxes"], "time" + m["seconds"], "status" + m["status"],
               "witness"), rows, (30, 24, 27, 8, 14, 10, 9, 17, 31), size=6.5,
              mono_cols=(3, 5, 6))
    pdf.para(f"Expressions{MARK}: "
             + "; ".join(f"{q.display_name}: {q.expression}" for q in r.quantities), 7, "", 90)
    pdf.para(f"{MARK} metadata: not re-checked by canav check.", 7, "I", 90)


def _conditions(pdf: _Doc, r: Report, figures: dict):
    pdf.h2("5. Conditions", anchor="conditions")
    for c in r.conditions:
        pdf.h3(f"{c.text.title} ({c.text.equations})", c.verdict, anchor=f"cond-{c.key}")
        pdf.para(c.text.statement, 8.5)
        for f in c.text.formulas:
            pdf.formula(f)
        pdf.ln(1)
        if c.values:
            pdf.table(("value", "bracket / value", "how it is computed" + MARK, "from"),
                      [(v.label, v.text, v.formula, ", ".join(v.inputs)) for v in c.values],
                      (38, 30, 82, 40), size=7, mono_cols=(1,))
        if c.validity:
            pdf.table(("assumption", "statement" + MARK, "verdict", "method" + MARK,
                       "detail" + MARK),
                      [(e.name, e.statement, e.verdict, e.method, e.detail
                        + (f"\nwitness: {e.witness.text(r.robot_names)}" if e.witness else ""))
                       for e in c.validity], (24, 62, 20, 28, 56), size=6.8, verdict_col=2)
        if c.table:
            if len(c.table[0]) == 7:  # the laws with their gains off NF's saddle boxes
                pdf.table(c.table[0], c.table[1:], (20, 40, 32, 18, 22, 34, 24), size=6.8,
                          mono_cols=(2, 3, 5))
            else:
                pdf.table(c.table[0], c.table[1:], (30, 62, 40, 24, 34), size=7,
                          mono_cols=(2, 3))
        if c.key == "navigation":
            pdf.figure(figures.get("nf-critical"), FIGURE_WIDTH_MM["wide"])
        if c.note:
            mark = MARK if r.is_unchecked("conditions.*.note") else ""
            pdf.para(f"Note{mark}: {c.note}", 7.5, "I", 90)
        fs = r.findings_of(c.key)
        if fs:
            pdf.set_font("dv", "I", 7.5)
            pdf.set_text_color(5, 80, 174)
            for f in fs:
                pdf.cell(0, 4, f"→ finding {f.index} ({f.kind})", link=pdf.link_to(f.anchor),
                         new_x="LMARGIN", new_y="NEXT")
            pdf.set_text_color(0)
            pdf.ln(1)


def _findings(pdf: _Doc, r: Report, figures: dict):
    pdf.h2("6. Findings", anchor="findings")
    if not r.findings:
        pdf.para("No findings: no printed claim was contradicted by a computed result.")
    for f in r.findings:
        fig = figures.get(f"finding-{f.index}")
        width = FIGURE_WIDTH_MM["wide"]
        need = (pdf.text_height(f.text) + 6 + 0.9 * pdf.fig_height(fig, width)
                + (pdf.text_height(f.witness.text(r.robot_names), 7.5) if f.witness else 0))
        # keep a finding with its figure: a new page unless all of it fits (and fits a page)
        pdf.h3(f"Finding {f.index}: {f.kind}", need=min(need, 240), anchor=f.anchor)
        pdf.para(f.text, 8.5)
        if f.witness:
            pdf.para(f"Witness: {f.witness.text(r.robot_names)}", 7.5, "", 90)
        pdf.figure(fig, width)


def _simulation(pdf: _Doc, r: Report, figures: dict, number: int):
    s = r.simulation
    pdf.h2(f"{number}. Simulation cross-check", anchor="simulation")
    pdf.para("A simulation is evidence, not proof: a finite run can refute a claim with a "
             "witness (a collision, a spurious minimum) but cannot confirm an asymptotic one.",
             7.5, "I", 90)
    if s.settings:
        pdf.table(None, s.settings, (55, 135), size=7.5)
    pdf.figure(figures.get("trajectories"), FIGURE_WIDTH_MM["wide"])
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
    pdf.h2(f"{number}. Sweeps", anchor="sweeps")
    pdf.figure(figures.get("sweep-T"), FIGURE_WIDTH_MM["wide"])
    pdf.figure(figures.get("sweep-S"), FIGURE_WIDTH_MM["wide"])
    pdf.table(("δ", "ε", "κ", "T", "log10 S", "verdict"),
              [(fmt_point(w.delta), fmt_point(w.epsilon), fmt_point(w.kappa),
                fmt_bracket(*w.T) if w.T else "—",
                fmt_bracket(*w.log10_S) if w.log10_S else "—", w.verdict)
               for w in r.sweep.rows], (20, 20, 20, 50, 50, 30), size=7, verdict_col=5,
              mono_cols=(0, 1, 2, 3, 4))


def _provenance(pdf: _Doc, r: Report, number: int, sha: str | None = None):
    p = r.provenance
    pdf.h2(f"{number}. Provenance{MARK if r.is_unchecked('provenance') else ''}",
           anchor="provenance")
    pdf.para("Re-check this certificate independently (the checker's own arb code, python-flint "
             "balls and exact end-point intervals, on the same SymPy model; none of the "
             "engine's code), with the path of the certificate.json this report renders (its "
             "SHA-256 is below):", 8.5)
    pdf.set_font("dvm", "", 10)
    pdf.set_fill_color(13, 17, 23)
    pdf.set_text_color(230, 237, 243)
    pdf.cell(0, 8, "  " + p.command, fill=True, new_x="LMARGIN", new_y="NEXT")
    pdf.set_text_color(0)
    pdf.set_fill_color(255, 255, 255)
    pdf.ln(1)
    pdf.para("FOLDER: the folder of this report; canav certify --out writes the certificate and "
             "its reports there.", 7.5, "I", 90)
    rows = list(p.items) + list(p.dependencies) + [(f"budget: {k}", v) for k, v in p.budgets]
    if sha:
        rows.insert(0, ("certificate SHA-256", sha))
    if p.total_seconds is not None:
        rows.append(("total time", fmt_seconds(p.total_seconds)))
    pdf.table(None, rows, (55, 135), size=7.5, mono_cols=(1,))
    pdf.para(f"{MARK} Metadata: the checker does not re-check these fields (listed as "
             f"unchecked: {', '.join(r.unchecked)}).", 7, "I", 90)
    if p.timings:
        pdf.table(("step", "time"), [(k, fmt_seconds(v)) for k, v in p.timings], (120, 70),
                  size=7, mono_cols=(0, 1))


def report_pdf(report: Report, figures: dict, *, certificate_sha256: str | None = None) -> bytes:
    """Render ``report`` with its ``figures`` (PNG, from
    :func:`~canav_verify.report.figureset.render_figures`) to PDF bytes; a
    ``certificate_sha256`` is recorded in the Keywords and in the provenance table."""
    r = report
    pdf = _Doc(r.title, r.certificate.provenance.get("created_utc"))
    if certificate_sha256:
        pdf.set_keywords(f"canav-certificate-sha256:{certificate_sha256}")
    pdf.add_page()
    pdf.h1(r.title + (f" {MARK}" if r.is_unchecked("workspace.name") else ""))
    if r.description:
        pdf.para(r.description + (f" {MARK}" if r.is_unchecked("workspace.description") else ""),
                 9.5, "", 80)
    pdf.set_font("dv", "B", 10)
    pdf.cell(36, 7, "Overall verdict:")
    pdf.badge(r.verdict, w=30, h=7)
    pdf.set_font("dv", "", 9)
    pdf.cell(0, 7, "   " + r.verdict_text, new_x="LMARGIN", new_y="NEXT")
    pdf.ln(2)
    _summary(pdf, r)
    sq, wide = FIGURE_WIDTH_MM["square"], FIGURE_WIDTH_MM["wide"]
    pdf.h2("2. Workspace", need=0.9 * pdf.fig_height(figures.get("workspace"), sq) + 12,
           anchor="workspace")
    pdf.figure(figures.get("workspace"), sq)
    if "snr" in figures:
        pdf.h3("SNR map and threshold contour",
               need=0.9 * pdf.fig_height(figures.get("snr"), sq) + 12)
        pdf.figure(figures.get("snr"), sq)
        if "noise-variance" in figures:
            pdf.h3("Noise variance σ²(q) (eq 51) with the trajectories",
                   need=0.9 * pdf.fig_height(figures.get("noise-variance"), wide) + 12)
            pdf.figure(figures.get("noise-variance"), wide)
    elif not r.channel_enabled:
        pdf.para("The channel is disabled (perfect link): no SNR map, no virtual obstacles.",
                 8, "I", 90)
    _geometry(pdf, r)
    pdf.h2("3. φ landscape (single-robot slice, as in the paper's Fig. 2)",
           need=0.9 * pdf.fig_height(figures.get("landscape"), wide) + 12, anchor="landscape")
    pdf.figure(figures.get("landscape"), wide)
    if figures.get("trajectories") is not None and r.simulation is None:
        pdf.h3("Trajectories (as in the paper's Figs. 3-5)",
               need=0.9 * pdf.fig_height(figures.get("trajectories"), wide) + 12)
        pdf.figure(figures.get("trajectories"), wide)
    _bounds(pdf, r)
    _conditions(pdf, r, figures)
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
