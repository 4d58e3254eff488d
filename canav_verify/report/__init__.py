"""Reports a researcher can read, check and cite: HTML (self-contained) and PDF.

``render_report(certificate, out_dir)`` writes ``report.html`` and ``report.pdf``: the summary
verdict table with what would make each condition hold, the workspace (and SNR map), the phi
landscape, the bounds table, the conditions with their formulas and equation numbers, the
findings with their witness configurations, the simulation cross-check and sweeps when given,
and the provenance with the re-check command.

Layers (computing apart from drawing): :func:`build_report` makes the frozen :class:`Report`
from the certificate; :func:`render_figures` draws its figures (SVG and PNG);
:func:`report_html` and :func:`report_pdf` lay it out.

The report renders (issue 13 item 5). Every number, verdict, finding, witness, critical point
and undecided box it prints is the certificate's; ``R'`` and the ``M'`` discs (real and virtual)
are the certificate's ``effective_workspace`` in every figure, the SNR map's included. What it
still computes is what a certificate does not store, each through a public function of the
layer that owns it:

* the SNR at the grid nodes: :func:`canav_verify.channel.compute_snr_map` (seeded);
* the phi slice of the landscape figure: :func:`canav_verify.report.trajectories.ring_phi_slice`,
  the one slice of the report and ``canav simulate``, evaluated by the
  :class:`~canav_verify.symbolic.logphi.LogPhiEvaluator` generated from the SymPy model of the
  certificate's effective workspace;
* the trajectories figure when no simulation is given: six seeded runs through
  :func:`canav_verify.simulate.monte_carlo` (``build_system`` recomputes the channel step for
  the simulator's own collision and SNR checks).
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
