"""Benchmark: ``certify`` end to end with the default budgets, bracket by bracket (issue 16).

Per quantity: relative gap, boxes, seconds, status (which budget bound), the sound side's
source (the interval branch and bound on the original expression, centred forms, a proved
exact form; "HC4 contraction" when contraction was on) and the contraction records its tree
keeps (0: contraction off or unused). Per scenario: certify seconds (wall and CPU), how many
finite brackets meet the gap target, and ``canav check`` of that certificate in a fresh process
(as ``bench_check`` times it) with the ratio check/certify (wall). Targets: every finite bracket
within the gap target (1e-3) or saying why not; paper-fig3 certify <= 120 s; check/certify <= 1;
peak memory <= 2 GB.

    python benchmarks/bench_certify.py [--no-check] [SCENARIO ...]
"""

from __future__ import annotations

import base64
import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


def _n_contractions(proof) -> int:
    rec = (proof or {}).get("contractions")
    return 0 if not rec else len(base64.b64decode(rec["ids"])) // 4  # int32 ids


def _check_seconds(cert_json: str):
    """``check`` of a certificate in a fresh process (``bench_check``'s worker)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        fh.write(cert_json)
    bench_check = Path(__file__).with_name("bench_check.py")
    out = subprocess.run([sys.executable, str(bench_check), "--worker", "check", fh.name],
                         capture_output=True, text=True, check=True).stdout
    Path(fh.name).unlink()
    r = json.loads(out.strip().splitlines()[-1])
    return r["seconds"], r["ok"], r.get("failed", [])


def main(names, check: bool = True) -> None:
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
              f"{'status':11s} {'contr.':>7s} sound-side source")
        met = finite = 0
        for q, b in data["quantities"].items():
            g = _gap(b)
            finite += math.isfinite(g) and b["status"] != "skipped"
            met += g <= target and b["status"] != "skipped"
            nc = _n_contractions(data["proof"].get(q))
            print(f"  {q:30s} {g:9.2e} {b['boxes']:8d} {b['seconds']:8.2f} {b['status']:11s} "
                  f"{nc:7d} {b.get('source', '')}")
        chk = _check_seconds(cert.to_json()) if check else None
        if chk is not None:
            print(f"  check {chk[0]:.1f} s ({'ok' if chk[1] else 'FAILED ' + str(chk[2][:3])}),"
                  f" check/certify {chk[0] / t_cert:.2f}", flush=True)
        rows.append((name, t_cert, c_cert, met, finite, chk))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("\n== key figures ==")
    for name, t_cert, c_cert, met, finite, chk in rows:
        ratio = "" if chk is None else (f"; check {chk[0]:.1f} s {'ok' if chk[1] else 'FAILED'},"
                                        f" check/certify {chk[0] / t_cert:.2f}")
        print(f"certify {name}: {t_cert:.1f} s wall ({c_cert:.1f} s CPU); {met} of {finite} "
              f"finite brackets within the gap target{ratio}")
    print(f"peak memory {peak_mb:.0f} MB (target <= 2048 MB)")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--no-check"]
    main(args or DEFAULT, check="--no-check" not in sys.argv[1:])
