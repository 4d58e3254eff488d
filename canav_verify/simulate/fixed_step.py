"""Fixed-step RK4, vectorized across a batch of Monte Carlo runs.

All active runs are stepped together: one call of the generated evaluators per RK4 stage for the
whole batch. The target input is the sampled path of :mod:`.target` (RK4's mid-step value is the
midpoint of the two nodes, the same piecewise-linear function the adaptive integrator reads);
with the fused estimate, the base station's estimate is computed at the start of each step from
the measurements of eqs 4-5 and held over the step.

No step ever leaves F': a step is refused when an RK4 stage leaves the free space or when its
straight chord does (an end point with some ``beta'_ij <= 0``, or a jump across a thin obstacle,
a virtual disc or a teammate with both end points in F', :meth:`System.chord_clear`; near the
boundary of F' the paper's law with a large ``mu`` has huge speeds). A refused step is redone
for the runs concerned in 2, 4, ... up to 256 substeps (reported in the run's messages); if even
that fails the run ends as ``integration-failed`` (use a smaller ``dt``, a speed cap or the
adaptive integrator), never as a collision: the laws keep F' invariant, so leaving it is a
numerical failure. (The collision branch below is a guard that no step should reach.)
"""

from __future__ import annotations

import math
import time

import numpy as np

from canav_verify.simulate.control import law_velocity
from canav_verify.simulate.estimate import fuse
from canav_verify.simulate.metrics import (
    MetricAccumulator,
    check_start,
    final_assessment,
    point_x,
    points_q,
)
from canav_verify.simulate.options import (
    SimOptions,
    measurement_noise,
    run_streams,
    target_paths,
)

__all__ = ["simulate_rk4", "speed_messages"]

_CHUNK = 256  # steps of measurement noise drawn at a time (the streams are sequential)


_MAX_SUB = 256  # substeps tried when an RK4 stage leaves the free space


def _refined_message(n_sub: int, dt: float) -> tuple:
    if n_sub <= 1:
        return ()
    return (f"some steps were split into up to {n_sub} substeps (a step of dt = {dt:g} s or "
            "one of its RK4 stages would have left the free space F' there)",)


def _step(system, law, q, xa, xb, xh, dt, n_sub):
    """``n_sub`` RK4 substeps over one step ``dt``; the target input is linear in between (or
    the held estimate ``xh``). Returns the end states (NaN rows where a stage left F) and the
    speed flags."""
    h = dt / n_sub
    under = np.zeros(q.shape[0], dtype=bool)
    over = np.zeros(q.shape[0], dtype=bool)
    for s in range(n_sub):
        if xh is None:
            a0, am, a1 = s / n_sub, (s + 0.5) / n_sub, (s + 1) / n_sub
            x1, x2, x4 = ((1.0 - a) * xa + a * xb for a in (a0, am, a1))
        else:
            x1 = x2 = x4 = xh
        k1, u1, o1 = _rhs(system, law, q, x1)
        k2, u2, o2 = _rhs(system, law, q + 0.5 * h * k1, x2)
        k3, u3, o3 = _rhs(system, law, q + 0.5 * h * k2, x2)
        k4, u4, o4 = _rhs(system, law, q + h * k3, x4)
        under |= u1 | u2 | u3 | u4
        over |= o1 | o2 | o3 | o4
        qn = q + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        # refuse a substep whose straight chord leaves F' (an end point outside it, or a jump
        # across a thin obstacle or a teammate): NaN marks it for shortening
        q = np.where(system.chord_clear(q, qn)[:, None], qn, np.nan)
    return q, under, over


def _rhs(system, law, q, x):
    res = system.log_phi(q, x)
    u, _, under, over = law_velocity(law, res, system.kappa)
    return u, under, over


