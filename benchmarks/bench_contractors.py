"""Benchmark of constraint propagation (HC4-revise contraction) in the bound engine (issue 21).

Run from the repository root::

    .venv/bin/python benchmarks/bench_contractors.py [--budget 60] [--repeat 3] [--replay]

The four queries of issue 21, each with and without contraction (``contract=True``): boxes,
seconds (median of ``--repeat`` runs after a first run that compiles the evaluators; wall clock
and this process's CPU time, the machine being shared) and the ratio; first, Q0, the fixed
overhead of a query settled at the root box. The symbolic model is the one of bench_bounds
(R = 10, r_s = 3, d = 4, nu = 10):

1. one robot, target-relative frame ``y = q - x``, ``q`` in ``[-10, 10]^2``, ``x`` in
   ``[0.9, 1.1] x [-0.1, 0.1]``: prove ``||grad_q J||^2 >= 3.9`` on ``{J >= 1}``, i.e. that
   ``{J >= 1, ||grad_q J||^2 <= 3.9}`` is empty (``||grad_q J||^2 = 4 J`` for N = 1; a
   decision query, as dReal's check of the negation);
2. two robots: ``sup J`` over the workspace discs ``||q_i|| <= R`` and the target disc
   ``||x - (1, 0)|| <= 0.5``, relative gap 1e-3 (exact: 784.5, at ``q_0 = q_1 = (-10, 0)``,
   ``x = (1.5, 0)``); then with the tools of rounds 5 and 6 added one by one (``TOOLS``: the
   raised objective cut, the absolute split, the compass witness instead of the SLSQP polish,
   smaller batches; round 6: the pattern witness search along the region's boundary,
   multisection, one contraction round), with the CPU cost per box, the recommended
   configuration and whether issue 21's target (0.05 s after compilation) is met in the run;
3. the same at gap 1.5e-5;
4. bench A of bench_bounds (6-D ``inf ||grad_q J||``, pair active, ``J >= delta``, gap 1e-3),
   target-relative frame with the rotation fixed and centred enclosures, as bench_bounds' best
   variant.

dReal 4 is not installable on this machine (its wheel needs dReal's fork of IBEX built from
source); the dReal column quotes the figures of issue 21, measured on another session's
machine on the same formulas. Ratios against it are indicative only.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from canav_verify.bounds.engine import bound_inf, bound_sup, prove_empty  # noqa: E402
from canav_verify.bounds.frames import reduce_rotation, relative_to_target  # noqa: E402
from canav_verify.bounds.region import Region  # noqa: E402
from canav_verify.bounds.replay import replay  # noqa: E402
from canav_verify.certificates import paper_regions as pr  # noqa: E402
from canav_verify.symbolic.model import build_model  # noqa: E402
from canav_verify.symbolic.spec import ModelSpec  # noqa: E402

DREAL_S = {1: 0.0067, 2: 0.0025, 3: 0.006, 4: None}  # issue 21's figures (4: no answer in 300 s)
ENGINE_BEFORE_S = {1: 0.29, 2: 1.11, 3: 11.7, 4: 5.9}  # issue 21's engine figures
# the tools of rounds 5 and 6 for Q2/Q3, each added to the previous ones (contraction on)
_R5 = {"cut_gap": 0.5, "split": "absolute", "n_starts": 0, "batch": 256}
TOOLS = (("objective cut raised (cut_gap=0.5)", {"cut_gap": 0.5}),
         ("absolute split (all sides metres)", {"cut_gap": 0.5, "split": "absolute"}),
         ("no SLSQP polish (compass witness)", {"cut_gap": 0.5, "split": "absolute",
                                                "n_starts": 0}),
         ("batch 256 (round 5's best)", _R5),
         ("pattern witness search (round 6)", {**_R5, "pattern": True}),
         ("multisection 6 levels, batch 1024", {**_R5, "pattern": True, "batch": 1024,
                                                "split_levels": 6}),
         ("one contraction round", {**_R5, "pattern": True, "batch": 1024,
                                    "split_levels": 6, "contract_rounds": 1}))
RECOMMENDED = TOOLS[-1]  # the configuration this benchmark recommends for Q2/Q3
TARGET_S = 0.05  # issue 21: Q2 in at most 0.05 s after compilation (20x dReal's 0.0025 s)


def model(n):
    return build_model(ModelSpec(n_robots=n, robot_radii=(1,) * n, obstacles=(), R=10, r_s=3,
                                 nu=10, d=4))


def query1():
    m = model(1)
    g2 = m.grad_q_J_norm2_engine
    cons = sp.And(m.J >= 1, g2 <= sp.Rational(39, 10))
    reg = Region((*m.q, *m.x), ([-10.0, -10.0, 0.9, -0.1], [10.0, 10.0, 1.1, 0.1]), cons,
                 name="Q1")
    rel, _ = relative_to_target(reg, g2, m.q, m.x)
    return rel


def query2():
    m = model(2)
    return m.J, pr.region_E(m, target=pr.Target((1.0, 0.0), 0.5))


def query4():
    from bench_bounds import problem_a

    m, region, expanded, components = problem_a()
    rel, rel_forms = relative_to_target(region, [expanded, components], m.q, m.x)
    red, red_forms, _ = reduce_rotation(rel, rel_forms, rel.symbols[:4])
    return region, [expanded, components], red, list(red_forms)


class Seconds(float):
    """Median wall-clock seconds, with the median CPU seconds of this process as ``cpu`` (the
    machine is shared: CPU time is the steadier figure)."""

    cpu: float

    def __str__(self):
        return f"{float(self):.4f} s (cpu {self.cpu:.4f} s)"


def timed(fn, repeat):
    fn()  # compile (evaluators are cached by expression)
    runs = []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        runs.append((time.perf_counter() - t, time.process_time() - c, out))
    med = Seconds(statistics.median(s for s, _, _ in runs))
    med.cpu = statistics.median(c for _, c, _ in runs)
    return med, runs[-1][2]


def row(k, name, with_c, without, s_with, s_without):
    dreal = DREAL_S[k]
    vs = "no answer in 300 s" if dreal is None else \
        f"{dreal:.4f} s (wall {s_with / dreal:.1f}x, cpu {s_with.cpu / dreal:.1f}x dReal)"
    print(f"  Q{k} {name}\n     contraction   : {with_c}  {s_with}\n"
          f"     bisection only: {without}  {s_without}\n"
          f"     speed-up {s_without / s_with:.1f}x (cpu {s_without.cpu / s_with.cpu:.1f}x); "
          f"issue 21's engine {ENGINE_BEFORE_S[k]} s; dReal {vs}")


def describe(b):
    return (f"[{b.lower:.7g}, {b.upper:.7g}] gap {b.relative_gap:.2g} {b.status:9s} "
            f"boxes {b.boxes:>9,d}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=60.0, help="seconds cap per run")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per variant (median)")
    ap.add_argument("--replay", action="store_true", help="also replay the contracted proofs")
    ap.add_argument("--skip", default="", help="comma-separated query numbers to skip")
    args = ap.parse_args(argv)
    skip = {int(s) for s in args.skip.split(",") if s}
    print("== bench_contractors: HC4-revise contraction vs bisection only ==")

    if 0 not in skip:  # fixed overhead: a query settled at the root box
        m1 = model(1)
        reg0 = pr.region_E(m1, target=pr.Target((1.0, 0.0), 0.5))
        for c in (True, False):
            s, b = timed(lambda c=c: bound_sup(m1.q[0], reg0, gap=1e-2, contract=c),
                         max(args.repeat, 5))
            print(f"  Q0 fixed overhead, sup q_0x over E (one robot), gap 1e-2, "
                  f"contract={c}: {describe(b)}  {s}")

    if 1 not in skip:
        reg = query1()
        out = {}
        for c in (True, False):
            s, r = timed(lambda c=c: prove_empty(reg, budget_s=args.budget, contract=c,
                                                 n_samples=0), args.repeat)
            out[c] = (s, r)
        desc = {c: f"empty={out[c][1].empty} boxes {out[c][1].boxes:>7,d}" for c in out}
        row(1, "one robot: ||grad_q J||^2 >= 3.9 on {J >= 1} (prove the negation empty)",
            desc[True], desc[False], out[True][0], out[False][0])
        if args.replay and out[True][1].tree is not None:
            rr = replay(out[True][1].tree, None, reg)
            print(f"     replay of the contracted tree: ok={rr.ok} in {rr.seconds:.2f} s")

    J, reg2 = query2()
    for k, gap in ((2, 1e-3), (3, 1.5e-5)):
        if k in skip:
            continue
        out = {}
        for c in (True, False):
            s, b = timed(lambda c=c, gap=gap: bound_sup(J, reg2, gap=gap, budget_s=args.budget,
                                                        max_boxes=50_000_000, contract=c),
                         args.repeat)
            out[c] = (s, b)
        row(k, f"two robots: sup J, gap {gap:g}", describe(out[True][1]),
            describe(out[False][1]), out[True][0], out[False][0])
        for name, kw in TOOLS:  # each tool added to the previous ones, contraction on
            s, b = timed(lambda kw=kw, gap=gap: bound_sup(J, reg2, gap=gap, budget_s=args.budget,
                                                          max_boxes=50_000_000, contract=True,
                                                          **kw), args.repeat)
            print(f"     + {name:34s}: {describe(b)}  {s}  ({1e6 * s.cpu / max(b.boxes, 1):.1f}"
                  f" us/box cpu; {s.cpu / DREAL_S[k]:.0f}x dReal cpu)")
            if k == 2 and (name, kw) == RECOMMENDED:
                met = "MET" if s.cpu <= TARGET_S and b.status == "converged" else "NOT met"
                print(f"       recommended: {kw}\n       target {TARGET_S} s (20x dReal's "
                      f"quoted {DREAL_S[2]} s) {met} in this run: cpu {s.cpu:.4f} s, wall "
                      f"{float(s):.4f} s ({s.cpu / DREAL_S[2]:.0f}x dReal cpu)")
            if args.replay and k == 2 and kw in (_R5, RECOMMENDED[1]):
                rr = replay(b.proof, J, reg2, b.upper)
                print(f"       replay of this tree: ok={rr.ok} in {rr.seconds:.2f} s")

    if 4 not in skip:
        region, forms, red, red_forms = query4()
        out = {}
        for c in (True, False):
            s, b = timed(lambda c=c: bound_inf(red_forms, red, gap=1e-3, budget_s=args.budget,
                                               max_boxes=10**9, max_open=4_000_000,
                                               centered=True, split="smear", contract=c),
                         max(1, args.repeat - 2))
            out[c] = (s, b)
        row(4, "bench A: 6-D inf ||grad_q J||, gap 1e-3 (rotation fixed, centred)",
            describe(out[True][1]), describe(out[False][1]), out[True][0], out[False][0])
        # round 6's tools that apply here (multisection does not: it cuts the widest side
        # where bench A needs the smear rule, measured 3.4 M boxes without converging)
        kw = {"pattern": True, "contract_rounds": 1}
        s, b = timed(lambda: bound_inf(red_forms, red, gap=1e-3, budget_s=args.budget,
                                       max_boxes=10**9, max_open=4_000_000, centered=True,
                                       split="smear", contract=True, **kw),
                     max(1, args.repeat - 2))
        print(f"     + {kw}: {describe(b)}  {s}")


if __name__ == "__main__":
    main()
