"""Benchmark: 1000 runs of paper-fig3 with its default law, and the kappa scan of paper-fig2.

    python benchmarks/bench_simulate.py [--runs 1000] [--sample 2] [--scan-starts 200]

1. The vectorized fixed-step RK4 on ``--runs`` runs of paper-fig3 from mixed starts with the
   scenario's ``[simulation]`` law (footnote 3's gain schedule with the certified mu, capped at
   2 m/s) to its final time (target: <= 60 s); the outcomes (J < delta at the end, collisions,
   integration failures); the adaptive integrator (``solve_ivp`` run by run) on a sample of the
   same runs, extrapolated, and the ratio.
2. The navigation cross-check's kappa scan of paper-fig2 (static target, 5 kappas x
   ``--scan-starts`` mixed starts through F', the psi law; target: <= 60 s), with the
   empirical threshold (largest kappa with a run ending at a spurious local minimum).
3. The moving-target check of the committed certificates of ref-one-robot-certified-moving and
   paper-fig2-moving (``--moving-runs`` mixed starts each, the file's t_final, the certified psi
   gain and a hundred times less): samples tested, the largest violation of d psi/dt < 0 and the
   integrator's share, the time outside J < delta at both gains.

    python benchmarks/bench_simulate.py [--runs 1000] [--sample 2] [--scan-starts 200]
                                        [--moving-runs 20]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from canav_verify.scenarios import load_scenario
from canav_verify.simulate import build_system, monte_carlo
from canav_verify.simulate.movingcheck import moving_check
from canav_verify.simulate.navcheck import navigation_check

KAPPAS = (0.5, 1.0, 2.0, 4.0, 8.0)
ROOT = Path(__file__).resolve().parents[1]
MOVING = ("ref-one-robot-certified-moving", "paper-fig2-moving")


def _fig3(args):
    t0 = time.perf_counter()
    system = build_system(load_scenario("paper-fig3"))
    t_build = time.perf_counter() - t0
    res = monte_carlo(system, runs=args.runs, starts="mixed", seed=args.seed, store=False)
    s = res.summary()
    opts = res.settings["options"]
    print(f"paper-fig3: {opts['law']['label']}; t_final = {opts['t_final']:g} s, dt = "
          f"{opts['dt']:g} s; model + evaluators built in {t_build:.2f} s")
    print(f"vectorized RK4, {args.runs} runs (mixed starts): {res.seconds:8.2f} s "
          f"({1e3 * res.seconds / args.runs:.1f} ms/run; target <= 60 s)")
    print(f"  J < delta at the end {s['ended_in_J_below_delta']} / {args.runs}, collisions "
          f"{s['collisions']}, integration failed {s['integration_failed']}, stuck {s['stuck']}")
    ad = monte_carlo(system, runs=args.sample, starts="mixed", seed=args.seed, store=False,
                     integrator="adaptive")
    extrap = ad.seconds / args.sample * args.runs
    print(f"solve_ivp one by one, {args.sample} runs: {ad.seconds:8.2f} s; extrapolated to "
          f"{args.runs}: {extrap:.1f} s; ratio solve_ivp / vectorized RK4: "
          f"{extrap / res.seconds:.1f}x")
    return res.seconds


def _scan(args):
    ws = load_scenario("paper-fig2")
    cert = {"workspace": ws.to_dict(), "conditions": {"navigation": {
        "verdict": "inconclusive", "kappa": KAPPAS[-1],
        "delta": ws.certification.delta}}}
    t0 = time.perf_counter()
    nc = navigation_check(ws, cert, runs=args.scan_starts, seed=args.seed, starts="mixed",
                          kappa_scan=KAPPAS)
    dt = time.perf_counter() - t0
    print(f"paper-fig2 kappa scan, {len(KAPPAS)} kappas x {args.scan_starts} starts: "
          f"{dt:8.2f} s (target <= 60 s)")
    for p in nc.scan:
        print(f"  kappa {p.kappa:<5g} spurious local minima {p.local_minima:>4} / {p.runs}, "
              f"J < delta {p.reached}")
    print(f"  empirical threshold: {nc.empirical_threshold}")
    return dt


def _moving(args):
    total = 0.0
    for name in MOVING:
        cert = json.loads((ROOT / "certificates" / name / "certificate.json").read_text())
        t0 = time.perf_counter()
        mc = moving_check(load_scenario(name), cert, runs=args.moving_runs, seed=args.seed)
        dt = time.perf_counter() - t0
        total += dt
        d, a, b = mc.decrease, mc.tracking, mc.tracking_slower
        print(f"{name}: {mc.runs} runs, law {mc.law} at log10 mu = {mc.log10_mu:.4g} "
              f"({'certified' if mc.certified_gain else 'not certified'}), {dt:.1f} s")
        print(f"  {d.samples} samples in F3 (target in region), max d psi/dt {d.max_psi_dot:.3g}"
              f" 1/s; violation {d.violation:.3g} <= integrator share "
              f"{d.max_integrator_share:.3g} 1/s (local error {d.max_local_error:.3g} m); "
              f"contradictions {d.contradictions}")
        print(f"  time outside J < delta: mean {a.mean:.1f} s at mu, {b.mean:.1f} s at mu/100 "
              f"(t_final {mc.t_final:g} s)")
    return total


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--sample", type=int, default=2)
    ap.add_argument("--scan-starts", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--moving-runs", type=int, default=20)
    args = ap.parse_args(argv)
    t_mc = _fig3(args)
    t_scan = _scan(args)
    t_mov = _moving(args)
    print("== key figures ==")
    print(f"paper-fig3 {args.runs} runs, default law: {t_mc:.1f} s (target <= 60 s)")
    print(f"paper-fig2 kappa scan {len(KAPPAS)} x {args.scan_starts}: {t_scan:.1f} s "
          "(target <= 60 s)")
    print(f"moving-target checks {len(MOVING)} x {args.moving_runs} runs: {t_mov:.1f} s")


if __name__ == "__main__":
    main()
