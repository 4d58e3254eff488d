"""Benchmark: ``certify`` end to end with the default budgets, bracket by bracket (issue 16).

Per quantity: relative gap, boxes, seconds, status (which budget bound) and the sound side's
source (the interval branch and bound on the original expression, or a proved exact form).
Per scenario: certify seconds (wall and CPU) and how many finite brackets meet the gap target.
Targets: every finite bracket within the gap target (1e-3) or saying why not; paper-fig3
certify <= 120 s; peak memory <= 2 GB. The check/certify ratio is ``bench_check``'s.

    python benchmarks/bench_certify.py [SCENARIO ...]
"""

from __future__ import annotations

import json
import math
import resource
import sys
import time

from canav_verify.bounds.bracket import float_from_json
from canav_verify.certificates.certify import certify
from canav_verify.scenarios import load_scenario

DEFAULT = ["ref-one-robot-certified", "paper-fig2", "ref-one-robot-empty",
           "ref-two-robots-one-obstacle", "ref-three-robots", "paper-fig3",
           "paper-fig4"]  # eq 51 (issue 17): ~7 min at the default budgets


def _gap(b) -> float:
    lo, hi = float_from_json(b["lower"]), float_from_json(b["upper"])
    if lo == hi:
        return 0.0
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.inf
    return (hi - lo) / max(abs(lo), abs(hi), 1e-300)


def main(names) -> None:
    rows = []
    for name in names:
        ws = load_scenario(name)
        t0, c0 = time.perf_counter(), time.process_time()
        cert = certify(ws)
        t_cert, c_cert = time.perf_counter() - t0, time.process_time() - c0
        data = json.loads(cert.to_json())
        target = data["provenance"]["budgets"]["gap"]
        print(f"\n{name}: verdict {cert.verdict}, certify {t_cert:.1f} s wall, {c_cert:.1f} s CPU")
        for w in cert.warnings:
            print(f"  {w}")
        print(f"  {'quantity':30s} {'rel. gap':>9s} {'boxes':>8s} {'seconds':>8s} "
              f"{'status':11s} sound-side source")
        met = finite = 0
        for q, b in data["quantities"].items():
            g = _gap(b)
            finite += math.isfinite(g) and b["status"] != "skipped"
            met += g <= target and b["status"] != "skipped"
            print(f"  {q:30s} {g:9.2e} {b['boxes']:8d} {b['seconds']:8.2f} {b['status']:11s} "
                  f"{b.get('source', '')}")
        rows.append((name, t_cert, c_cert, met, finite))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("\n== key figures ==")
    for name, t_cert, c_cert, met, finite in rows:
        print(f"certify {name}: {t_cert:.1f} s wall ({c_cert:.1f} s CPU); {met} of {finite} "
              "finite brackets within the gap target")
    print(f"peak memory {peak_mb:.0f} MB (target <= 2048 MB)")


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
