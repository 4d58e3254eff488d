"""``render_report``: certificate (+ simulation, sweep) -> ``report.html`` and ``report.pdf``.

Everything is computed first (model, figures, documents) and written only when all of it
succeeded, each file atomically (temporary file, then rename: DESIGN 3.5).
"""

from __future__ import annotations

from pathlib import Path

from canav_verify._io import atomic_write_bytes, atomic_write_text
from canav_verify.errors import ArgumentError
from canav_verify.report.contents import build_report
from canav_verify.report.figureset import render_figures
from canav_verify.report.html import report_html
from canav_verify.report.pdf import report_pdf

__all__ = ["render_report", "FORMATS", "FILE_NAMES"]

FORMATS = ("html", "pdf")
FILE_NAMES = {"html": "report.html", "pdf": "report.pdf"}


def _formats(formats) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = [f.strip() for f in formats.split(",")]
    try:
        out = tuple(dict.fromkeys(str(f).lower() for f in formats))
    except TypeError:
        raise ArgumentError(f"formats: expected a list of {FORMATS}, got {formats!r}") from None
    bad = [f for f in out if f not in FORMATS]
    if bad or not out:
        raise ArgumentError(f"formats: must be a non-empty subset of {FORMATS}, got "
                            f"{list(formats)!r}")
    return out


def render_report(certificate_dict, out_dir, formats=FORMATS, simulation=None, *, sweep=None,
                  dpi: int = 110, landscape_resolution: int = 161) -> dict[str, Path]:
    """Write the report of a certificate as HTML and/or PDF.

    Parameters
    ----------
    certificate_dict : dict, path, Certificate or CertificateModel
        A ``canav-certificate/1`` certificate.
    out_dir : path-like
        Folder for ``report.html`` and ``report.pdf`` (created if missing).
    formats : sequence of {"html", "pdf"} or str
        Which documents to write (``"html,pdf"`` accepted).
    simulation : optional
        ``MonteCarloResult``, ``CrossCheck``, their ``to_dict()`` or a list of these (see
        :func:`~canav_verify.report.simulation.simulation_view`).
    sweep : optional, keyword-only
        A list of certificates or sweep rows (see :func:`~canav_verify.report.sweeps.sweep_table`).
    dpi : int, keyword-only
        Resolution of the PDF's figures.
    landscape_resolution : int, keyword-only
        Grid points per axis of the phi landscape.

    Returns
    -------
    dict
        Format -> path written, e.g. ``{"html": Path(".../report.html"), "pdf": ...}``.

    Raises
    ------
    ArgumentError
        A malformed certificate, simulation, sweep or option (nothing is written).
    """
    fmts = _formats(formats)
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 30 <= dpi <= 600:
        raise ArgumentError(f"dpi: must be an integer in [30, 600], got {dpi!r}")
    if (isinstance(landscape_resolution, bool) or not isinstance(landscape_resolution, int)
            or not 11 <= landscape_resolution <= 801):
        raise ArgumentError(f"landscape_resolution: must be an integer in [11, 801], got "
                            f"{landscape_resolution!r}")
    report = build_report(certificate_dict, simulation=simulation, sweep=sweep)
    figures = render_figures(report, svg="html" in fmts, png="pdf" in fmts, dpi=dpi,
                             landscape_resolution=landscape_resolution)
    docs = {}
    if "html" in fmts:
        docs["html"] = report_html(report, figures)
    if "pdf" in fmts:
        docs["pdf"] = report_pdf(report, figures)
    out = Path(out_dir)
    paths = {}
    for fmt, doc in docs.items():
        path = out / FILE_NAMES[fmt]
        paths[fmt] = (atomic_write_text(path, doc) if isinstance(doc, str)
                      else atomic_write_bytes(path, doc))
    return paths
