"""Regenerate the committed reports of the bundled scenarios.

``python -m canav_verify.report.bundled [--certificates certificates] [--out reports]`` renders
``<out>/<name>/report.html`` and ``report.pdf`` from each committed certificate. The PDF's dates
are pinned (``SOURCE_DATE_EPOCH = 0``), so the files are byte-for-byte reproducible; a test
regenerates the HTML and fails when a committed report is stale.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from canav_verify.report import render_report

__all__ = ["regenerate_reports"]


def regenerate_reports(cert_dir="certificates", out_dir="reports", names=None, *,
                       formats=("html", "pdf"), echo=print) -> list[Path]:
    """Render the report of every committed certificate (or of ``names``)."""
    os.environ.setdefault("SOURCE_DATE_EPOCH", "0")
    written = []
    folders = sorted(p for p in Path(cert_dir).iterdir() if (p / "certificate.json").exists())
    for folder in folders:
        if names and folder.name not in names:
            continue
        cert = json.loads((folder / "certificate.json").read_text(encoding="utf-8"))
        paths = render_report(cert, Path(out_dir) / folder.name, formats=formats)
        written.extend(paths.values())
        echo(f"{folder.name}: " + ", ".join(str(p) for p in paths.values()))
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m canav_verify.report.bundled",
                                description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*")
    p.add_argument("--certificates", default="certificates")
    p.add_argument("--out", default="reports")
    a = p.parse_args(argv)
    regenerate_reports(a.certificates, a.out, a.names or None)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
