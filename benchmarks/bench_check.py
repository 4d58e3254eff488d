"""Benchmark: `canav check` against `canav certify`, per committed certificate (issues 16, 20).

    python benchmarks/bench_check.py [--only NAME ...] [--fresh] [--skip-arb] [--false-claim NAME]

Per certificate: the certify seconds (``--fresh``: a fresh ``certify`` of the certificate's own
workspace in this run, whose certificate is then the one checked; else the timings the
certificate records), the check seconds on the fast path (directed rounding first, arb for the
rest) and on the arb path (``CANAV_CHECKER_ARITH=arb``), and the ratios check/certify (target
<= 1, issue 16 item 5). Every certify and every check runs in its own fresh Python process
(as ``canav certify`` and ``canav check`` do: cold SymPy caches, imports done before the clock
starts), one after the other. Then issue 20's false-claim case: the certificate with a stronger
but false ``sup_J`` claim (the sound side moved to just above the witness side), its check
time against the untouched one (target <= 2x) and that it is rejected.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from canav_verify.certificates.certify import certify
from canav_verify.checker import check_certificate, fpu_mode
from canav_verify.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1] / "certificates"
MARK = "== key figures =="


def _worker(args) -> None:
    """In a fresh process: time one certify (``certify WS_JSON OUT``) or one check
    (``check CERT_JSON``), print ``{"seconds": ..., "ok": ...}`` (a check also gives each
    sound side's seconds and message: ``"items": {name: [seconds, message]}``)."""
    what, path = args[0], args[1]
    data = json.loads(Path(path).read_text())
    if what == "certify":
        ws = Workspace.from_dict(data["workspace"])
        t = time.perf_counter()
        cert = certify(ws)
        dt = time.perf_counter() - t
        Path(args[2]).write_text(cert.to_json())
        print(json.dumps({"seconds": dt, "ok": True}))
        return
    t = time.perf_counter()
    rep = check_certificate(data)
    dt = time.perf_counter() - t
    items = {i.name: [i.seconds, i.message] for i in rep.items if i.name.endswith(":sound-side")}
    print(json.dumps({"seconds": dt, "ok": rep.ok, "failed": [i.name for i in rep.failures],
                      "items": items}))


def _spawn(args, arith: str = "auto") -> dict:
    env = dict(os.environ, CANAV_CHECKER_ARITH=arith)
    out = subprocess.run([sys.executable, __file__, "--worker", *args], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _check(path, arith: str):
    r = _spawn(["check", str(path)], arith)
    return r["seconds"], r


def _certified(name: str, fresh: bool, tmp: Path):
    path = ROOT / name / "certificate.json"
    if not fresh:
        data = json.loads(path.read_text())
        return path, float(data["provenance"]["timings_s"]["total"]), "recorded"
    out = tmp / f"{name}.json"
    r = _spawn(["certify", str(path), str(out)])
    return out, r["seconds"], "fresh"


def _false_claim(data):
    """The certificate with sup_J's sound side just above its witness side (stronger)."""
    bad = copy.deepcopy(data)
    b = bad["quantities"]["sup_J"]
    lo, hi = float(b["lower"]), float(b["upper"])
    b["upper"] = lo + 1e-6 * (hi - lo)
    return bad, b["upper"], hi


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        _worker(argv[1:])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--fresh", action="store_true", help="certify afresh in this run")
    ap.add_argument("--skip-arb", action="store_true", help="skip the arb-only path")
    ap.add_argument("--false-claim", default="paper-fig2")
    args = ap.parse_args(argv)
    names = args.only if args.only is not None else sorted(p.name for p in ROOT.iterdir()
                                                           if (p / "certificate.json").exists())
    print(f"fast arithmetic: {'on' if fpu_mode.available() else 'off: ' + fpu_mode.reason()}")
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_check_"))
    for name in names:
        path, cert_s, how = _certified(name, args.fresh, tmp)
        fast_s, rep = _check(path, "auto")
        arb_s, rep_arb = (None, None) if args.skip_arb else _check(path, "arb")
        rows.append((name, cert_s, how, fast_s, rep["ok"], arb_s,
                     None if rep_arb is None else rep_arb["ok"]))
        print(f"{name}: certify {cert_s:.1f} s ({how}), check fast {fast_s:.1f} s "
              f"({'ok' if rep['ok'] else 'FAILED ' + str(rep['failed'][:3])})" + (
                  "" if arb_s is None else f", check arb {arb_s:.1f} s "
                  f"({'ok' if rep_arb['ok'] else 'FAILED'})"), flush=True)
    false_line = ""
    if args.false_claim:
        path = ROOT / args.false_claim / "certificate.json"
        bad, claim, was = _false_claim(json.loads(path.read_text()))
        bad_path = tmp / "false-claim.json"
        bad_path.write_text(json.dumps(bad))
        good_s, _ = _check(path, "auto")
        bad_s, rep = _check(bad_path, "auto")
        false_line = (f"false sup_J claim on {args.false_claim} ({claim:.6g} < proved {was:.6g}): "
                      f"{'rejected' if not rep['ok'] else 'ACCEPTED'} "
                      f"({', '.join(rep['failed'][:3])}) in {bad_s:.1f} s vs {good_s:.1f} s "
                      f"untouched, ratio {bad_s / good_s:.2f} (target <= 2)")
    print(MARK)
    print("| certificate | certify s | check s (fast) | ratio | check s (arb) | ratio |")
    print("|---|---|---|---|---|---|")
    for name, cs, how, fs, ok, a_s, a_ok in rows:
        arb = "-" if a_s is None else f"{a_s:.1f}{'' if a_ok else ' FAILED'}"
        ar = "-" if a_s is None else f"{a_s / cs:.2f}"
        print(f"| {name} | {cs:.1f} ({how}) | {fs:.1f}{'' if ok else ' FAILED'} | "
              f"{fs / cs:.2f} | {arb} | {ar} |")
    if false_line:
        print(false_line)


if __name__ == "__main__":
    main()
