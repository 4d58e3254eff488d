"""Reports a researcher can read, check and cite: HTML (self-contained) and PDF.

``render_report(certificate, out_dir)`` writes ``report.html`` and ``report.pdf``: the summary
verdict table with what would make each condition hold, the workspace (and SNR map), the phi
landscape, the bounds table, the conditions with their formulas and equation numbers, the
findings with their witness configurations, the simulation cross-check and sweeps when given,
and the provenance with the re-check command.

Layers (computing apart from drawing): :func:`build_report` makes the frozen :class:`Report`
from the certificate; :func:`render_figures` draws its figures (SVG and PNG);
:func:`report_html` and :func:`report_pdf` lay it out.
"""

from canav_verify.report.contents import Report, build_report, load_certificate
from canav_verify.report.figureset import RenderedFigure, render_figures
from canav_verify.report.html import report_html
from canav_verify.report.pdf import report_pdf
from canav_verify.report.render import FILE_NAMES, FORMATS, render_report
from canav_verify.report.simulation import load_simulation
from canav_verify.report.sweeps import sweep_table

__all__ = [
    "FILE_NAMES",
    "FORMATS",
    "RenderedFigure",
    "Report",
    "build_report",
    "load_certificate",
    "load_simulation",
    "render_figures",
    "render_report",
    "report_html",
    "report_pdf",
    "sweep_table",
]
