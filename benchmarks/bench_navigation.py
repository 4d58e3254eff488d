"""Benchmark: the navigation-function certificate NF(kappa, delta) of paper-fig2 and paper-fig3.

    python benchmarks/bench_navigation.py [--fig2-budget 60] [--fig3-budget 600] [--skip-check]

For each scenario at its own kappa and delta: certify time (prove_navigation; targets issue 14:
paper-fig2 <= 60 s, paper-fig3 <= 600 s on a 2-core machine), verdict, leaves by claim, boxes
per second, the arb re-check time of the record (target: no more than the certify time) and the
peak resident memory of the process (target < 2 GB). An inconclusive run prints where its
undecided boxes are.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

from canav_verify.checker.navigation_replay import recheck_navigation  # noqa: E402
from canav_verify.navigation.prover import prove_navigation  # noqa: E402
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario


def _peak_mb() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20


def run(name: str, budget: float, check: bool, max_boxes: int) -> list[str]:
    ws = load_scenario(name)
    p = prepare(ws)
    kappa, delta = ws.navigation.kappa, ws.certification.delta
    r = prove_navigation(p, kappa=kappa, delta=delta, budget_s=budget, max_boxes=max_boxes)
    lines = [f"{name}: kappa={kappa:g} delta={delta:g} verdict={r.verdict} ({r.status}) "
             f"certify {r.seconds:.1f} s, {r.boxes} boxes, {r.boxes_per_second:,.0f} boxes/s",
             f"  leaves: {r.counts}"]
    if r.verdict == "inconclusive":
        lines.append(f"  undecided volume fraction {r.undecided_volume / r.region_volume:.3g}; "
                     f"largest undecided boxes (file frame):")
        for b in r.undecided_boxes[:3]:
            lines.append(f"    lo={b['lo']} hi={b['hi']}")
    if check:
        t = time.perf_counter()
        problems = recheck_navigation(r.record, p)
        dt = time.perf_counter() - t
        lines.append(f"  arb re-check {dt:.1f} s ({'verified' if not problems else problems[:2]}),"
                     f" check/certify ratio {dt / max(r.seconds, 1e-9):.2f} (target <= 1)")
    lines.append(f"  peak memory {_peak_mb():.0f} MB (target < 2048)")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fig2-budget", type=float, default=60.0)
    ap.add_argument("--fig3-budget", type=float, default=600.0)
    ap.add_argument("--max-boxes", type=int, default=200_000_000)
    ap.add_argument("--skip-check", action="store_true")
    ap.add_argument("--only", choices=("paper-fig2", "paper-fig3"))
    args = ap.parse_args(argv)
    out = []
    for name, budget in (("paper-fig2", args.fig2_budget), ("paper-fig3", args.fig3_budget)):
        if args.only and name != args.only:
            continue
        out += run(name, budget, not args.skip_check, args.max_boxes)
        print("\n".join(out[-6:]), file=sys.stderr)
    print("== key figures ==")
    print("\n".join(out))


if __name__ == "__main__":
    main()
