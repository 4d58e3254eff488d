"""Benchmark: ``certify`` end to end, bracket by bracket, with HC4 contraction on and off (issues
16, 21).

Per quantity and per setting (``on``: certify's run list, :data:`ENGINE_OPTIONS`; ``off``: the
same runs without ``contracted``): relative gap, boxes, seconds, status (which budget bound),
the contraction records its tree keeps, and from ``canav check`` of that certificate (in a fresh
process, as ``bench_check`` times it) the seconds of its sound side and how its records were
re-proved: by the checker's directed-rounding HC4 (records, seconds) or its scalar arb HC4. Per
scenario: certify seconds (wall and CPU), how many finite brackets meet the gap target, check
seconds and the ratio check/certify (wall). Targets: every finite bracket within the gap target
(1e-3) or saying why not; paper-fig3 certify <= 120 s; check/certify <= 1; peak memory <= 2 GB.

    python benchmarks/bench_certify.py [--no-check] [--bundled] [--only on|off]
        [--before] [SCENARIO ...]

``--bundled``: the committed certificates' budgets (:mod:`canav_verify.certificates.bundled`)
instead of each scenario's own; ``--only``: one setting; ``--before``: the settings ``before``
(the run lists and box factors of main before this round, :data:`BEFORE`) and ``on`` side by
side, in one run. The ``runs`` column is the sound side's run (``c`` centred, ``k`` contracted,
``s`` smear, ``u`` cut, ``p`` pattern, ``L`` log transform, ``v`` vertex, ``r`` rotation-reduced,
``d`` seeded, ``o`` original).
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import re
import resource
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from canav_verify.bounds import engine, seeds
from canav_verify.bounds.bracket import float_from_json
from canav_verify.certificates.bundled import BUDGET_OVERRIDES, BUNDLED_BUDGET
from canav_verify.certificates.certify import certify
from canav_verify.certificates.quantities import ENGINE_BOXES, ENGINE_OPTIONS
from canav_verify.scenarios import load_scenario

DEFAULT = ["ref-one-robot-certified", "paper-fig2", "ref-one-robot-empty",
           "ref-two-robots-one-obstacle", "ref-three-robots", "paper-fig3",
           "paper-fig4"]  # eq 51 (issue 17): ~7 min at the default budgets
_HC4 = re.compile(r"(\d+) contractions \((\d+) by the directed HC4 in ([\d.]+) s, (\d+) by "
                  r"the arb HC4 in ([\d.]+) s\)")


BEFORE = {"options": {"sup_beta": ("centered+smear+log",),
                      "sup_grad_beta_over_beta": ("centered+contracted+smear+vertex",)},
          "boxes": {"sup_grad_beta_over_beta": None},
          "patches": ((engine, "discs_of", lambda constraint, symbols: ()),
                      (seeds, "_corners", lambda g: []))}
"""main 14b1131's run lists, box factors (None: the default 1) and code of the quantities this
round changed (issues 16, 21): sup_grad_beta_over_beta's vertex bound without the wall's disc cut
(``bounds.disc_clip``) at 1x boxes, the seeds without the corner layouts, sup_beta without the
rotation-reduced run."""
_LETTERS = {"centered": "c", "contracted": "k", "smear": "s", "cut": "u", "pattern": "p",
            "log": "L", "vertex": "v", "original": "o", "rotation": "r", "seeded": "d",
            "taylor": "t"}


def _runs_of(b) -> str:
    kinds = b["method"].partition("(")[2].partition(";")[0].rstrip(")")
    return "".join(_LETTERS.get(f, "?") for f in kinds.split("+")) if kinds else "o"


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


def _check(cert_json: str):
    """``check`` of a certificate in a fresh process (``bench_check``'s worker)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        fh.write(cert_json)
    bench_check = Path(__file__).with_name("bench_check.py")
    out = subprocess.run([sys.executable, str(bench_check), "--worker", "check", fh.name],
                         capture_output=True, text=True, check=True).stdout
    Path(fh.name).unlink()
    return json.loads(out.strip().splitlines()[-1])


@contextmanager
def _setting(setting: str):
    """certify's run list as it is (``on``), with every ``contracted`` flag dropped (``off``),
    or as before this round (``before``: :data:`BEFORE`)."""
    saved, boxes = dict(ENGINE_OPTIONS), dict(ENGINE_BOXES)
    undo = []
    if setting == "before":
        for module, attr, value in BEFORE["patches"]:
            undo.append((module, attr, getattr(module, attr)))
            setattr(module, attr, value)
        ENGINE_OPTIONS.update(BEFORE["options"])
        for name, factor in BEFORE["boxes"].items():
            ENGINE_BOXES.pop(name, None)
            if factor is not None:
                ENGINE_BOXES[name] = factor
    if setting == "off":
        for name, runs in saved.items():
            kinds = ["+".join(f for f in r.split("+") if f != "contracted") or "original"
                     for r in runs]
            ENGINE_OPTIONS[name] = tuple(dict.fromkeys(kinds))
    try:
        yield
    finally:
        for module, attr, value in undo:
            setattr(module, attr, value)
        ENGINE_OPTIONS.clear()
        ENGINE_OPTIONS.update(saved)
        ENGINE_BOXES.clear()
        ENGINE_BOXES.update(boxes)


def _run(name: str, setting: str, bundled: bool, check: bool) -> dict:
    ws = load_scenario(name)
    budget = {**BUNDLED_BUDGET, **BUDGET_OVERRIDES.get(name, {})} if bundled else {}
    with _setting(setting):
        t0, c0 = time.perf_counter(), time.process_time()
        cert = certify(ws, **budget)
        t, c = time.perf_counter() - t0, time.process_time() - c0
    data = json.loads(cert.to_json())
    return {"t": t, "cpu": c, "data": data, "warnings": cert.warnings, "verdict": cert.verdict,
            "mb": len(cert.to_json()) / 1e6, "check": _check(cert.to_json()) if check else None}


def _cells(r, q):
    b = r["data"]["quantities"][q]
    item = (r["check"] or {}).get("items", {}).get(f"{q}:sound-side")
    m = _HC4.search(item[1]) if item else None
    hc4 = f"{m[2]}/{float(m[3]):.2f}/{m[4]}/{float(m[5]):.2f}" if m else "-"
    chk = f"{item[0]:.2f}" if item else "-"
    return (f"{_gap(b):9.2e} {b['boxes']:8d} {b['seconds']:7.2f} {b['status']:10s} "
            f"{_runs_of(b):>4s} "
            f"{_n_contractions(r['data']['proof'].get(q)):7d} {chk:>6s} {hc4:>18s}")


def main(names, *, check: bool = True, bundled: bool = False, only=None,
         before: bool = False) -> None:
    settings = ["before", "on"] if before else [s for s in ("on", "off") if only in (None, s)]
    rows = []
    for name in names:
        res = {s: _run(name, s, bundled, check) for s in settings}
        first = res[settings[0]]
        target = first["data"]["provenance"]["budgets"]["gap"]
        print(f"\n{name} (max_boxes {first['data']['provenance']['budgets']['max_boxes']}): "
              + "; ".join(f"[{s}]: {r['verdict']}, certify {r['t']:.1f} s wall, "
                          f"{r['cpu']:.1f} s CPU, {r['mb']:.1f} MB" for s, r in res.items()))
        for s, r in res.items():
            for w in r["warnings"]:
                print(f"  [{s}] {w}")
        head = (f"{'gap':>9s} {'boxes':>8s} {'s':>7s} {'status':10s} {'runs':>4s} "
                f"{'records':>7s} "
                f"{'chk s':>6s} {'dir n/s/arb n/s':>18s}")
        print(f"  {'quantity':28s} " + " | ".join(f"[{s}] {head}" for s in res))
        for q in first["data"]["quantities"]:
            print(f"  {q:28s} " + " | ".join(f"[{s}] {_cells(r, q)}" for s, r in res.items()))
        for s, r in res.items():
            qs = r["data"]["quantities"].values()
            met = sum(_gap(b) <= target and b["status"] != "skipped" for b in qs)
            finite = sum(math.isfinite(_gap(b)) and b["status"] != "skipped" for b in qs)
            rows.append((name, s, r["t"], r["cpu"], met, finite, r["check"]))
            if r["check"] is not None:
                ck = r["check"]
                print(f"  [{s}] check {ck['seconds']:.1f} s "
                      f"({'ok' if ck['ok'] else 'FAILED ' + str(ck['failed'][:3])}), "
                      f"check/certify {ck['seconds'] / r['t']:.2f}", flush=True)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("\n== key figures ==")
    for name, s, t, c, met, finite, ck in rows:
        ratio = "" if ck is None else (f"; check {ck['seconds']:.1f} s "
                                       f"{'ok' if ck['ok'] else 'FAILED'}, check/certify "
                                       f"{ck['seconds'] / t:.2f}")
        print(f"certify {name} [{s}]: {t:.1f} s wall ({c:.1f} s CPU); {met} of "
              f"{finite} finite brackets within the gap target{ratio}")
    print(f"peak memory {peak_mb:.0f} MB (target <= 2048 MB)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--bundled", action="store_true", help="the committed certificates' budgets")
    ap.add_argument("--only", choices=("on", "off"), default=None)
    ap.add_argument("--before", action="store_true",
                    help="main's run lists before this round and today's, side by side")
    a = ap.parse_args()
    main(a.names or DEFAULT, check=not a.no_check, bundled=a.bundled, only=a.only,
         before=a.before)
