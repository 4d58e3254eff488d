"""``render_report``: certificate (+ simulation, sweep) -> ``report.html`` and ``report.pdf``.

Everything is computed first (model, figures, documents) and written only when all of it
succeeded, each file atomically (temporary file, then rename: DESIGN 3.5).

Every report records the SHA-256 of the certificate it renders (issue 20 item 3): in the HTML a
``<meta name="canav-certificate-sha256">`` and in the PDF its Keywords, both also printed in the
provenance table. :func:`folder_mismatch` compares them with a folder's ``certificate.json``.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from pathlib import Path

from canav_verify._input import sha256_file
from canav_verify._io import atomic_write_bytes, atomic_write_text
from canav_verify.errors import ArgumentError
from canav_verify.report.contents import build_report
from canav_verify.report.figureset import render_figures
from canav_verify.report.html import report_html
from canav_verify.report.pdf import report_pdf

__all__ = ["render_report", "FORMATS", "FILE_NAMES", "certificate_sha256", "folder_mismatch",
           "recorded_sha256"]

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


SHA_KEY = "canav-certificate-sha256"
_HTML_SHA = re.compile(rb'<meta name="canav-certificate-sha256" content="([0-9a-f]{64})">')
_PDF_SHA = re.compile(rb"/Keywords \(canav-certificate-sha256:([0-9a-f]{64})\)")


def certificate_sha256(certificate) -> str | None:
    """SHA-256 of the ``certificate.json`` bytes that ``certificate`` stands for.

    A path is hashed as it is on disk; a dict (or a ``Certificate``) as
    :meth:`~canav_verify.certificates.certify.Certificate.to_json` writes it (``json.dumps`` with
    ``indent=1`` and a final newline: the committed certificates are byte-identical to this
    form). ``None`` for a ``CertificateModel`` (no file form to hash).
    """
    if isinstance(certificate, (str, Path)):
        return sha256_file(certificate)
    if not isinstance(certificate, Mapping) and hasattr(certificate, "to_json"):
        return hashlib.sha256(certificate.to_json().encode("utf-8")).hexdigest()
    if isinstance(certificate, Mapping):
        text = json.dumps(dict(certificate), indent=1, sort_keys=False) + "\n"
        return hashlib.sha256(text.encode("utf-8")).hexdigest()
    return None


_sha_of = certificate_sha256  # the parameter of render_report shadows the function


def recorded_sha256(path) -> str | None:
    """The certificate SHA-256 a ``report.html`` or ``report.pdf`` records (``None``: none)."""
    data = Path(path).read_bytes()
    m = (_PDF_SHA if str(path).endswith(".pdf") else _HTML_SHA).search(data)
    return m.group(1).decode() if m else None


def folder_mismatch(folder, certificate=None) -> str | None:
    """Why the reports in ``folder`` do not render its certificate (``None``: they do, or there
    is no report). A report without a recorded hash counts as a mismatch.

    Parameters
    ----------
    folder : path-like
    certificate : path-like, optional
        The certificate file (default: ``folder / "certificate.json"``).
    """
    folder = Path(folder)
    cert = Path(certificate) if certificate is not None else folder / "certificate.json"
    reports = [folder / n for n in FILE_NAMES.values() if (folder / n).exists()]
    if not reports:
        return None
    if not cert.exists():
        return f"{folder}: has {reports[0].name} but no {cert.name}"
    want = sha256_file(cert)
    for rep in reports:
        got = recorded_sha256(rep)
        if got != want:
            return (f"{rep} renders the certificate with SHA-256 {got or '(not recorded)'}, "
                    f"but {cert} has {want}")
    return None


def render_report(certificate_dict, out_dir, formats=FORMATS, simulation=None, *, sweep=None,
                  dpi: int = 110, landscape_resolution: int = 161,
                  certificate_sha256: str | None = None) -> dict[str, Path]:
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
    certificate_sha256 : str, keyword-only, optional
        SHA-256 of the certificate file to record; by default that of
        :func:`certificate_sha256` (``certificate_dict``).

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
    sha = certificate_sha256 or _sha_of(certificate_dict)
    if sha is not None and not re.fullmatch(r"[0-9a-f]{64}", sha):
        raise ArgumentError(f"certificate_sha256: must be 64 lower-case hex digits, got {sha!r}")
    report = build_report(certificate_dict, simulation=simulation, sweep=sweep)
    figures = render_figures(report, svg="html" in fmts, png="pdf" in fmts, dpi=dpi,
                             landscape_resolution=landscape_resolution)
    docs = {}
    if "html" in fmts:
        docs["html"] = report_html(report, figures, certificate_sha256=sha)
    if "pdf" in fmts:
        docs["pdf"] = report_pdf(report, figures, certificate_sha256=sha)
    out = Path(out_dir)
    paths = {}
    for fmt, doc in docs.items():
        path = out / FILE_NAMES[fmt]
        paths[fmt] = (atomic_write_text(path, doc) if isinstance(doc, str)
                      else atomic_write_bytes(path, doc))
    return paths
