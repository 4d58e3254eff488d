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
"""

from __future__ import annotations

import argparse
import time

from canav_verify.scenarios import load_scenario
from canav_verify.simulate import build_system, monte_carlo
from canav_verify.simulate.navcheck import navigation_check

KAPPAS = (0.5, 1.0, 2.0, 4.0, 8.0)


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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--sample", type=int, default=2)
    ap.add_argument("--scan-starts", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t_mc = _fig3(args)
    t_scan = _scan(args)
    print("== key figures ==")
    print(f"paper-fig3 {args.runs} runs, default law: {t_mc:.1f} s (target <= 60 s)")
    print(f"paper-fig2 kappa scan {len(KAPPAS)} x {args.scan_starts}: {t_scan:.1f} s "
          "(target <= 60 s)")


if __name__ == "__main__":
    main()