def simulate_rk4(system, q0, opts: SimOptions, *, seed: int = 0, indices=None,
                 store: bool = True):
    """Integrate a batch of runs with fixed-step RK4.

    Parameters
    ----------
    system : System
    q0 : ndarray (runs, 2N)
        Initial configurations in the model frame (inside F).
    opts : SimOptions
    seed : int
        Monte Carlo seed; run ``k`` uses the streams of ``(seed, indices[k])``.
    indices : sequence of int, optional
        Run indices (default ``0..runs-1``).
    store : bool
        Keep the sampled trajectories.

    Returns
    -------
    runs : list of RunResult
    trajectories : dict or None
        ``t``, ``q`` (runs, T, N, 2), ``x`` (runs, T, 2), model frame.
    seconds : float
    """
    t_start = time.perf_counter()
    q = np.array(q0, dtype=float, copy=True)
    B, dim = q.shape
    N = dim // 2
    indices = list(range(B)) if indices is None else [int(i) for i in indices]
    tgt_rngs, meas_rngs = run_streams(seed, indices)
    paths = target_paths(system, opts, tgt_rngs)
    X = paths.nodes
    n, dt, law = opts.n_steps, opts.dt, opts.law
    alpha, r_s = system.workspace.sensing.alpha, system.workspace.sensing.r_s
    fused = opts.estimate == "fused"
    acc = MetricAccumulator(system, B, delta=opts.delta)
    rows_all = np.arange(B)
    first = acc.update_batch(rows_all, 0.0, q, X[:, 0])
    check_start(system, first["beta"], indices)
    beta_prev = first["beta"]
    stored = opts.stored_steps if store else np.array([], dtype=int)
    store_pos = {int(k): p for p, k in enumerate(stored)}
    traj_q = np.full((B, len(stored), dim), np.nan) if store else None
    if store:
        traj_q[:, 0] = q
    active = np.ones(B, dtype=bool)
    outcome = np.array(["completed"] * B, dtype=object)
    t_end = np.full(B, n * dt)
    pair = np.full(B, -1)
    t_coll = np.full(B, np.nan)
    under_any = np.zeros(B, dtype=bool)
    over_any = np.zeros(B, dtype=bool)
    messages = [[] for _ in range(B)]
    refined = np.ones(B, dtype=int)
    noise = None
    for k in range(n):
        A = np.nonzero(active)[0]
        if A.size == 0:
            break
        if fused and k % _CHUNK == 0:
            c = min(_CHUNK, n - k)
            noise = np.zeros((B, c, N, 2))
            for r in A:
                noise[r] = measurement_noise(meas_rngs[r], c, N)
        qa = q[A]
        xa, xb = X[A, k], X[A, k + 1]
        xh = fuse(qa, xa, noise[A, k % _CHUNK], alpha=alpha, r_s=r_s) if fused else None
        qn, under, over = _step(system, law, qa, xa, xb, xh, dt, 1)
        bad = ~np.all(np.isfinite(qn), axis=1)
        n_sub = 1
        while bad.any() and n_sub < _MAX_SUB:
            # a stage left the free space: redo this step in 2, 4, ... substeps for those runs
            n_sub *= 2
            sel = np.nonzero(bad)[0]
            qs, us, os_ = _step(system, law, qa[sel], xa[sel], xb[sel],
                                None if xh is None else xh[sel], dt, n_sub)
            qn[sel], under[sel], over[sel] = qs, us, os_
            fixed = np.all(np.isfinite(qs), axis=1)
            for r in A[sel[fixed]]:
                refined[r] = max(refined[r], n_sub)
            bad[sel[fixed]] = False
        under_any[A] |= under
        over_any[A] |= over
        ok = A[~bad]
        t_new = (k + 1) * dt
        if bad.any():
            for r in A[bad]:
                outcome[r] = "integration-failed"
                t_end[r] = k * dt
                messages[r].append(
                    f"a step would have left the free space F' at t = {k * dt:g} s even "
                    f"split into {_MAX_SUB} substeps of dt = {dt:g} s (an integration failure, "
                    "not a collision): reduce dt, cap the speed or use the adaptive integrator")
            active[A[bad]] = False
        if ok.size:
            qo = qn[~bad]
            q[ok] = qo
            res = acc.update_batch(ok, t_new, qo, X[ok, k + 1])
            beta = res["beta"]
            hit = np.any(beta <= 0, axis=1)
            if hit.any():
                for loc in np.nonzero(hit)[0]:
                    r = ok[loc]
                    p = int(np.argmin(beta[loc]))
                    b0, b1 = beta_prev[r, p], beta[loc, p]
                    frac = b0 / (b0 - b1) if b0 > b1 else 1.0
                    outcome[r] = "collision"
                    pair[r] = p
                    t_coll[r] = k * dt + frac * dt
                    t_end[r] = t_new
                active[ok[hit]] = False
            beta_prev[ok] = beta
            if store and (k + 1) in store_pos:
                traj_q[ok, store_pos[k + 1]] = qo
    # final states: the true target at each run's end
    k_end = np.minimum(np.rint(t_end / dt).astype(int), n)
    x_end = X[rows_all, k_end]
    fin = final_assessment(system, q, x_end, acc.last_J, outcome == "completed",
                           delta=opts.delta, stuck_tol=opts.stuck_tol, law=opts.law)
    runs = []
    for r in range(B):
        runs.append(acc.run_result(
            r, index=indices[r], outcome=str(outcome[r]), integrator="rk4", law=law.label,
            q0=points_q(system, q0[r]), x0=point_x(system, X[r, 0]), t_end=float(t_end[r]),
            collision_pair=system.pair_label(system.pair_keys[pair[r]]) if pair[r] >= 0
            else None,
            collision_time=None if math.isnan(t_coll[r]) else float(t_coll[r]),
            final_J=float(acc.last_J[r]), final_log10_grad_phi=float(fin["log10_grad_phi"][r]),
            stuck=bool(fin["stuck"][r]), stuck_kind=fin["kind"][r],
            final_log10_grad_t=float(fin["log10_grad_t"][r]),
            final_q=points_q(system, q[r]), final_x=point_x(system, x_end[r]),
            speed_underflow=bool(under_any[r]), speed_overflow=bool(over_any[r]),
            messages=tuple(messages[r]) + speed_messages(under_any[r], over_any[r])
            + _refined_message(refined[r], dt)))
    traj = None
    if store:
        traj = {"t": stored * dt, "q": traj_q.reshape(B, len(stored), N, 2),
                "x": X[:, stored]}
    return runs, traj, time.perf_counter() - t_start


def speed_messages(under: bool, over: bool) -> tuple:
    """Messages for the speed flags of a run."""
    out = ()
    if under:
        out += ("the speed ||u|| (mu ||grad phi|| for the paper's law) underflowed double "
                "precision at some evaluation: the robots did not move there although "
                "grad phi != 0",)
    if over:
        out += ("the speed ||u|| (mu ||grad phi|| for the paper's law) overflowed double "
                "precision at some evaluation: it was clipped to the largest double",)
    return out
