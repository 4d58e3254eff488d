"""Every figure a report embeds is drawn with the report's fixed SVG hash salt.

Without a salt, matplotlib names clip paths and glyphs with random ids (a fresh uuid per
figure), so the committed HTML could not regenerate byte for byte; with a different
matplotlib the ids would differ too. Each figure kind (workspace, SNR map, phi landscape,
witnesses, trajectories) is rendered twice under different global salts: the SVG must not change.
"""

from __future__ import annotations

import matplotlib
from test_report_support import variant

from canav_verify.report import build_report, render_figures


def _report():
    from canav_verify.channel import effective_workspace
    from canav_verify.simulate import run_simulation
    from canav_verify.workspace import Workspace

    cert = variant(1, 1)
    ws = cert["workspace"]
    ws["channel"].update({"enabled": True, "grid_resolution_m": 2.0, "threshold_db": 17.0,
                          "transmit_power_dbm": 20.0, "noise_floor_dbm": -100.0})
    eff = effective_workspace(Workspace.from_dict(ws))
    cert["effective_workspace"] = eff.to_dict()
    sim = run_simulation(Workspace.from_dict(ws), runs=1, t_final=1.0)
    return build_report(cert, simulation=sim)


def _svgs(report, salt):
    with matplotlib.rc_context({"svg.hashsalt": salt}):
        figs = render_figures(report, png=False, dpi=30, landscape_resolution=15)
    return {k: f.svg for k, f in figs.items()}


def test_report_figures_do_not_depend_on_the_global_svg_salt():
    report = _report()
    a, b = _svgs(report, None), _svgs(report, "another salt")
    assert {"workspace", "snr", "landscape", "trajectories"} <= set(a)
    assert any(f.startswith("finding-") for f in a)
    assert any('clip-path="url(#' in s for s in a.values())  # ids that a salt would change
    for key in a:
        assert a[key] == b[key], key
