"""Regenerate the committed certificates of the bundled scenarios.

``python -m canav_verify.certificates.bundled [--out certificates] [NAME ...]`` certifies every
bundled scenario with the fixed budgets below and writes ``<out>/<name>/certificate.json``. The
box budget binds (the time budget is generous), so the runs are deterministic for their seed.
The tests re-check every committed certificate with the independent checker and fail when one is
stale (its echoed workspace no longer matches the bundled scenario).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from canav_verify._io import atomic_write_text
from canav_verify.certificates.certify import certify
from canav_verify.scenarios import list_scenarios, load_scenario, scenario_text

__all__ = ["BUDGET_OVERRIDES", "BUNDLED_BUDGET", "SKIPPED", "bundled_names", "regenerate"]

BUNDLED_BUDGET = {"budget_s": 1800.0, "gap": 1e-3, "max_boxes": 20_000,
                  "navigation_max_boxes": 30_000}
"""Budgets of the committed certificates: 20,000 boxes per bracket and 30,000 for the
navigation-function proof keep every proof small enough for the checker to replay in seconds
(the default budgets of ``canav certify`` are larger). The one-robot worlds get what they need
to decide NF (below)."""

BUDGET_OVERRIDES = {
    # one robot, 4-D regions: the ring where ||grad J|| is smallest needs ~1e5 boxes to separate
    "ref-one-robot-certified": {"max_boxes": 200_000},
    # the same world at kappa = 4: 200,000 boxes bring every bracket within the 1e-3 gap
    "ref-one-robot-empty": {"max_boxes": 200_000},
    # one robot, two obstacles: Lemma 5's eps_ij needs ~1e5 boxes for a sound side above 0
    # NF needed ~25k boxes there in round 6, 2.7k with no_critical_hc4 (the budget is a cap)
    "paper-fig2": {"max_boxes": 200_000, "navigation_max_boxes": 1_000_000},
    # the moving-target variants (issue 18): as their static worlds
    "ref-one-robot-certified-moving": {"max_boxes": 200_000},
    # at kappa = 1500 NF stays undecided on half the root box after 1e6 boxes: the small budget
    "paper-fig2-moving": {"max_boxes": 200_000},
    # eq 51 (issue 17): J is 17x dearer per box and its Hessians take a minute to build; with
    # these budgets certify takes ~7 min and the check ~1.5 min on 2 busy cores (NF closes no
    # box of its 5,000: inconclusive, as for the packet-dropping team of paper-fig3)
    "paper-fig4": {"max_boxes": 2_000, "navigation_max_boxes": 5_000},
    # the certified team: NF needed 8.2 M boxes in round 5, 790k with the cone claim, and 187k
    # with no_critical_hc4 (round 7); the budget is a cap, the proof decides
    "ref-two-robots-certified": {"navigation_max_boxes": 20_000_000},
    # issue 14: paper-fig3's NF holds in about 1.25 M boxes (round 8: the NEAR tree in relative
    # coordinates and the cone claim's joint bound; round 7: 9.5e-6 undecided after 7.58 M); a cap
    "paper-fig3": {"navigation_max_boxes": 4_000_000},
    # round 8: NF holds in about 1.39 M boxes (127 s on 2 workers); paper-fig5 stays undecided
    # (0.0085 of its root box after 2.96 M boxes, 242 s) and keeps the small budget
    "ref-two-robots-one-obstacle": {"navigation_max_boxes": 4_000_000},
}

SKIPPED: dict[str, str] = {}
"""Bundled scenarios without a committed certificate, with the reason."""


def bundled_names() -> list[str]:
    """The bundled scenarios that have a committed certificate."""
    return [n for n in list_scenarios() if n not in SKIPPED]


def regenerate(out_dir="certificates", names=None, *, echo=print) -> list[Path]:
    """Certify the bundled scenarios and write their certificates."""
    out = []
    for name in names or bundled_names():
        cert = certify(load_scenario(name), **{**BUNDLED_BUDGET, **BUDGET_OVERRIDES.get(name, {})},
                       workspace_source=scenario_text(name).encode("utf-8"))
        path = Path(out_dir) / name / "certificate.json"
        atomic_write_text(path, cert.to_json())
        echo(f"{name}: {cert.verdict} -> {path}")
        out.append(path)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m canav_verify.certificates.bundled",
                                description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*", help="scenarios (default: every bundled one)")
    p.add_argument("--out", default="certificates", help="output folder")
    a = p.parse_args(argv)
    regenerate(a.out, a.names or None)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
