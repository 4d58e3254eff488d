"""Benchmark of the sound bound engine: branch and bound, proof trees and their arb replay.

Run from the repository root::

    .venv/bin/python benchmarks/bench_bounds.py [--budget 10] [--no-replay]

Problems (all from the symbolic model, centred frame):

A. the brief's 6-dimensional problem: inf ||grad_q J|| for N = 2 robots, no obstacles, R = 10,
   r_s = 3, d = 4, nu = 10, delta = 1/2, over {||q_i|| <= R - r_i, ||q_0 - q_1|| <= d - delta
   (the pair term active, D(q) != {}), J >= delta, ||x - (1, 0)|| <= 0.1}, target relative gap
   1e-3 within the time budget. The objective is the model's expanded norm (unit-vector dot
   products) intersected with the component form. Side by side: first-order enclosures in
   (q, x); mean-value enclosures with Lagrangian relaxation and the smear split rule
   (``centered=True``) in (q, x), in the target-relative frame y = q - x, and with the rotation
   about the target fixed (``bounds.frames``: a relaxation whose sound side is a sound side of
   the original problem; the witness side comes from the original region).
B. a converging reference: one robot, target fixed at (4, 0), inf ||grad_q J|| = 2 |n - r_s|
   over {J >= delta} in the workspace; known answer 2 sqrt(delta); gaps 1e-2 .. 1e-4.
C. enclosure throughput of the compiled evaluators (boxes per second).
D. paper-fig3's ``sup beta' ||grad_x J|| ||x||`` over F3 (Lemma 6, eq 49; 6-D): the centred
   contracted run against the same with ``taylor=True`` (second-order Taylor bound of ``log f``
   and the monotonicity test, ``bounds.taylor``), at equal box budgets, gap 1e-3; CPU seconds,
   and the checker's replay of the coarsened ``taylor`` tree (its own tests, ``checker.taylor``).

Every figure is measured in this run; peak memory is the process's peak resident set size.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from canav_verify.bounds import _compile  # noqa: E402
from canav_verify.bounds.coarsen import coarsen  # noqa: E402
from canav_verify.bounds.engine import bound_inf, bound_sup  # noqa: E402
from canav_verify.bounds.frames import reduce_rotation, relative_to_target  # noqa: E402
from canav_verify.bounds.options import SearchOptions  # noqa: E402
from canav_verify.bounds.region import Region  # noqa: E402
from canav_verify.bounds.replay import replay  # noqa: E402
from canav_verify.certificates import paper_regions as pr  # noqa: E402
from canav_verify.certificates.quantities import paper_quantities  # noqa: E402
from canav_verify.checker.leaf_replay import replay_tree  # noqa: E402
from canav_verify.checker.tree_reader import read_tree  # noqa: E402
from canav_verify.pipeline import prepare  # noqa: E402
from canav_verify.scenarios import load_scenario  # noqa: E402
from canav_verify.symbolic.model import build_model  # noqa: E402
from canav_verify.symbolic.spec import ModelSpec, exact  # noqa: E402


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def problem_a():
    R, r_s, d, nu, delta = 10, 3, 4, 10, sp.Rational(1, 2)
    m = build_model(ModelSpec(n_robots=2, robot_radii=(1, 1), obstacles=(), R=R, r_s=r_s, nu=nu,
                              d=d))
    q = m.q
    in_ws = [b >= 0 for (i, j), b in m.beta_terms.items() if j == m.spec.boundary_index]
    pair = sp.sqrt((q[0] - q[2]) ** 2 + (q[1] - q[3]) ** 2) <= d - delta
    region = pr._region(m, pr.Target((1.0, 0.0), 0.1), sp.And(*in_ws, pair, m.J >= delta),
                        "A: N=2, pair active, J >= delta", "")
    expanded = sp.sqrt(m.grad_q_J_norm2_engine)
    components = sp.sqrt(sp.Add(*(g**2 for g in m.grad_q_J_engine)))
    return m, region, expanded, components


def problem_b(delta=sp.Rational(1, 2)):
    m = build_model(ModelSpec(n_robots=1, robot_radii=(1,), obstacles=(), R=20, r_s=3, nu=10,
                              d=4))
    fix = {m.x[0]: 4, m.x[1]: 0}
    f = sp.sqrt(m.grad_q_J_norm2_engine).xreplace(fix)
    cons = sp.And(pr.cond_E(m), m.J.xreplace(fix) >= delta)
    return f, Region(m.q, ([-20.0, -20.0], [20.0, 20.0]), cons, name="B: one robot")


def fmt_bracket(b) -> str:
    return (f"[{b.lower:.6g}, {b.upper:.6g}] rel.gap {b.relative_gap:.3g} status {b.status:9s} "
            f"boxes {b.boxes:>9,d} in {b.seconds:6.2f} s ({b.boxes / max(b.seconds, 1e-9):,.0f}"
            f" boxes/s)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=10.0, help="seconds per run of problem A")
    ap.add_argument("--no-replay", action="store_true", help="skip the replay of problem A")
    ap.add_argument("--taylor-boxes", type=int, default=200_000,
                    help="box budget of each run of problem D (0: skip it)")
    args = ap.parse_args(argv)

    print("== A. inf ||grad_q J||, N = 2, 6 dimensions, target gap 1e-3 ==")
    m, region, expanded, components = problem_a()
    forms = [expanded, components]
    t = time.perf_counter()
    rel, rel_forms = relative_to_target(region, forms, m.q, m.x)
    red, red_forms, dropped = reduce_rotation(rel, rel_forms, rel.symbols[:4])
    t_reduce = time.perf_counter() - t
    print(f"  frames: y = q - x, then the rotation about the target fixed (invariance proved "
          f"symbolically, {len(dropped)} non-invariant conjuncts relaxed) in {t_reduce:.2f} s")
    variants = [("(q, x) first order", region, forms, dict(split="scaled")),
                ("(q, x) centred", region, forms, dict(centered=True, split="smear")),
                ("(y, x) centred", rel, list(rel_forms), dict(centered=True, split="smear")),
                ("rotation fixed, centred", red, list(red_forms),
                 dict(centered=True, split="smear"))]
    runs = []
    for name, reg, fs, kw in variants:
        b = bound_inf(fs, reg, gap=1e-3, budget_s=args.budget, max_boxes=10**9,
                      max_open=4_000_000, seed=0, **kw)
        print(f"  {name:24s} {fmt_bracket(b)}  peak RSS {peak_mb():.0f} MB")
        runs.append((name, reg, fs, b))
    # the sound side may come from any variant (each is a lower bound of the same infimum);
    # the witness side only from a run over the original region
    name, reg, fs, best = max(runs, key=lambda r: r[3].lower)
    witness = min(r[3].upper for r in runs[:1])
    gap = (witness - best.lower) / max(abs(witness), 1e-300)
    met = gap <= 1e-3 and best.seconds <= args.budget
    print(f"  target gap 1e-3 in {args.budget:g} s {'met' if met else 'NOT met'}: "
          f"[{best.lower:.6g}, {witness:.6g}], gap {gap:.2g}, sound side from '{name}' in "
          f"{best.seconds:.2f} s + {t_reduce:.2f} s of symbolic reduction, {best.boxes:,d} "
          f"boxes; witness side from the original region")
    if not args.no_replay:
        r = replay(best.proof, fs, reg, best.lower)
        print(f"  replay (arb) of '{name}': ok={r.ok} leaves {r.n_leaves:,d} in {r.seconds:.1f} s "
              f"({r.n_leaves / r.seconds:,.0f} leaves/s; engine/replay speed ratio "
              f"{(best.proof.n_leaves / best.seconds) / (r.n_leaves / r.seconds):.1f}x), "
              f"refined {r.n_refined}")

    print("\n== B. one robot, target fixed: inf ||grad_q J|| = 2 sqrt(delta) = "
          f"{2 * math.sqrt(0.5):.9f} ==")
    f, reg_b = problem_b()
    prev = None
    for gap in (1e-2, 1e-3, 1e-4):
        bb = bound_inf(f, reg_b, gap=gap, budget_s=60, max_boxes=10**8, seed=0)
        contains = bb.lower <= 2 * math.sqrt(0.5) <= bb.upper
        ratio = "" if prev is None else f" ({bb.boxes / prev:.1f}x the boxes of the 10x gap)"
        print(f"  gap {gap:g}: {fmt_bracket(bb)} contains the answer: {contains}{ratio}")
        prev = bb.boxes
        if gap == 1e-4:
            bc = bound_inf(f, reg_b, gap=gap, budget_s=60, max_boxes=10**8, seed=0,
                           centered=True, split="smear")
            print(f"  gap {gap:g}, centred: {fmt_bracket(bc)} contains the answer: "
                  f"{bc.lower <= 2 * math.sqrt(0.5) <= bc.upper} (first-order / centred boxes "
                  f"{bb.boxes / bc.boxes:.0f}x)")
        if gap == 1e-3:
            t = time.perf_counter()
            r = replay(bb.proof, f, reg_b, bb.lower)
            print(f"    replay: ok={r.ok} {r.n_leaves:,d} leaves in {time.perf_counter() - t:.2f} s"
                  f" ({r.n_leaves / r.seconds:,.0f} leaves/s)")

    print("\n== C. enclosure throughput (6-D boxes of width 0.01, problem A) ==")
    E1 = _compile.enclosure_evaluator(region.symbols, [expanded])
    E2 = _compile.enclosure_evaluator(region.symbols, [expanded, components])
    EJ = _compile.enclosure_evaluator(region.symbols, [m.J])
    rng = np.random.default_rng(0)
    for n in (1024, 16384):
        lo = rng.uniform(region.lo, region.hi - 0.01, size=(n, 6))
        hi = lo + 0.01
        row = []
        for label, fn in (("J", EJ), ("||grad J|| expanded", E1),
                          ("||grad J|| both forms", E2), ("constraint truth", region.classify)):
            fn(lo, hi)
            t = time.perf_counter()
            for _ in range(3):
                fn(lo, hi)
            dt = (time.perf_counter() - t) / 3
            row.append(f"{label} {n / dt:,.0f}/s")
        print(f"  batch {n:>6,d}: " + "; ".join(row))
    if args.taylor_boxes:
        problem_d(args.taylor_boxes)
    print(f"\npeak RSS of the whole run: {peak_mb():.0f} MB")


def problem_d(max_boxes: int):
    """paper-fig3's sup beta' ||grad_x J|| ||x||: centred contracted runs with and without the
    Taylor bound and monotonicity test, and the checker's replay of the Taylor tree."""
    print(f"\n== D. paper-fig3 sup beta' ||grad_x J|| ||x|| (eq 49), {max_boxes:,d} boxes, "
          "gap 1e-3 ==")
    ws = load_scenario("paper-fig3")
    c = ws.certification
    (spec,) = [q for q in paper_quantities(prepare(ws), delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if q.name == "sup_beta_grad_x_J_norm_x"]
    opts = SearchOptions(budget_s=1800, max_boxes=max_boxes, gap=1e-3, seed=c.seed,
                         split="absolute", centered=True, contract=True)
    for label, o in (("centred+contracted", opts),
                     ("+taylor (batch 4096)", opts.replace(taylor=True, batch=4096))):
        t = time.process_time()
        b = bound_sup(spec.expr, spec.region, options=o)
        print(f"  {label:22s} {fmt_bracket(b)}; CPU {time.process_time() - t:.1f} s")
    tree = coarsen(b.proof, spec.region, spec.expr, b.upper)
    t = time.process_time()
    r = replay_tree(read_tree(json.loads(json.dumps(tree.to_dict()))), [spec.expr],
                    spec.region, b.upper)
    print(f"  checker replay of the taylor tree: ok={r.ok} {r.n_leaves:,d} leaves and "
          f"{r.n_contractions:,d} contraction records in {time.process_time() - t:.1f} s CPU "
          f"(fast path {r.n_fast:,d}, refined {r.n_refined})")


if __name__ == "__main__":
    main()
