"""Benchmark: interval enclosure throughput of the communication-noise f (eq 51).

``f(q) = alpha (||q - x|| - r_s)^2 + sigma^2(SNR(q))`` with paper-fig4's channel (path loss,
three obstacles that attenuate, 8 bits), from ``comm_noise.sigma2_sympy``. Prints boxes/s of the
interval evaluator on 10,000 and 100,000 random small boxes in the workspace (target >= 1e5
boxes/s), and the ratio to the packet-dropping per-robot term ``(||q - x|| - r_s)^2`` (eq 14) on
the same boxes; then the same for the whole J of the bundled models (N = 2: paper-fig4 against
paper-fig3), the primitives exp/log/erfc alone, and the arb evaluator's cost per box of f.

Run: ``python benchmarks/bench_noise.py``
"""

from __future__ import annotations

import time

import numpy as np
import sympy as sp

from canav_verify.channel.comm_noise import sigma2_sympy
from canav_verify.intervals import Interval, arb_lambdify, box_to_arb, interval_lambdify
from canav_verify.intervals.elementary import erfc, exp, log
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario


def best_of(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def random_boxes(rng, n, dim, *, half=45.0, width=0.5):
    lo = rng.uniform(-half, half, size=(dim, n))
    w = rng.uniform(0.0, width, size=(dim, n))
    return [Interval(a, a + b) for a, b in zip(lo, w, strict=True)]


def f_expressions(ws):
    qx, qy, xx, xy = syms = sp.symbols("q0x q0y xx xy", real=True)
    a = sp.Rational(repr(ws.sensing.alpha))
    r_s = sp.Rational(repr(ws.sensing.r_s))
    track = (sp.sqrt((qx - xx) ** 2 + (qy - xy) ** 2) - r_s) ** 2
    return syms, a * track + sigma2_sympy(ws, qx, qy), track


def main():
    ws = load_scenario("paper-fig4")
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    syms, f, track = f_expressions(ws)
    f_noise = interval_lambdify(syms, [f])
    f_pd = interval_lambdify(syms, [track])
    print(f"build + compile f: {time.perf_counter() - t0:.2f} s")
    print("f of eq 51 (paper-fig4 channel) vs the packet-dropping term (||q - x|| - r_s)^2")
    print(f"{'boxes':>9} {'noise s':>9} {'boxes/s':>10} {'packet s':>9} {'boxes/s':>10} "
          f"{'ratio':>6}")
    for n, repeat in ((10_000, 10), (100_000, 3)):
        boxes = random_boxes(rng, n, 4)
        t_n = best_of(lambda b=boxes: f_noise(*b), repeat)
        t_p = best_of(lambda b=boxes: f_pd(*b), repeat)
        print(f"{n:>9} {t_n:>9.4f} {n / t_n:>10.3g} {t_p:>9.4f} {n / t_p:>10.3g} "
              f"{t_n / t_p:>6.1f}")
    print("target: >= 1e5 boxes/s for f")

    t0 = time.perf_counter()
    pn, pp = prepare(ws), prepare(load_scenario("paper-fig3"))
    jn = interval_lambdify(pn.model.symbols, [pn.model.J])
    jp = interval_lambdify(pp.model.symbols, [pp.model.J])
    print(f"whole J, N = 2 (model build + compile {time.perf_counter() - t0:.1f} s)")
    boxes = random_boxes(rng, 100_000, len(pn.model.symbols), half=30.0)
    t_n = best_of(lambda: jn(*boxes), 3)
    t_p = best_of(lambda: jp(*boxes), 3)
    print(f"  paper-fig4 J {100_000 / t_n:.3g} boxes/s, paper-fig3 J {100_000 / t_p:.3g} "
          f"boxes/s: ratio {t_n / t_p:.1f}")

    x = random_boxes(rng, 100_000, 1, half=5.0, width=1.0)[0]
    pos = Interval(x.lo + 5.5, x.hi + 5.5)  # x in [-5, 6]: positive
    for name, fn, arg in (("exp", exp, x), ("log", log, pos), ("erfc", erfc, x)):
        t = best_of(lambda fn=fn, arg=arg: fn(arg), 5)
        print(f"  {name:>4}: {1e5 / t:.3g} intervals/s")

    f_arb = arb_lambdify(syms, [f])
    boxes = random_boxes(rng, 500, 4)
    per_box = [tuple(box_to_arb(b.lo[k], b.hi[k]) for b in boxes) for k in range(500)]
    t_arb = best_of(lambda: [f_arb(*args) for args in per_box], 3) / len(per_box)
    print(f"arb (checker): {t_arb * 1e6:.1f} us/box ({1 / t_arb:.3g} boxes/s) for f")


if __name__ == "__main__":
    main()
