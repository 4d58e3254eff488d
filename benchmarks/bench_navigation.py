"""Benchmark: the navigation-function certificate NF(kappa, delta) of paper-fig2 and paper-fig3.

    python benchmarks/bench_navigation.py [--full] [--fig2-budget S] [--fig3-budget S]
                                          [--skip-check] [--only NAME] [--workers N] [--team]

For each scenario at its own kappa and delta, in a process of its own (so that its peak resident
memory is its own): certify time (prove_navigation; targets of issue 14: paper-fig2 <= 60 s,
paper-fig3 <= 600 s on a 2-core machine, stretch 120 s), verdict, leaves by claim, boxes per
second, the undecided volume fraction (and how it fell: boxes and seconds to reach 10%, 1%,
0.1%), the arb re-check time of the record (target: no more than the certify time), the peak
resident memory after certifying and after the re-check (target < 2 GB), and the record's size
as JSON (format 2) beside what format 1 (round 5's raw base64 arrays, float64 vectors) takes for
the same tree, printed side by side. The default run gives paper-fig3 120 s (about 4 min in all
with the re-check); ``--full`` gives it the 600 s of the target; ``--team`` adds the certified
two-robot world ref-two-robots-certified (round 8: 64,111 boxes, 6 s, a 0.6 s re-check).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import NavigationTree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario

LEVELS = (0.1, 0.01, 0.001)
SCENARIOS = ("paper-fig2", "paper-fig3", "ref-two-robots-certified")


def _peak_mb() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20


def _b64_len(n_bytes: int) -> int:
    return 4 * ((n_bytes + 2) // 3)


def format1_bytes(tree_d: dict) -> int:
    """The JSON size the same tree takes in format 1 (raw base64 arrays, float64 vectors)."""
    t = NavigationTree.from_dict(tree_d)
    n, leaves = t.split_parent.size, t.claims.size
    arrays = (4 * n, n, leaves, t.constraint.size, 8 * t.vectors.size, 4 * t.masks.size,
              t.radial.size)
    small = {k: v for k, v in tree_d.items() if k not in (
        "split_nodes", "split_parent", "split_dim", "claims", "constraint", "vectors", "masks",
        "radial", "encoding", "vector_dtype")}
    # the fixed fields, plus each array's quoted base64 and key
    return len(json.dumps(small)) + sum(_b64_len(b) + 16 for b in arrays)


def measure(name: str, budget: float, check: bool, workers: int = 1) -> dict:
    """One scenario: certify, then (optionally) the arb re-check; a JSON-able summary."""
    ws = load_scenario(name)
    p = prepare(ws)
    kappa, delta = ws.navigation.kappa, ws.certification.delta
    r = prove_navigation(p, kappa=kappa, delta=delta, budget_s=budget, max_boxes=10**9,
                         workers=workers)
    out = {"name": name, "workers": workers, "kappa": kappa, "delta": delta, "verdict": r.verdict,
           "certify_s": r.seconds, "boxes": r.boxes, "boxes_per_s": r.boxes_per_second,
           "counts": r.counts, "undecided": r.undecided_volume / r.region_volume,
           "largest_undecided": list(r.undecided_boxes[:2]), "message": r.message,
           "peak_certify_mb": _peak_mb(), "record_bytes": len(json.dumps(r.record)),
           "record_bytes_format1": format1_bytes(r.record["tree"]) if r.record["tree"] else 0}
    tr = np.array(r.trace) if r.trace else np.zeros((0, 3))
    out["reach"] = {}
    for lv in LEVELS:
        k = np.flatnonzero(tr[:, 2] <= lv) if tr.size else []
        out["reach"][lv] = (int(tr[k[0], 0]), float(tr[k[0], 1])) if len(k) else None
    if check:
        t = time.perf_counter()
        problems = recheck_navigation(r.record, p)
        out["check_s"] = time.perf_counter() - t
        out["check"] = "verified" if not problems else "; ".join(problems[:2])
    out["dim"] = navigation_region(p, delta=delta).dim
    out["floored"] = r.floored
    out["peak_mb"] = _peak_mb()
    return out


def _child(name: str, budget: float, check: bool, workers: int) -> dict:
    cmd = [sys.executable, __file__, "--child", name, "--budget", str(budget),
           "--workers", str(workers)]
    if not check:
        cmd.append("--skip-check")
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode:
        raise SystemExit(f"{name}: benchmark child failed:\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def table(rows: list) -> list[str]:
    """The side-by-side table (one column per scenario)."""
    def reach(r, lv):
        v = r["reach"].get(lv) or r["reach"].get(str(lv))
        return f"{v[0]:,} / {v[1]:.0f} s" if v else "-"
    lines = [("", *(r["name"] for r in rows)),
             ("kappa, delta", *(f"{r['kappa']:g}, {r['delta']:g}" for r in rows)),
             ("dimension (q, x)", *(str(r["dim"]) for r in rows)),
             ("worker processes", *(str(r["workers"]) for r in rows)),
             ("verdict", *(r["verdict"] for r in rows)),
             ("certify s", *(f"{r['certify_s']:.1f}" for r in rows)),
             ("boxes", *(f"{r['boxes']:,}" for r in rows)),
             ("boxes/s", *(f"{r['boxes_per_s']:,.0f}" for r in rows)),
             ("undecided volume", *(f"{r['undecided']:.3g}" for r in rows)),
             *((f"undecided <= {lv:g} after (boxes / s)", *(reach(r, lv) for r in rows))
               for lv in LEVELS),
             ("saddle leaves", *(str(sum(v for k, v in r["counts"].items() if "saddle" in k))
                                 for r in rows)),
             ("undecided leaves", *(f"{r['counts']['undecided']:,}" for r in rows)),
             ("  of which at the width floor", *(f"{r['floored']:,}" for r in rows)),
             ("re-check s", *(f"{r['check_s']:.1f}" if "check_s" in r else "-" for r in rows)),
             ("check/certify (<= 1)", *(f"{r['check_s'] / max(r['certify_s'], 1e-9):.2f}"
                                        if "check_s" in r else "-" for r in rows)),
             ("re-check", *(r.get("check", "-") for r in rows)),
             ("record bytes (format 2)", *(f"{r['record_bytes']:,}" for r in rows)),
             ("  same tree in format 1", *(f"{r['record_bytes_format1']:,}" for r in rows)),
             ("peak MB certify (< 2048)", *(f"{r['peak_certify_mb']:.0f}" for r in rows)),
             ("peak MB with re-check", *(f"{r['peak_mb']:.0f}" for r in rows))]
    w0 = max(len(x[0]) for x in lines)
    ws = [max(len(x[i]) for x in lines) for i in range(1, len(rows) + 1)]
    return ["  ".join([x[0].ljust(w0), *(v.rjust(w) for v, w in zip(x[1:], ws, strict=True))])
            for x in lines]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fig2-budget", type=float, default=60.0)
    ap.add_argument("--fig3-budget", type=float, default=None,
                    help="seconds for paper-fig3 (default 120, or 600 with --full)")
    ap.add_argument("--full", action="store_true", help="paper-fig3 at the 600 s target")
    ap.add_argument("--skip-check", action="store_true")
    ap.add_argument("--only", choices=SCENARIOS)
    ap.add_argument("--team", action="store_true",
                    help="also ref-two-robots-certified (budget: --team-budget, 600 s)")
    ap.add_argument("--team-budget", type=float, default=600.0)
    ap.add_argument("--workers", type=int, default=1, help="processes per batch (default 1)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--budget", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(measure(args.child, args.budget, not args.skip_check, args.workers)))
        return
    fig3 = args.fig3_budget if args.fig3_budget is not None else (600.0 if args.full else 120.0)
    rows = []
    for name, budget in zip(SCENARIOS, (args.fig2_budget, fig3, args.team_budget), strict=True):
        if (args.only and name != args.only) or (
                not args.only and name == SCENARIOS[2] and not args.team):
            continue
        rows.append(_child(name, budget, not args.skip_check, args.workers))
        print(f"{name}: {rows[-1]['message']}", file=sys.stderr)
    print("== key figures ==")
    print("\n".join(table(rows)))
    for r in rows:
        for b in r["largest_undecided"]:
            print(f"{r['name']} undecided box (file frame): lo={b['lo']} hi={b['hi']}")


if __name__ == "__main__":
    main()
